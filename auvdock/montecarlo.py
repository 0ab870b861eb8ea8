"""`auvdock montecarlo`: campaigns of full SITL runs on Dask distributed (the paper's
Sec. 5.2 and Fig. 21: 200 trials varying the start, 200 varying the dock, all within Eq. 67).

Sets of trials (N trials each; `both` is 2 x N):
- `start`: the initial x, y, z, psi drawn uniformly from x0 +- 5 m, y0 +- 5 m, z0 +- 2 m,
  psi0 +- 20 deg about the scenario's start (Eq. 37 in `offline`);
- `dock`: the final x, y, z, psi drawn the same way about the scenario's dock;
- `both`: N `start` trials (trials 0..N-1), then N `dock` trials (N..2N-1);
- `seeds`: the scenario as it is; only the run's seed varies (estimator noise, USBL fixes).
The half-widths are the scenario's [montecarlo] table (x, y, z in m, psi_deg), validated with
every other key by auvdock/scenarios.py.

Decisions where the paper is vague:
- "A 10% variation of the hydrodynamic coefficients": each coefficient group of the 6-DOF
  simulator (sim.vehicle.GROUPS, the groups `auvdock run --uncertainty` scales) gets one
  factor drawn from U(1 - F, 1 + F), F = --hydro. F defaults to 0.1 in `start`, `dock` and
  `both`, and to 0 in `seeds`, so that `--set seeds` is exactly `auvdock run --seed S` for
  S = seed .. seed + N - 1.
- Trial k of a set runs with seed = campaign seed + k and draws its values from
  numpy.random.default_rng([campaign seed, set code, k]): the GROUPS factors in order, then
  the x, y, z, psi offsets. A trial is reproducible alone from the campaign seed and its
  index, and `both` is exactly `start` plus `dock`.
- The controller and planner are those of `auvdock run` (IDVD, N = 50, the scenario's
  estimator noise); the uncertainty is in the simulated vehicle only.

Each row carries the `auvdock run` command that re-runs its trial and prints the same
figures; a trial that changes the BCs names its scenario file, DIR/scenarios/trial_NNNN.toml,
written before any trial runs. Trials carry the scenario's text, so workers on other hosts
need auvdock installed but no shared files.

Execution: a LocalCluster of `--workers` processes (default: the number of cores), one
thread each, or the cluster at `--scheduler` / DASK_SCHEDULER_ADDRESS. A trial whose worker
dies is rescheduled by the Dask scheduler on another worker (up to its
`distributed.scheduler.allowed-failures`, 3 by default, then recorded as failed); a trial
that raises is recorded as failed with its error, and the campaign goes on.

Results, never lost: each finished trial is appended at once to DIR/trials.jsonl (flushed
and fsynced) after its path to DIR/paths.jsonl; `--resume` skips the trials already there,
failed ones included (delete a line to run its trial again);
Ctrl-C stops the campaign, keeps every finished trial and writes the report of those. The
report (auvdock/campaign_report.py) is written at the end.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import logging
import math
import os
import shlex
import signal
import sys
import tempfile
import time
import tomllib
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import campaign_report
from .errors import OptionError, RunError, ScenarioError
from .files import check_writable
from .scenarios import load_scenario
from .sim.vehicle import GROUPS

SETS = ("start", "dock", "both", "seeds")
_SET_CODE = {"start": 1, "dock": 2, "seeds": 3}
MAX_WORKERS = 4 * (os.cpu_count() or 1)
MAX_TRIALS = 100_000  # per set (each ~1 s of CPU and ~2 kB of results): split anything larger
PAPER_HYDRO = 0.1  # Sec. 5.2: "a 10% variation (uncertainty) applied to hydrodynamic coefficients"
BC_KEYS = ("x", "y", "z", "psi_deg")
PATH_STEP_S = 0.5  # the trial paths kept for the plan view and campaign.rrd
RESULT_COLUMNS = (
    "status", "error", "docked", "drho_m", "dpsi_deg", "ended", "message", "t_final_s", "plans",
    "plan_cpu_first_s", "plan_cpu_max_s", "replans", "min_clearance_m", "max_abs_thrust",
    "saturation_fraction", "fin_saturation_fraction", "control_energy", "dock_contacts",
)  # fmt: skip


@dataclass(frozen=True)
class Campaign:
    """What a campaign is asked to do (everything that fixes its trials)."""

    scenario: str  # as given: a built-in name or a path
    name: str  # the scenario's name
    text: str  # the scenario file's text
    ranges: dict  # [montecarlo] half-widths
    set: str
    trials: int  # per set
    seed: int
    hydro: float
    out: Path
    record: bool = False

    def sets(self) -> tuple[str, ...]:
        return ("start", "dock") if self.set == "both" else (self.set,)

    def identity(self) -> dict:
        """The keys a resumed campaign must share (campaign.json)."""
        return {
            "scenario": self.scenario,
            "scenario_sha256": hashlib.sha256(self.text.encode()).hexdigest(),
            "set": self.set,
            "trials": self.trials,
            "seed": self.seed,
            "hydro": self.hydro,
            "ranges": self.ranges,
        }


@dataclass(frozen=True)
class Trial:
    """One trial: a scenario text, a seed and the coefficient factors."""

    trial: int
    set: str
    index: int  # within its set
    seed: int
    factors: dict  # coefficient group -> factor (empty: nominal vehicle)
    bcs: dict  # start_x .. dock_psi_deg of this trial
    scenario_name: str
    scenario_text: str
    scenario_arg: str  # what the command names: the trial's file or the campaign's scenario
    record: bool = False

    @property
    def changes_bcs(self) -> bool:
        return self.set in ("start", "dock")

    @property
    def file(self) -> str:
        return f"trial_{self.trial:04d}"

    @property
    def command(self) -> str:
        """The `auvdock run` command line that re-runs this trial (floats as repr: exact)."""
        cmd = ["auvdock", "run", self.scenario_arg, "--seed", str(self.seed)]
        if self.factors:
            cmd += ["--uncertainty", ",".join(f"{g}={f!r}" for g, f in self.factors.items())]
        return shlex.join(cmd)

    def columns(self) -> dict:
        factors = {f"f_{g}": self.factors.get(g, 1.0) for g in GROUPS}
        return {"trial": self.trial, "set": self.set, "index": self.index, "seed": self.seed, **self.bcs, **factors, "command": self.command}

    def failed_row(self, err: BaseException) -> dict:
        return {**self.columns(), **dict.fromkeys(RESULT_COLUMNS), "status": "failed", "error": _one_line(err), "docked": False}


def _one_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0] if text else ''}"


# --- the draws -------------------------------------------------------------------------


def toml_text(raw: dict) -> str:
    """A scenario's tables as TOML, every float as its repr (it reads back bit for bit)."""

    def value(v) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v)
        return json.dumps(v)

    def body(table: dict) -> list[str]:
        return [f"{k} = {value(v)}" for k, v in table.items()]

    lines = body({k: v for k, v in raw.items() if not isinstance(v, (dict, list))})
    for key, v in raw.items():
        if isinstance(v, dict):
            lines += ["", f"[{key}]", *body(v)]
        elif isinstance(v, list):
            for item in v:
                lines += ["", f"[[{key}]]", *body(item)]
    return "\n".join(lines) + "\n"


def draw_trial(c: Campaign, set_name: str, index: int, trial: int) -> Trial:
    """Trial `index` of `set_name`: its seed, factors and BCs (see the module docstring)."""
    rng = np.random.default_rng([c.seed, _SET_CODE[set_name], index])
    u_groups = rng.uniform(-1.0, 1.0, len(GROUPS))
    u_bcs = rng.uniform(-1.0, 1.0, len(BC_KEYS))
    factors = {g: float(1.0 + c.hydro * u) for g, u in zip(GROUPS, u_groups, strict=True)} if c.hydro > 0 else {}
    raw = tomllib.loads(c.text)
    name, text, arg = c.name, c.text, c.scenario
    if set_name in ("start", "dock"):
        raw[set_name] = {**raw[set_name], **{k: float(raw[set_name][k]) + c.ranges[k] * float(u) for k, u in zip(BC_KEYS, u_bcs, strict=True)}}
        name = f"trial_{trial:04d}"
        drawn = ", ".join(BC_KEYS)
        text = f"# trial {trial} of `auvdock montecarlo {c.scenario} --set {c.set} --seed {c.seed}`: [{set_name}] {drawn} drawn\n" + toml_text(raw)
        arg = str(c.out / "scenarios" / f"{name}.toml")
    bcs = {f"{end}_{k}": float(raw[end][k]) for end in ("start", "dock") for k in BC_KEYS}
    return Trial(trial, set_name, index, c.seed + index, factors, bcs, name, text, arg, c.record)


def trial_list(c: Campaign) -> list[Trial]:
    """Every trial of the campaign, each drawn scenario loaded once here so that a draw
    outside what a scenario allows is refused before any trial runs."""
    trials = [draw_trial(c, s, i, k * c.trials + i) for k, s in enumerate(c.sets()) for i in range(c.trials)]
    with tempfile.TemporaryDirectory(prefix="auvdock-mc-") as tmp:
        for t in trials:
            if not t.changes_bcs:
                continue
            try:
                _load_text(Path(tmp), t.scenario_name, t.scenario_text)
            except ScenarioError as err:
                raise ScenarioError(c.scenario, "montecarlo", f"trial {t.trial}'s draw is not a valid scenario ({err.key}: {err.why})") from None
    return trials


def _load_text(folder: Path, name: str, text: str):
    path = folder / f"{name}.toml"
    path.write_text(text)
    return load_scenario(path)


# --- one trial (runs on a worker) ----------------------------------------------------


def run_config(scenario, seed: int, factors: dict):
    """The RunConfig `auvdock run SCENARIO --seed S --uncertainty ...` flies."""
    from .sim.estimator import EstimatorNoise
    from .sim.simulation import RunConfig

    return RunConfig(seed=seed, noise=EstimatorNoise.from_table(scenario.data["estimator"]), uncertainty=dict(factors))


def _import_sim() -> None:
    import auvdock.sim.simulation  # noqa: F401


def run_trial(trial: Trial) -> tuple[dict, dict]:
    """Run one trial: (its row, extras: the path every PATH_STEP_S and the recording's bytes).
    Any exception is the trial's failure, recorded in its row."""
    from .sim.simulation import run

    wall0, cpu0 = time.perf_counter(), time.process_time()
    row = {**trial.columns(), **dict.fromkeys(RESULT_COLUMNS)}
    extras: dict = {}
    try:
        with tempfile.TemporaryDirectory(prefix="auvdock-trial-") as tmp:
            scenario = _load_text(Path(tmp), trial.scenario_name, trial.scenario_text)
            result, log = run(scenario, run_config(scenario, trial.seed, trial.factors))
            row.update(_result_columns(result))
            stride = max(1, round(PATH_STEP_S / float(log.t[1] - log.t[0]))) if len(log.t) > 1 else 1
            extras["path"] = np.round(np.vstack([log.position[::stride], log.position[-1:]]), 3).tolist()
            if trial.record:
                from .recording import write_recording

                extras["rrd"] = write_recording(Path(tmp) / "trial.rrd", scenario, result, log).read_bytes()
    except Exception as err:  # a trial that raises is recorded as failed; the campaign goes on
        row.update(status="failed", error=_one_line(err), docked=False)
    row.update(wall_time_s=time.perf_counter() - wall0, cpu_time_s=time.process_time() - cpu0, worker=_worker_name())
    return row, extras


def _result_columns(result) -> dict:
    j = result.to_json()
    cpu = result.plan_cpu_time_s
    out = {k: j[k] for k in RESULT_COLUMNS if k in j}
    return {**out, "status": "ok", "plans": len(cpu), "plan_cpu_first_s": cpu[0], "plan_cpu_max_s": max(cpu)}


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"pid {os.getpid()}"


# --- execution on Dask ---------------------------------------------------------------


def _quiet_dask() -> None:
    """Dask's logging off the terminal: workers joining, a worker restarted, a heartbeat
    that meets a scheduler already closed at shutdown. What matters to a campaign, a
    trial that failed and why, is in its row."""
    for name in ("distributed", "tornado", "bokeh"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


def scheduler_address(args) -> str | None:
    """--scheduler, else DASK_SCHEDULER_ADDRESS, else None (a local cluster); an address Dask
    can dial, tcp://HOST:PORT or tls://HOST:PORT (checked before a Client is made: a Client
    that fails on a malformed address hangs at exit)."""
    from distributed.comm.addressing import parse_address, parse_host_port

    address = args.scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS") or None
    if address is None:
        return None
    if args.workers is not None:
        raise OptionError("--workers", "sizes a local cluster; with --scheduler (or DASK_SCHEDULER_ADDRESS) the cluster's own workers run the trials")
    try:
        scheme, location = parse_address(address)
        if scheme not in ("tcp", "tls"):
            raise ValueError(f"the protocol {scheme!r}")
        parse_host_port(location)
    except ValueError as err:
        raise OptionError("--scheduler", f"needs tcp://HOST:PORT, got {address!r} ({err})") from None
    return address


def _worker_plugin():
    """A worker plugin that makes the local workers ignore SIGINT: Ctrl-C on a terminal
    reaches the whole process group, and the campaign (not each worker) decides what stops."""
    from distributed import WorkerPlugin

    class IgnoreInterrupt(WorkerPlugin):
        def setup(self, worker) -> None:
            signal.signal(signal.SIGINT, signal.SIG_IGN)

    return IgnoreInterrupt()


@contextlib.contextmanager
def dask_client(workers: int, scheduler: str | None) -> Iterator:
    """A Client of the cluster at `scheduler`, or of a new LocalCluster of `workers`
    processes with one thread each (its dashboard, if bokeh is installed, on a free port).
    The workers there import the simulator before any trial's clock starts."""
    from distributed import Client, LocalCluster

    _quiet_dask()
    if scheduler:
        try:
            client = Client(scheduler, timeout="10s", set_as_default=False)
        except (OSError, TimeoutError, ValueError, TypeError) as err:
            raise OptionError("--scheduler", f"cannot reach {scheduler}: {_one_line(err)}") from None
        with client:
            client.run(_import_sim)
            yield client
        return
    with (
        LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=logging.CRITICAL) as cluster,
        Client(cluster, set_as_default=False) as client,
    ):
        client.register_plugin(_worker_plugin(), name="auvdock-ignore-sigint")
        client.run(_import_sim)
        yield client


def execute(client, trials: list[Trial], on_done: Callable[[Trial, dict, dict], None]) -> None:
    """Submit every trial and hand each finished one to `on_done` as it completes. A
    future the engine itself failed (KilledWorker after the scheduler's retries, a
    worker that cannot unpickle the task) is the trial's failure; a lost scheduler is a
    RunError (the finished trials are kept; --resume finishes)."""
    from concurrent.futures import CancelledError

    from distributed import as_completed

    token = uuid.uuid4().hex[:8]
    futures = client.map(run_trial, trials, key=[f"auvdock-trial-{token}-{t.trial}" for t in trials], pure=False)
    by_key = {f.key: t for f, t in zip(futures, trials, strict=True)}
    try:
        for fut in as_completed(futures, loop=client.loop):
            trial = by_key[fut.key]
            try:
                row, extras = fut.result()
            except CancelledError:
                raise RunError("the Dask scheduler cancelled the campaign's trials (lost connection?); --resume finishes it") from None
            except Exception as err:  # the engine failed this trial (KilledWorker, unpicklable task)
                row, extras = trial.failed_row(err), {}
            on_done(trial, row, extras)
            fut.release()
    finally:
        client.cancel([f for f in futures if not f.done()])


# --- results: DIR/trials.jsonl, resume -----------------------------------------------


def read_jsonl(path: Path) -> list[dict]:
    """The complete lines of a JSON-lines file (a line cut short by a crash is skipped)."""
    if not path.exists():
        return []
    data = path.read_bytes()
    return [json.loads(line) for line in data[: data.rfind(b"\n") + 1].splitlines() if line.strip()]


class Store:
    """The campaign's directory: campaign.json, scenarios/, trials.jsonl, paths.jsonl, rrd/."""

    def __init__(self, campaign: Campaign, resume: bool):
        self.c, self.out = campaign, campaign.out
        self.rows_file, self.paths_file = self.out / "trials.jsonl", self.out / "paths.jsonl"
        self._check(resume)
        self.rows = read_jsonl(self.rows_file)

    def _check(self, resume: bool) -> None:
        meta = self.out / "campaign.json"
        if self.out.exists() and not self.out.is_dir():
            raise OptionError("--out", f"{self.out} is not a directory")
        check_writable("--out", self.out / "campaign.json")
        if not resume:
            if meta.exists() or self.rows_file.exists():
                raise OptionError("--out", f"{self.out} already holds a campaign: --resume finishes it, or choose another --out")
            return
        if not meta.exists():
            raise OptionError("--resume", f"{self.out} holds no campaign to resume (no campaign.json)")
        try:
            old = json.loads(meta.read_text())
        except (ValueError, OSError) as err:
            raise OptionError("--resume", f"{meta} is not a campaign's record ({type(err).__name__}); start again with another --out") from None
        new = self.c.identity()
        for key, value in new.items():
            if old.get(key) != value:
                raise OptionError("--resume", f"{self.out} holds another campaign ({key} {old.get(key)!r}, not {value!r})")

    def begin(self, trials: list[Trial]) -> None:
        """Write campaign.json and the trials' scenario files; cut a line a crash left half-written."""
        (self.out / "scenarios").mkdir(parents=True, exist_ok=True)
        with campaign_report.atomic_path(self.out / "campaign.json") as tmp:
            tmp.write_text(json.dumps(self.c.identity(), indent=1))
        for t in trials:
            if t.changes_bcs:
                with campaign_report.atomic_path(self.out / "scenarios" / f"{t.file}.toml") as tmp:
                    tmp.write_text(t.scenario_text)
        for path in (self.rows_file, self.paths_file):
            if path.exists():
                data = path.read_bytes()
                if not data.endswith(b"\n") and data:
                    with open(path, "r+b") as f:
                        f.truncate(data.rfind(b"\n") + 1)

    def append(self, trial: Trial, row: dict, extras: dict) -> None:
        """Path, recording, then the row: a row in trials.jsonl means the trial is done."""
        if "rrd" in extras:
            rrd = self.out / "rrd" / f"{trial.file}.rrd"
            rrd.parent.mkdir(exist_ok=True)
            with campaign_report.atomic_path(rrd) as tmp:
                tmp.write_bytes(extras["rrd"])
            row["rrd"] = str(rrd)
        if "path" in extras:
            _append_line(self.paths_file, {"trial": trial.trial, "xyz": extras["path"]})
        _append_line(self.rows_file, row)
        self.rows.append(row)

    def paths(self) -> dict[int, list]:
        return {p["trial"]: p["xyz"] for p in read_jsonl(self.paths_file)}


def _append_line(path: Path, obj: dict) -> None:
    with open(path, "a") as f:
        f.write(json.dumps(obj, allow_nan=False) + "\n")
        f.flush()
        os.fsync(f.fileno())


# --- progress --------------------------------------------------------------------------


def _clock(seconds: float) -> str:
    s = round(seconds)
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class Progress:
    """Trials done, docked so far, elapsed, remaining: a bar on a terminal, else a line a trial."""

    def __init__(self, total: int, rows: list[dict], stream=sys.stdout):
        self.total, self.stream, self.tty = total, stream, stream.isatty()
        self.done, self.docked = len(rows), sum(bool(r["docked"]) for r in rows)
        self.start_done, self.t0 = self.done, time.perf_counter()
        if self.tty:
            self._bar()

    def update(self, row: dict) -> None:
        self.done += 1
        self.docked += bool(row["docked"])
        if self.tty:
            self._bar()
            return
        if row["status"] == "failed":
            what = f"FAILED {row['error']}"
        else:
            drho, dpsi = (math.inf if row[k] is None else row[k] for k in ("drho_m", "dpsi_deg"))
            what = f"{'docked' if row['docked'] else 'NOT docked'}  drho {drho:.3f} m  dpsi {dpsi:.2f} deg"
        where = f"trial {row['trial']} ({row['set']} {row['index']})"
        print(f"[{self.done}/{self.total}] {where}: {what}   docked {self.docked}/{self.done}, elapsed {self._times()}", file=self.stream, flush=True)

    def _times(self) -> str:
        elapsed = time.perf_counter() - self.t0
        ran = self.done - self.start_done
        left = elapsed / ran * (self.total - self.done) if ran else math.nan
        return f"{_clock(elapsed)}, remaining {_clock(left) if math.isfinite(left) else '?'}"

    def _bar(self) -> None:
        filled = int(30 * self.done / max(self.total, 1))
        line = f"\r[{'#' * filled}{'.' * (30 - filled)}] {self.done}/{self.total} trials  docked {self.docked}  elapsed {self._times()}"
        self.stream.write(line.ljust(100))
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


# --- the command -----------------------------------------------------------------------


def campaign_from_args(args) -> Campaign:
    """Validate every flag and the scenario before anything runs or is written."""
    if not 1 <= args.trials <= MAX_TRIALS:
        raise OptionError("--trials", f"must lie in [1, {MAX_TRIALS}] per set, got {args.trials}")
    if args.seed < 0:
        raise OptionError("--seed", f"must be >= 0, got {args.seed}")
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise OptionError("--workers", f"must lie in [1, {MAX_WORKERS}] (4 worker processes per core), got {args.workers}")
    if args.seed + 2 * args.trials >= 2**63:
        raise OptionError("--seed", f"must be below 2**63 - 2 x trials (trial k runs with seed S + k, a 64-bit integer), got {args.seed}")
    scenario = load_scenario(args.scenario)
    set_name = args.set or ("seeds" if scenario.usbl is not None else "both")
    hydro = args.hydro if args.hydro is not None else (0.0 if set_name == "seeds" else PAPER_HYDRO)
    if not 0.0 <= hydro < 1.0:
        raise OptionError("--hydro", f"must lie in [0, 1), got {hydro}")
    out = Path(args.out) if args.out else Path("montecarlo") / f"{scenario.name}_{set_name}_n{args.trials}_s{args.seed}"
    assert scenario.path is not None  # load_scenario always names its file
    return Campaign(
        scenario=args.scenario,
        name=scenario.name,
        text=scenario.path.read_text(),
        ranges=dict(scenario.data["montecarlo"]),
        set=set_name,
        trials=args.trials,
        seed=args.seed,
        hydro=float(hydro),
        out=out,
        record=args.record,
    )


def _require_extras() -> None:
    import importlib.util

    missing = [m for m in ("distributed", "matplotlib", "pyarrow") if importlib.util.find_spec(m) is None]
    if missing:
        raise OptionError("montecarlo", f"needs {', '.join(missing)}: pip install 'auvdock[campaign]'")


def run_campaign(store: Store, trials: list[Trial], workers: int, scheduler: str | None) -> str | None:
    """Run the trials not yet in the store; None when every one ran, else why it stopped
    early (Ctrl-C, a lost scheduler); every finished trial is in the store either way."""
    todo = [t for t in trials if t.trial not in {r["trial"] for r in store.rows}]
    if not todo:
        store.begin(trials)
        return None
    try:
        with dask_client(workers, scheduler) as client:
            store.begin(trials)
            progress = Progress(len(trials), store.rows)

            def done(trial: Trial, row: dict, extras: dict) -> None:
                store.append(trial, row, extras)
                progress.update(row)

            try:
                execute(client, todo, done)
            finally:
                progress.close()
    except KeyboardInterrupt:
        return "interrupted"
    except RunError as err:
        return str(err)
    return None


def cmd_montecarlo(args) -> int:
    _require_extras()
    campaign = campaign_from_args(args)
    scheduler = scheduler_address(args)
    trials = trial_list(campaign)
    store = Store(campaign, args.resume)
    wall0 = time.perf_counter()
    stopped = run_campaign(store, trials, args.workers or os.cpu_count() or 1, scheduler)
    if (campaign.out / "campaign.json").exists():
        summary = campaign_report.write_report(campaign, trials, store.rows, store.paths(), time.perf_counter() - wall0)
        print(campaign_report.summary_table(summary))
    if stopped:
        kept = f"{len(store.rows)} of {len(trials)} trials kept in {store.rows_file}"
        print(f"auvdock: {stopped}: {kept}; the same command with --resume finishes the campaign", file=sys.stderr)
        return 130 if stopped == "interrupted" else 1
    missed = sum(not r["docked"] for r in store.rows)
    if missed:
        print(f"auvdock: {missed} of {len(store.rows)} trials did not dock (Eq. 67); their rows are in {store.rows_file}", file=sys.stderr)
        return 1
    return 0


def add_parser(sub) -> argparse.ArgumentParser:
    """The `montecarlo` subcommand of auvdock/cli.py."""
    p = sub.add_parser("montecarlo", help="Monte Carlo campaign of SITL runs on Dask (the paper's Sec. 5.2, Fig. 21)")
    p.add_argument("scenario", help="built-in scenario name (e.g. offline) or path to a TOML file")
    sets = "start / dock: the paper's two sets; both: 2 x N trials; seeds: only the run's seed varies (default: seeds for a scenario with [usbl], else both)"
    p.add_argument("--set", choices=SETS, help=sets)
    p.add_argument("--trials", type=int, default=200, help="trials per set (default 200)")
    p.add_argument("--hydro", type=float, help="coefficient groups drawn from U(1 - F, 1 + F) (default 0.1; 0 with --set seeds)")
    p.add_argument("--seed", type=int, default=0, help="campaign seed (default 0); trial k runs with seed S + k")
    p.add_argument("--workers", type=int, help="local worker processes (default: the number of cores)")
    p.add_argument("--scheduler", help="tcp://HOST:PORT of a running `dask scheduler` (or DASK_SCHEDULER_ADDRESS)")
    p.add_argument("--out", help="results directory (default montecarlo/<scenario>_<set>_n<N>_s<seed>)")
    p.add_argument("--resume", action="store_true", help="skip the trials already in DIR/trials.jsonl")
    p.add_argument("--record", action="store_true", help="also write each trial's recording, DIR/rrd/trial_NNNN.rrd")
    p.set_defaults(func=cmd_montecarlo)
    return p
