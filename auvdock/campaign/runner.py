"""`run_campaign(Campaign, ...) -> CampaignResult`: the campaign as a library call.

The trials are drawn and validated, the folder checked (auvdock/campaign/store.py) and
the workers' cluster checked before anything is written; then the trials not yet in the
folder run on Dask (auvdock/campaign/executor.py), each row appended as its trial
finishes, and the report (auvdock/campaign/report.py) is written from every finished
trial, also when the campaign stopped early (Ctrl-C, a lost scheduler): the result says
why it stopped, and the same call with `Existing.RESUME` finishes it.
"""

from __future__ import annotations

import contextlib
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
    figures_skipped: bool = False  # the report was cut short (Ctrl-C): run_trials=False draws them
    begun: bool = False  # whether the campaign's folder holds it (campaign.json): resumable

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
    progress: TextIO | None = None,
    started: float | None = None,
    run_trials: bool = True,
    figures: bool = True,
    client=None,
) -> CampaignResult:
    """Run the campaign's trials not yet in its folder and write its report.

    `workers`: local worker processes (default: the number of cores); `scheduler`: the
    address of a running Dask scheduler (else DASK_SCHEDULER_ADDRESS, else a local
    cluster); `existing`: what to do with a folder that holds a campaign; `progress`:
    where the progress and the status lines go (sys.stdout for a terminal; None: nowhere); `started`: the
    time.perf_counter() the wall time counts from (default: this call); `run_trials`
    False writes the report of the trials already in the folder and runs none; `figures`
    False writes summary.json and trials.parquet but neither the figures nor campaign.rrd
    (the same call with `run_trials=False` draws them later); `client`: an open Dask Client
    to run on instead of a cluster of its own (`workers` and `scheduler` unused: the
    benchmark's campaigns share one). Bad input raises (FieldError naming the field,
    ScenarioError) before anything is written."""
    started = time.perf_counter() if started is None else started
    say = _Say(progress)
    trials = trial_list(campaign, lambda done, total: say(f"checking the drawn trials: {done} of {total}"))
    address = scheduler_address(scheduler, workers) if run_trials and client is None else None
    n_workers = check_workers(workers)
    with Store(campaign, existing, trials) as store:  # the folder is locked until the report is written
        reused = len(store.rows)
        if run_trials:
            stopped = _run(store, trials, n_workers, address, say, client)
        else:
            store.begin(trials, mend=False)
            stopped = None
        summary, cut = _report(campaign, trials, store, started, stopped, say, figures)
        begun = store.begun
    files = () if summary is None else tuple(Path(f) for f in summary["files"])
    stopped = stopped or ("interrupted" if cut else None)
    skipped = summary is not None and stopped == "interrupted"
    return CampaignResult(campaign, len(trials), list(store.rows), summary, reused, stopped, files, figures_skipped=skipped, begun=begun)


class _Say:
    """One status line on the progress stream (nothing without one)."""

    def __init__(self, stream: TextIO | None):
        self.stream = stream

    def __call__(self, line: str) -> None:
        if self.stream is not None:
            print(f"montecarlo: {line}", file=self.stream, flush=True)


def _report(campaign: Campaign, trials: list[Trial], store: Store, started: float, stopped: str | None, say: _Say, figures: bool) -> tuple[dict | None, bool]:
    """Write the report of every finished trial: (the summary, whether a Ctrl-C cut it
    short). Without `figures`, and after Ctrl-C (they take tens of seconds), the figures
    are skipped: summary.json and trials.parquet only; a Ctrl-C while they are drawn does
    the same."""
    if not store.begun:
        return None, False
    n = len(store.rows)
    if stopped == "interrupted" or not figures:
        if stopped == "interrupted":
            say(f"interrupted: writing summary.json and trials.parquet of the {n} finished trials (the figures are skipped)")
        return write_report(campaign, trials, store.rows, store.paths(), started, figures=False), False
    say(f"writing the report of {n} trials: summary.json, trials.parquet, the figures, campaign.rrd")
    try:
        return write_report(campaign, trials, store.rows, store.paths(), started), False
    except KeyboardInterrupt:
        say("interrupted while drawing the figures: writing summary.json and trials.parquet without them")
        return write_report(campaign, trials, store.rows, store.paths(), started, figures=False), True


def _run(store: Store, trials: list[Trial], workers: int, scheduler: str | None, say: _Say, client=None) -> str | None:
    """Run the trials not yet in the store (on `client` when given, else on a cluster of
    its own); None when every one ran, else why it stopped early (Ctrl-C, a lost
    scheduler); every finished trial is in the store either way."""
    done = {r["trial"] for r in store.rows}
    todo = [t for t in trials if t.trial not in done]
    if not todo:
        store.begin(trials)
        return None
    try:
        if client is None:
            say(f"connecting to the Dask scheduler at {scheduler}" if scheduler else f"starting a local Dask cluster of {workers} worker processes")
        with dask_client(workers, scheduler) if client is None else contextlib.nullcontext(client) as client:
            store.begin(trials)
            kept = f" ({len(done)} of {len(trials)} kept from an earlier run)" if done else ""
            say(f"{len(client.scheduler_info()['workers'])} workers ready: running {len(todo)} trials{kept}")
            _execute(client, store, todo, len(trials), say)
    except KeyboardInterrupt:
        store.reread()
        return "interrupted"
    except RunError as err:
        return str(err)
    return None


def _execute(client, store: Store, todo: list[Trial], total: int, say: _Say) -> None:
    bar = Progress(total, store.rows, say.stream) if say.stream is not None else None

    import dask

    retries = dask.config.get("distributed.scheduler.allowed-failures")

    def on_done(trial: Trial, row: dict, extras: dict) -> None:
        store.append(trial, row, extras)
        if bar is not None:
            bar.update(row)

    def on_retry(trial: int, worker: str) -> None:
        say(f"trial {trial} started again on {worker}: the worker running it was lost (the scheduler retries a trial up to {retries} times)")

    try:
        execute(client, todo, on_done, on_retry)
    finally:
        if bar is not None:
            bar.close()
