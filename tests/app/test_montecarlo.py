"""`auvdock montecarlo` (the paper's Sec. 5.2, Fig. 21) on Dask: reproducible draws, rows
identical whatever the number of workers, no trial lost or doubled when a worker dies or
the campaign is interrupted and resumed, a real Dask scheduler, each row's command
re-running its trial, and bad input refused before any trial runs.

The campaigns are small (a few trials of a 30 s scenario with the dock 12 m ahead)."""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import shlex
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from auvdock.campaign import Campaign
from auvdock.campaign.draws import BC_KEYS, trial_list
from auvdock.campaign.executor import FORK_CONFIG, LEAN_CONFIG
from auvdock.campaign.trial import PATH_STEP_S, STARTED, run_trial
from auvdock.cli import main
from auvdock.sim.vehicle import GROUPS

SHORT = (Path(__file__).resolve().parents[1] / "data" / "short.toml").read_text()  # 12 m in 30 s
TIMING = ("wall_time_s", "cpu_time_s", "worker", "plan_cpu_first_s", "plan_cpu_max_s", "replan_cpu_s")
BIN = Path(sys.executable).parent


@pytest.fixture(scope="module")
def short(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("scenario") / "short.toml"
    path.write_text(SHORT)
    return path


def flags(short: Path, out: Path, *more: str, trials: int = 2) -> list[str]:
    return ["montecarlo", str(short), "--set", "both", "--trials", str(trials), "--out", str(out), *more]


def rows_of(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]


def without_figures(monkeypatch) -> None:
    """The campaign's report without its figures and campaign.rrd (about 0.7 s of CPU a
    report), where a test's claim is the rows: the figures are test_the_report's."""
    import auvdock.campaign.report as report

    monkeypatch.setattr(report, "write_figures", lambda *args: [])


def comparable(rows: list[dict], out: Path) -> list[dict]:
    """Rows by trial without the timing columns, the command's directory made neutral."""
    keep = [{k: v for k, v in r.items() if k not in TIMING} for r in sorted(rows, key=lambda r: r["trial"])]
    for r in keep:
        r["command"] = r["command"].replace(str(out), "DIR")
    return keep


@pytest.fixture(scope="module")
def two_workers(short, tmp_path_factory) -> Path:
    """One campaign of 2 x 2 trials on two workers, shared by the tests below; its stdout
    is kept beside it (two.stdout)."""
    out = tmp_path_factory.mktemp("mc") / "two"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(flags(short, out, "--workers", "2")) == 0
    (out.parent / "two.stdout").write_text(printed.getvalue())
    return out


def _campaign(scenario, **kw) -> Campaign:
    return Campaign.create(str(scenario), **{"trials": 3, "seed": 7, "out": "/nonexistent/mc", **kw})


def test_draws_are_per_trial_and_within_the_ranges(short):
    both = trial_list(_campaign(short, set="both"))
    start = trial_list(_campaign(short, set="start"))
    dock = trial_list(_campaign(short, set="dock"))

    def key(t):
        return (t.set, t.index, t.seed, t.factors, t.columns_drawn)

    assert [key(t) for t in both] == [key(t) for t in start + dock]  # `both` is `start` plus `dock`
    assert [t.trial for t in both] == list(range(6)) and [t.seed for t in both] == [7, 8, 9] * 2
    for t in both:
        moved, fixed = (t.set, "dock" if t.set == "start" else "start")
        nominal = {"start": (0.0, 0.0, 5.0, 0.0), "dock": (12.0, 2.0, 5.5, 10.0)}
        for k, half, x in zip(BC_KEYS, (1.0, 1.0, 0.5, 5.0), nominal[moved], strict=True):
            assert abs(t.columns_drawn[f"{moved}_{k}"] - x) <= half and t.columns_drawn[f"{moved}_{k}"] != x
        assert [t.columns_drawn[f"{fixed}_{k}"] for k in BC_KEYS] == list(nominal[fixed])
        assert set(t.factors) == set(GROUPS) and all(0.9 <= f <= 1.1 for f in t.factors.values())
    assert len({t.columns_drawn["start_x"] for t in start}) == 3  # each trial its own draw
    seeds = trial_list(_campaign(short, set="seeds"))
    assert [t.command for t in seeds] == [f"auvdock run {short} --seed {s}" for s in (7, 8, 9)]  # hydro off in `seeds`


def test_a_trial_that_raises_is_a_failed_row(tmp_path, monkeypatch):
    """A run that cannot start (RunError: here raised by a stand-in for the simulation, as
    a real one does when the first DS estimate lies in zones no projection clears): the row
    says so and names the command. (An out-of-water first USBL fix, the example here once,
    is now rejected by the tracker, sim/ds_tracker.py.)"""
    import auvdock.sim.simulation as simulation
    from auvdock.errors import RunError

    def cannot_start(*args, **kwargs):
        raise RunError("the first DS estimate [12.0, 2.0, 5.5] lies inside no-fly zones that no projection clears")

    monkeypatch.setattr(simulation, "run", cannot_start)
    path = tmp_path / "online_short.toml"
    path.write_text(SHORT + "\n[usbl]\nsigma_coeff = 1.0\n")
    trial = trial_list(_campaign(path, set="seeds", trials=1))[0]
    row, extras = run_trial(trial)
    assert row["status"] == "failed" and row["docked"] is False and extras == {}
    assert row["error"].startswith("RunError: the first DS estimate") and row["drho_m"] is None
    assert row["command"] == f"auvdock run {path} --seed 7"


def test_default_set_is_seeds_online_and_both_offline():
    assert _campaign("online").set == "seeds"
    assert _campaign("offline").set == "both"
    assert _campaign("offline").hydro == 0.1


@pytest.mark.slow
def test_the_engine_gives_the_rows_of_trials_run_in_process(short, two_workers):
    # the cluster (its Dask configuration, LEAN_CONFIG, its processes) decides nothing: each row is the trial's own
    # (and so one worker or two give the same rows, whichever worker ran which trial)
    two = rows_of(two_workers)
    assert sorted(r["trial"] for r in two) == [0, 1, 2, 3]
    trials = trial_list(Campaign.create(str(short), "both", 2, out=two_workers))
    alone = [json.loads(json.dumps(run_trial(t)[0])) for t in trials]  # through JSON, as trials.jsonl holds them
    assert comparable(alone, two_workers) == comparable(two, two_workers)  # floats through repr: bit for bit
    assert all(r["status"] == "ok" and r["docked"] for r in two)
    assert len({r["worker"] for r in two}) == 2 and len({r["drho_m"] for r in two}) == 4


FORKED_WARM = """
import os
from multiprocessing import forkserver

from auvdock.campaign.executor import dask_client, fork_server_kept


def facts():
    import os

    from auvdock.sim.hydrodynamics import passive_callback

    return os.getppid(), passive_callback() != "undecided", blas_threads()  # the warm-up flew: the physics callback built


def blas_threads():  # the threads of each OpenBLAS loaded in this process (numpy's, scipy's)
    import ctypes

    import numpy  # noqa: F401  (its OpenBLAS loaded)

    counts = set()
    for path in {line.split()[-1] for line in open("/proc/self/maps") if "openblas" in line}:
        for name in ("scipy_openblas_get_num_threads64_", "scipy_openblas_get_num_threads"):
            get = getattr(ctypes.CDLL(path), name, None)
            if get is not None:
                counts.add(get())
    return counts


ONE = ({1},) if blas_threads() else (set(),)  # a worker's BLAS: one thread, as Dask gives a worker it spawns (none found: no OpenBLAS)


server = forkserver._forkserver
os.environ.pop("OPENBLAS_NUM_THREADS", None)
with dask_client(1, None) as outer:
    pid = server._forkserver_pid
    assert pid is not None and pid != os.getpid()
    assert list(outer.run(facts).values()) == [(pid, True, *ONE)]
    with dask_client(1, None) as inner:  # a second cluster of this process shares the server
        assert list(inner.run(facts).values()) == [(pid, True, *ONE)]
    assert server._forkserver_pid == pid  # still serving the first cluster
assert server._forkserver_pid is None  # stopped and waited for: its workers' CPU counts in this process's children
with fork_server_kept():  # kept from one cluster to the next (as this test session keeps it)
    with dask_client(1, None) as first:
        pid = server._forkserver_pid
    assert server._forkserver_pid == pid
    with dask_client(1, None) as second:
        assert list(second.run(facts).values()) == [(pid, True, *ONE)]
assert server._forkserver_pid is None
print("ok")
"""


@pytest.mark.slow
def test_local_workers_are_forked_warm_from_one_server_stopped_with_the_last_cluster():
    # the local workers start with the simulator imported and numba's code loaded, forked from
    # one server (auvdock/campaign/preload.py), which stops once no local cluster (nor a
    # fork_server_kept block) holds it. In a process of its own: this session keeps one server.
    proc = subprocess.run([sys.executable, "-c", FORKED_WARM], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr[-2000:]


@pytest.mark.slow
def test_a_rows_command_reruns_its_trial(two_workers, tmp_path, capsys):
    row = next(r for r in rows_of(two_workers) if r["set"] == "dock" and r["index"] == 1)
    argv = shlex.split(row["command"])
    assert argv[:3] == ["auvdock", "run", str(two_workers / "scenarios" / "trial_0003.toml")] and "--uncertainty" in argv
    capsys.readouterr()
    assert main([*argv[1:], "--no-record", "--json", str(tmp_path / "r.json")]) == 0
    again = json.loads((tmp_path / "r.json").read_text())
    assert (again["drho_m"], again["dpsi_deg"]) == (row["drho_m"], row["dpsi_deg"])
    printed = capsys.readouterr().out
    assert f"delta rho           {row['drho_m']:.3f} m" in printed
    assert f"result JSON         {tmp_path / 'r.json'}" in printed  # `run` names the files it wrote


@pytest.mark.slow
def test_the_report(two_workers):
    import pyarrow.parquet as pq
    import rerun

    rows = sorted(rows_of(two_workers), key=lambda r: r["trial"])
    table = pq.read_table(two_workers / "trials.parquet").to_pylist()
    assert [{k: r[k] for k in rows[0]} for r in table] == rows
    summary = json.loads((two_workers / "summary.json").read_text())
    assert summary["docked"] == summary["done"] == 4 and summary["pass_rate"] == 1.0
    assert summary["tolerance"] == {"drho_m": 0.6, "dpsi_deg": 9.0}
    drho = summary["sets"]["dock"]["metrics"]["drho_m"]
    values = [r["drho_m"] for r in rows if r["set"] == "dock"]
    assert drho["median"] == pytest.approx(float(np.median(values))) and drho["max"] == max(values)
    assert drho["worst"]["command"] == next(r["command"] for r in rows if r["drho_m"] == max(values))
    cpu = summary["sets"]["start"]["metrics"]["plan_cpu_max_s"]  # seconds, as its key says
    starts = [r["plan_cpu_max_s"] for r in rows if r["set"] == "start"]
    assert cpu["max"] == max(starts) == cpu["worst"]["value"] and cpu["median"] == pytest.approx(float(np.median(starts)))
    figures = ("fig21_boxplots.png", "capture_boxplots.png", "drho_dpsi.png", "paths_plan.png")
    written = ("summary.json", "trials.jsonl", "trials.parquet", *figures, "campaign.rrd")
    assert sorted(summary["files"]) == sorted(str(two_workers / f) for f in written)
    # the capture beside Eq. (67): counts from the rows, both disagreements listed
    assert summary["captured"] == sum(bool(r["captured"]) for r in rows) and sum(summary["outcomes"].values()) == 4
    assert summary["docked_not_captured"] == [r["trial"] for r in rows if r["docked"] and not r["captured"]]
    assert summary["captured_not_docked"] == [r["trial"] for r in rows if r["captured"] and not r["docked"]]
    times = [r["capture_time_s"] for r in rows if r["set"] == "dock" and r["capture_time_s"] is not None]
    assert summary["sets"]["dock"]["metrics"]["capture_time_s"]["median"] == pytest.approx(float(np.median(times)))
    for name in ("fig21_boxplots.png", "capture_boxplots.png", "drho_dpsi.png", "paths_plan.png"):
        assert (two_workers / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    entities = {c.entity_path for c in rerun.chunk.RrdReader(two_workers / "campaign.rrd").store().stream()}
    assert {f"/world/trials/{r['set']}/trial_{r['trial']:04d}" for r in rows} <= entities
    paths = [json.loads(line) for line in (two_workers / "paths.jsonl").read_text().splitlines()]
    assert sorted(p["trial"] for p in paths) == [0, 1, 2, 3]
    at_T = round(30.0 / PATH_STEP_S)  # short.toml's T: its path point is where Eq. (67) was measured
    end = {p["trial"]: p["xyz"][at_T] for p in paths}
    for r in rows:
        d = math.dist(end[r["trial"]], (r["dock_x"], r["dock_y"], r["dock_z"]))
        assert d == pytest.approx(r["drho_m"], abs=2e-3)


@pytest.mark.slow
def test_the_campaign_says_what_it_does_before_and_after_its_trials(two_workers):
    lines = (two_workers.parent / "two.stdout").read_text().splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("[1/4] "))
    last = max(i for i, line in enumerate(lines) if line.startswith("[4/4] ") or line.startswith("["))
    assert lines[first - 2] == "montecarlo: starting a local Dask cluster of 2 worker processes"
    assert lines[first - 1] == "montecarlo: 2 workers ready: running 4 trials"
    assert lines[last + 1] == "montecarlo: writing the report of 4 trials: summary.json, trials.parquet, the figures, campaign.rrd"
    summary = json.loads((two_workers / "summary.json").read_text())
    assert f"wall time {summary['wall_time_s']:.1f} s from this invocation's start to its report" in "\n".join(lines)
    assert summary["wall_time_s"] > sum(json.loads(r)["wall_time_s"] for r in (two_workers / "trials.jsonl").read_text().splitlines()) / 2
    assert lines[-1] == "written   " + ", ".join(summary["files"])


def _wait_for_rows(out: Path, n: int, proc, seconds: float = 60.0) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and proc.poll() is None:
        if (out / "trials.jsonl").exists() and len(rows_of(out)) >= n:
            return
        time.sleep(0.05)
    raise AssertionError(f"fewer than {n} rows in {out} after {seconds} s")


@pytest.mark.slow
def test_interrupted_then_resumed_keeps_every_trial_once(short, two_workers, tmp_path, monkeypatch):
    out = tmp_path / "interrupted"
    argv = flags(short, out, "--workers", "1")
    # SIGINT at its default action in the child, as a shell starts it: a runner in the background
    # inherits it ignored, and the campaign then ignored the Ctrl-C and finished (seen failing)
    proc = subprocess.Popen(
        [str(BIN / "auvdock"), *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        _wait_for_rows(out, 1, proc)  # three trials left to finish
        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C on a terminal: the whole process group
        printed, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130
    assert err.strip().splitlines() == [err.strip()] and "--resume" in err  # one line, no worker tracebacks
    assert "the figures were skipped: the same command with --report draws them" in err
    before = (out / "trials.jsonl").read_bytes()
    kept = len(before.splitlines())
    assert 1 <= kept < 4
    assert f"montecarlo: interrupted: writing summary.json and trials.parquet of the {kept} finished trials (the figures are skipped)" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["done"] == kept and (out / "trials.parquet").exists() and not (out / "fig21_boxplots.png").exists()
    assert main([*argv, "--report"]) == 1  # the report of the trials there, figures included; the campaign not finished
    assert (out / "fig21_boxplots.png").exists() and (out / "trials.jsonl").read_bytes() == before
    without_figures(monkeypatch)
    assert main([*argv, "--resume"]) == 0
    after = (out / "trials.jsonl").read_bytes()
    assert after.startswith(before)  # the earlier rows unchanged
    assert sorted(r["trial"] for r in rows_of(out)) == list(range(4))
    assert comparable(rows_of(out), out) == comparable(rows_of(two_workers), two_workers)  # interrupted and resumed: the same rows


@pytest.mark.slow
def test_a_ctrl_c_while_a_trials_line_is_synced_still_counts_the_trial(short, two_workers, tmp_path, monkeypatch):
    """A Ctrl-C that lands after a trial's line is in trials.jsonl but before the store has
    it in memory (during the line's fsync, where the interrupted-then-resumed test's signal
    often lands): the report counts that trial, as the file and --resume do. The trials'
    rows are two_workers' (the same campaign), handed over by a stand-in executor."""
    from auvdock.campaign import Campaign, runner
    from auvdock.campaign import store as store_module

    rows = {r["trial"]: r for r in rows_of(two_workers)}
    out = tmp_path / "cut"

    def execute(client, todo, on_done, on_retry):
        for t in todo:
            on_done(t, dict(rows[t.trial]), {})

    def append_line(path, text):
        real_append_line(path, text)
        if Path(path).name == "trials.jsonl" and len((out / "trials.jsonl").read_text().splitlines()) == 2:
            raise KeyboardInterrupt  # the second trial's line written, its fsync interrupted

    class Client:
        def scheduler_info(self):
            return {"workers": {"stand-in": {}}}

    real_append_line = store_module.append_line
    monkeypatch.setattr(runner, "execute", execute)
    monkeypatch.setattr(store_module, "append_line", append_line)
    campaign = Campaign.create(str(short), set="both", trials=2, seed=0, out=str(out))
    result = runner.run_campaign(campaign, client=Client(), figures=False)
    assert result.stopped == "interrupted" and len(rows_of(out)) == 2
    assert sorted(r["trial"] for r in result.rows) == sorted(r["trial"] for r in rows_of(out))
    assert json.loads((out / "summary.json").read_text())["done"] == 2


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def dask_cluster(two_workers):
    """A real Dask scheduler and two workers on 127.0.0.1, each a process of its own, without
    nannies (a killed worker stays dead: the other runs what it held) and with Dask's upkeep
    slowed as the local cluster's (auvdock/campaign/executor.py, LEAN_CONFIG). They are
    forked from the local clusters' fork server, which `two_workers` started and the session
    keeps (tests/app/dask_processes.py), so they start with distributed and the simulator
    imported; where there is no fork server they are spawned."""
    import multiprocessing

    from dask_processes import serve
    from distributed import Client

    context = multiprocessing.get_context("forkserver" if FORK_CONFIG else "spawn")
    address = f"tcp://127.0.0.1:{_free_port()}"
    procs = [context.Process(target=serve, args=(role, address, LEAN_CONFIG), daemon=True) for role in ("scheduler", "worker", "worker")]
    try:
        procs[0].start()
        with Client(address, timeout="30s") as client:
            for p in procs[1:]:
                p.start()
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for p in reversed(procs):
            if p.pid is not None:
                p.terminate()
        for p in procs:
            if p.pid is not None:
                p.join(20)
                if p.exitcode is None:
                    p.kill()
                    p.join(10)


@pytest.mark.slow
def test_scheduler_runs_the_same_campaign(dask_cluster, short, two_workers, tmp_path, monkeypatch):
    out = tmp_path / "remote"
    without_figures(monkeypatch)
    assert main(flags(short, out, "--scheduler", dask_cluster)) == 0
    rows = rows_of(out)
    assert comparable(rows, out) == comparable(rows_of(two_workers), two_workers)
    assert {r["worker"] for r in rows} <= _workers(dask_cluster)


def _workers(address: str) -> set[str]:
    from distributed import Client

    with Client(address, timeout="30s") as client:
        return set(client.scheduler_info()["workers"])


@pytest.mark.slow
def test_a_killed_worker_loses_no_trial(dask_cluster, short, two_workers, tmp_path):
    """SIGKILL a worker while it runs a trial (its start announced to the scheduler, the
    trial still in its hands): the scheduler retries it on the other, the campaign says so."""
    from distributed import Client

    out = tmp_path / "killed"
    env = {**os.environ, "DASK_SCHEDULER_ADDRESS": dask_cluster}
    with Client(dask_cluster, timeout="30s") as client:
        client.wait_for_workers(2, timeout=60)
        pids = client.run(os.getpid)
        earlier = len(client.get_events(STARTED))  # the starts of the campaigns before this one
        proc = subprocess.Popen([str(BIN / "auvdock"), *flags(short, out)], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            deadline, victim = time.monotonic() + 60, None
            while victim is None and time.monotonic() < deadline and proc.poll() is None:
                started = [m for _, m in client.get_events(STARTED)[earlier:]]
                held = client.processing()
                running = [m["worker"] for m in started if any(str(k).endswith(f"-{m['trial']}") for k in held.get(m["worker"], ()))]
                victim = running[0] if running else None
                time.sleep(0.02)
            assert victim is not None, "no worker was seen running a trial"
            os.kill(pids[victim], signal.SIGKILL)
            printed, err = proc.communicate(timeout=120)
        finally:
            if proc.poll() is None:
                proc.kill()
    assert proc.returncode == 0, err
    rows = rows_of(out)
    assert sorted(r["trial"] for r in rows) == list(range(4))  # every trial, exactly once
    assert "started again on tcp://" in printed and "the worker running it was lost" in printed
    assert comparable(rows, out) == comparable(rows_of(two_workers), two_workers)  # the retried trial's row too
    assert "Traceback" not in err


BAD_FLAGS = [
    (["--trials", "0"], "--trials"),
    (["--trials", "1000000000"], "--trials"),
    (["--hydro", "1.0"], "--hydro"),
    (["--hydro", "nan"], "--hydro"),
    (["--seed", "-1"], "--seed"),
    (["--workers", "0"], "--workers"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"], "--workers"),
    (["--scheduler", "127.0.0.1"], "--scheduler"),
    (["--resume"], "--resume"),
]


@pytest.mark.parametrize("extra, key", BAD_FLAGS)
def test_bad_flags_exit_2_before_any_trial(short, tmp_path, capsys, extra, key):
    out = tmp_path / "out"
    assert main(["montecarlo", str(short), "--trials", "2", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and (err[0].startswith(f"auvdock: {key}:") or err[0].startswith(f"auvdock: montecarlo: argument {key}:")), err
    assert not out.exists()


BAD_TABLES = [
    ("x = -1.0", "montecarlo.x"),
    ('psi_deg = "wide"', "montecarlo.psi_deg"),
    ("psi_deg = 200.0", "montecarlo.psi_deg"),
    ("roll_deg = 1.0", "montecarlo.roll_deg"),
    ("z = 25.0", "montecarlo.z"),  # draws reach the seabed
    ("z = inf", "montecarlo.z"),
]


@pytest.mark.parametrize("line, key", BAD_TABLES)
def test_bad_montecarlo_values_exit_2_before_any_trial(tmp_path, capsys, line, key):
    path = tmp_path / "bad.toml"
    path.write_text(SHORT.split("[montecarlo]")[0] + "[montecarlo]\n" + line + "\n")
    out = tmp_path / "out"
    assert main(["montecarlo", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f": {key}:" in err[0], err
    assert not out.exists()


def test_a_draw_outside_the_scenarios_limits_exits_2(tmp_path, capsys):
    path = tmp_path / "zmax.toml"
    path.write_text(SHORT.replace("[seabed]", "[limits]\nz_max = 5.8\n\n[seabed]"))  # the dock at 5.5 +- 0.5 m
    out = tmp_path / "out"
    assert main(["montecarlo", str(path), "--set", "dock", "--trials", "20", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "montecarlo: trial" in err[0] and "z_max" in err[0]
    assert not out.exists()
