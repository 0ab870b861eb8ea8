"""`run_campaign(Campaign, ...) -> CampaignResult`: the campaign as a library call.

The trials are drawn and validated, the folder checked (auvdock/campaign/store.py) and
the workers' cluster checked before anything is written; then the trials not yet in the
folder run on Dask (auvdock/campaign/executor.py), each row appended as its trial
finishes, and the report (auvdock/campaign/report.py) is written from every finished
trial, also when the campaign stopped early (Ctrl-C, a lost scheduler): the result says
why it stopped, and the same call with `Existing.RESUME` finishes it.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

from ..errors import RunError
from .draws import Campaign, Trial, trial_list
from .executor import check_workers, dask_client, execute, scheduler_address
from .progress import Progress
from .report import FIGURES, write_report
from .store import Existing, Store


@dataclass(frozen=True)
class CampaignResult:
    """A campaign as it left its folder: its rows (trials.jsonl), its summary (summary.json)."""

    campaign: Campaign
    trials: int  # how many the campaign has
    rows: list[dict] = field(repr=False)
    summary: dict | None = field(repr=False)  # None when nothing was begun (e.g. Ctrl-C before the cluster was up)
    reused: int = 0  # trials kept from an earlier run of the same campaign in its folder
    stopped: str | None = None  # why it stopped early (None: every trial ran)
    files: tuple[Path, ...] = ()  # what the report wrote

    @property
    def out(self) -> Path:
        return self.campaign.out

    @property
    def complete(self) -> bool:
        return self.stopped is None and len(self.rows) == self.trials

    @property
    def docked(self) -> int:
        return sum(bool(r["docked"]) for r in self.rows)

    @property
    def boxplots(self) -> Path:
        """The paper's Fig. 21 of this campaign."""
        return self.out / FIGURES[0]


def run_campaign(
    campaign: Campaign,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    existing: Existing = Existing.REFUSE,
    progress: TextIO | None = sys.stdout,
) -> CampaignResult:
    """Run the campaign's trials not yet in its folder and write its report.

    `workers`: local worker processes (default: the number of cores); `scheduler`: the
    address of a running Dask scheduler (else DASK_SCHEDULER_ADDRESS, else a local
    cluster); `existing`: what to do with a folder that holds a campaign; `progress`:
    where the progress goes (None: nowhere). Bad input raises (FieldError naming the
    field, ScenarioError) before anything is written."""
    trials = trial_list(campaign)
    address = scheduler_address(scheduler, workers)
    n_workers = check_workers(workers)
    store = Store(campaign, existing)
    reused = len(store.rows)
    wall0 = time.perf_counter()
    stopped = _run(store, trials, n_workers, address, progress)
    summary, files = None, ()
    if store.begun:
        summary = write_report(campaign, trials, store.rows, store.paths(), time.perf_counter() - wall0)
        files = tuple(Path(f) for f in summary["files"])
    return CampaignResult(campaign, len(trials), list(store.rows), summary, reused, stopped, files)


def _run(store: Store, trials: list[Trial], workers: int, scheduler: str | None, stream: TextIO | None) -> str | None:
    """Run the trials not yet in the store; None when every one ran, else why it stopped
    early (Ctrl-C, a lost scheduler); every finished trial is in the store either way."""
    done = {r["trial"] for r in store.rows}
    todo = [t for t in trials if t.trial not in done]
    if not todo:
        store.begin(trials)
        return None
    try:
        with dask_client(workers, scheduler) as client:
            store.begin(trials)
            bar = Progress(len(trials), store.rows, stream) if stream is not None else None

            def on_done(trial: Trial, row: dict, extras: dict) -> None:
                store.append(trial, row, extras)
                if bar is not None:
                    bar.update(row)

            try:
                execute(client, todo, on_done)
            finally:
                if bar is not None:
                    bar.close()
    except KeyboardInterrupt:
        return "interrupted"
    except RunError as err:
        return str(err)
    return None
