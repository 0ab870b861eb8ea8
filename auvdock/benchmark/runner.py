"""`run_benchmark(Benchmark, ...) -> BenchmarkResult`: every planner on every condition of
the suite, each pair one campaign (auvdock/campaign/) in DIR/campaigns/PLANNER/CONDITION,
all of them on one Dask cluster and one client, then the scores and the report. The
campaigns write their rows, summary.json and trials.parquet but not their own figures and
campaign.rrd (a second or more each, in the process that feeds the workers) unless asked
(`campaign_figures`, `--campaign-figures`): the benchmark's figures are its own.

Everything is checked before any trial runs: the planners (registered, and able to fly:
guidance/planners.py), the conditions (auvdock/benchmark/suite.py), the seeds, the
workers or scheduler, the folder (a folder that holds a benchmark is refused unless
resumed, and then it must hold the same suite version and seeds), and every campaign's
trials (drawn and validated by the scenario loader). A condition that lays tables over its
scenario gets its scenario file, DIR/conditions/NAME.toml, which its trials' commands name.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

from ..campaign import Campaign, CampaignResult, Existing, run_campaign
from ..campaign.draws import toml_text, trial_list
from ..campaign.executor import check_workers, dask_client, scheduler_address
from ..campaign.store import LOCK, FolderLock, Store, check_campaign_folder, check_not_in_a_campaign
from ..errors import FieldError, InputError, OptionError
from ..files import atomic_path, check_folder, check_writable
from ..guidance import planners as registry
from ..scenarios import load_scenario, read_tables
from .report import FILES
from .scores import score
from .suite import SUITE_VERSION, Condition, seeds_for, select


def flying_planners() -> tuple[str, ...]:
    """The default planners: every registered one that can fly a closed loop."""
    return tuple(n for n in registry.names() if registry.spec(n).flies)


@dataclass(frozen=True)
class Benchmark:
    """What a benchmark is asked to do; build it with `Benchmark.create` (validated)."""

    planners: tuple[str, ...]
    conditions: tuple[Condition, ...]
    suite: str
    seeds: int
    out: Path

    @staticmethod
    def create(planners=None, suite: str = "quick", seeds: int | None = None, conditions=None, out: str | Path | None = None) -> Benchmark:
        """FieldError naming the field (planners, conditions, suite, seeds) for bad input."""
        names = tuple(planners) if planners else flying_planners()
        for name in names:
            if name not in registry.names():
                raise FieldError("benchmark", "planners", f"unknown planner {name!r} (have: {', '.join(registry.names())})")
            if not registry.spec(name).flies:
                raise FieldError("benchmark", "planners", f"planner {name!r} cannot fly a closed loop (have: {', '.join(flying_planners())})")
        n = seeds_for(suite, seeds)
        chosen = select(list(conditions) if conditions else None)
        if out is not None and str(out) == "":
            raise FieldError("benchmark", "out", "needs a folder name, got ''")
        return Benchmark(names, chosen, suite, n, Path(out) if out is not None else Path("benchmark") / f"{suite}_v{SUITE_VERSION}_n{n}")

    def identity(self) -> dict:
        return {"suite_version": SUITE_VERSION, "suite": self.suite, "seeds": self.seeds}

    def campaign_dir(self, planner: str, condition: Condition) -> Path:
        return self.out / "campaigns" / planner / condition.name

    def scenario_arg(self, condition: Condition) -> str:
        return str(self.out / "conditions" / f"{condition.name}.toml") if condition.changes_scenario else condition.scenario

    def command(self, planner: str, condition: Condition) -> str:
        """The command that re-runs this planner on this condition alone."""
        out = f"benchmark-{planner}-{condition.name}"
        return f"auvdock benchmark --suite {self.suite} --planners {planner} --conditions {condition.name} --seeds {self.seeds} --out {out}"


@dataclass(frozen=True)
class BenchmarkResult:
    benchmark: Benchmark
    scores: list[dict] = field(repr=False)  # one a planner and condition, in the suite's order
    campaigns: dict = field(repr=False)  # (planner, condition) -> CampaignResult
    stopped: str | None = None
    files: tuple[Path, ...] = ()
    wall_s: float = 0.0


def _check_folder(bench: Benchmark, resume: bool) -> None:
    """The folder before any work: every file the benchmark writes can be written, and it
    holds nothing a benchmark did not make (a new benchmark: a new or empty folder)."""
    meta = bench.out / "benchmark.json"
    held = os.path.lexists(meta)  # without its record a folder holds no benchmark (a campaigns/ alone is not one)
    if resume and not held:
        raise FieldError("benchmark", "resume", f"{bench.out} holds no benchmark to resume (no benchmark.json)")
    check_not_in_a_campaign(bench.out, "benchmark")
    try:
        check_folder("out", bench.out, ("benchmark.json", *FILES), ("conditions", "campaigns"), held, LOCK)
        for c in bench.conditions:
            if c.changes_scenario:
                check_writable("out", Path(bench.scenario_arg(c)), in_output_folder=True)
    except OptionError as err:
        raise FieldError("benchmark", "out", err.why) from None
    for c in bench.conditions:
        for p in bench.planners:
            for path in (bench.campaign_dir(p, c).parent, bench.campaign_dir(p, c)):
                if path.is_symlink():  # the benchmark makes none: it would write another folder's campaign
                    raise FieldError("benchmark", "out", f"{path} is a symbolic link: a benchmark writes its campaigns in its own folder only")
            check_campaign_folder(bench.campaign_dir(p, c))
    if not held:
        return
    if not resume:
        raise FieldError("benchmark", "out", f"{bench.out} already holds a benchmark: resume it, or choose another folder")
    try:
        old = json.loads(meta.read_text())
    except (ValueError, OSError, RecursionError) as err:
        raise FieldError("benchmark", "resume", f"{meta} is not a benchmark's record ({type(err).__name__})") from None
    if not isinstance(old, dict):
        raise FieldError("benchmark", "resume", f"{meta} is not a benchmark's record (a JSON {type(old).__name__})")
    for key, value in bench.identity().items():
        if old.get(key) != value:
            raise FieldError("benchmark", "out", f"{bench.out} holds another benchmark ({key} {old.get(key)!r}, not {value!r})")


def _campaigns(bench: Benchmark) -> dict[tuple[str, str], Campaign]:
    """Each condition's scenario file written (validated from its tables first), then every
    planner's campaign on it, its trials drawn and validated."""
    for c in bench.conditions:
        if c.changes_scenario:
            _, _, base = read_tables(c.scenario)
            tables = c.scenario_tables(base)
            load_scenario(tables, c.name)
            path = Path(bench.scenario_arg(c))
            path.parent.mkdir(parents=True, exist_ok=True)
            header = f"# benchmark suite v{SUITE_VERSION}, condition {c.name}: the {c.scenario} scenario, {c.summary}"
            with atomic_path(path) as tmp:
                tmp.write_text(f"{header}\n{toml_text(tables)}")
    out = {}
    for c in bench.conditions:
        for p in bench.planners:
            campaign = Campaign.create(bench.scenario_arg(c), c.set, bench.seeds, 0, c.hydro, bench.campaign_dir(p, c), method=p)
            Store(campaign, Existing.RESUME_OR_START, trial_list(campaign), lock=False).close()  # its folder, before any work
            out[(p, c.name)] = campaign
    return out


def run_benchmark(
    bench: Benchmark,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: TextIO | None = sys.stdout,
    campaign_figures: bool = False,
) -> BenchmarkResult:
    """Run (or resume) every campaign of the benchmark on one cluster; score; write the
    report (`campaign_figures`: each campaign's figures and campaign.rrd as well)."""
    from .report import write_report

    address = scheduler_address(scheduler, workers)
    n_workers = check_workers(workers)
    _check_folder(bench, resume)  # before the lock makes the folder
    lock = FolderLock(bench.out, "benchmark")  # held to the report's last file: one benchmark a folder
    try:
        _check_folder(bench, resume)  # again, locked: another benchmark may have begun meanwhile
        cluster = contextlib.ExitStack()
        with _undone_on_refusal(bench):  # nothing of this invocation's is left behind on a refusal
            campaigns = _campaigns(bench)
            with atomic_path(bench.out / "benchmark.json") as tmp:
                tmp.write_text(json.dumps({**bench.identity(), "planners": list(bench.planners), "conditions": [c.name for c in bench.conditions]}, indent=1))
            wall0 = time.perf_counter()
            try:
                client = cluster.enter_context(dask_client(n_workers, address))  # FieldError: the scheduler cannot be reached
            except KeyboardInterrupt:
                client = None
        results, stopped = _fly(campaigns, cluster, client, progress, campaign_figures)
        scores = [_scored(bench, p, c, results[(p, c.name)]) for c in bench.conditions for p in bench.planners if (p, c.name) in results]
        files = write_report(bench, scores, results)
    finally:
        lock.release(os.path.exists(bench.out / "benchmark.json"))
    return BenchmarkResult(bench, scores, results, stopped, files, time.perf_counter() - wall0)


@contextlib.contextmanager
def _undone_on_refusal(bench: Benchmark):
    """On a refusal (InputError) in the block, which runs no trial (a condition's scenario or
    draws refused, a scheduler that cannot be reached), remove what the block created:
    benchmark.json, the conditions' scenario files, the folders `conditions` and `out` (each
    only if it did not exist before, and a folder only when empty)."""
    files = [bench.out / "benchmark.json", *(Path(bench.scenario_arg(c)) for c in bench.conditions if c.changes_scenario)]
    folders = [bench.out / "conditions", bench.out]
    new = [p for p in (*files, *folders) if not os.path.lexists(p)]
    try:
        yield
    except InputError:
        for p in new:
            with contextlib.suppress(OSError):
                os.rmdir(p) if p in folders else os.unlink(p)
        raise


def _fly(campaigns: dict, cluster: contextlib.ExitStack, client, progress: TextIO | None, figures: bool) -> tuple[dict, str | None]:
    """Every campaign on `client` (None: a Ctrl-C while the cluster started), `cluster`
    closed at the end."""
    results: dict[tuple[str, str], CampaignResult] = {}
    try:
        with cluster:
            for key, campaign in campaigns.items() if client is not None else ():
                t0 = time.perf_counter()
                result = run_campaign(campaign, existing=Existing.RESUME_OR_START, progress=None, figures=figures, client=client)
                results[key] = result
                if progress is not None:
                    done = f"{result.docked} of {len(result.rows)} docked"
                    print(f"{key[0]:<12} {key[1]:<14} {done:<18} {time.perf_counter() - t0:6.1f} s wall", file=progress, flush=True)
                if result.stopped:
                    return results, result.stopped
    except KeyboardInterrupt:
        return results, "interrupted"
    return results, None if client is not None else "interrupted"


def _scored(bench: Benchmark, planner: str, condition: Condition, result: CampaignResult) -> dict:
    head = {"suite_version": SUITE_VERSION, "condition": condition.name, "planner": planner, "scenario": condition.scenario, "set": condition.set}
    tail = {"command": bench.command(planner, condition), "campaign": str(result.out)}
    return {**head, **score(result.rows), **tail}
