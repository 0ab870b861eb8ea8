"""Monte Carlo campaigns on Dask: the 1 -> 2 worker speed-up and the engine's per-trial
overhead, measured in the same run; with --full also the paper's 400 offline trials.

    python benchmarks/bench_montecarlo.py [--trials 12] [--repeat 2] [--full [--out DIR]]

- speed-up: `offline --set start --trials K` on a fresh LocalCluster of 1 and then of 2
  workers, alternated --repeat times; wall time from the first submission to the last
  result (cluster start-up and the report excluded); the ratio of the medians.
- engine overhead per trial (2 workers): from Dask's task stream, for each trial the
  worker-side time around the trial function (task deserialisation, result
  serialisation: the task's compute span minus the trial's own wall time) plus the gap
  until the same worker starts its next trial (scheduling, transfer of the result and of
  the next task), as a share of the trials' own wall time. The last trial of each worker
  has no next one: the tail, when one worker idles while the other finishes, is not the
  engine's and is reported apart as the campaign's efficiency (sum of trial wall times over
  workers x wall time).
- per run: how many trials ran at once (sum of the trials' wall times over the campaign's
  wall time: the engine's parallelism) and the share of a core each trial had (its CPU
  time over its wall time). On a host shared with other jobs the second falls when the
  other jobs take a core, and the wall-time speed-up with it: read the two together.
- --full: `auvdock montecarlo offline --set both --trials 200 --workers 2` as a user runs
  it (a subprocess: start-up, 400 trials, report), its wall time and docked count.
- --overhead K: where a campaign's CPU goes beyond its runs'. `auvdock montecarlo offline
  --set both --trials K --workers 2` as a subprocess; its CPU and that of every process it
  started (the scheduler, the nannies, the workers: getrusage(RUSAGE_CHILDREN), counted
  once each has exited and been waited for) minus the runs' own CPU (the rows'
  cpu_time_s: the trial function's process time on its worker), per trial; and the
  parts of it that the command's own phases report (cluster start, the report).
  --overhead-of "ARGS" does the same for `auvdock montecarlo ARGS --workers 2` (a sweep, say).
- --engine K, --bench-seeds S (either or both): the engine as it was and as it is, its arms
  alternated --repeat times in one run, each arm a subprocess whose CPU in all processes is
  counted (getrusage of it and of every process it started, each waited for): (a)
  `montecarlo offline --set both --trials K --workers 2` through run_campaign (its report
  and figures included); (b) --bench-seeds S: `benchmark --suite quick --seeds S --planners
  idvd,baseline --workers 2`, every condition. The arms (--arms, default all three), each
  the engine of a commit reproduced by switches on today's code (the simulator is today's
  in every arm): "wave" is 764fa0a's (Dask's default upkeep: LEAN_CONFIG emptied; each
  benchmark campaign its own Client to the shared scheduler and its own figures and
  campaign.rrd; workers spawned, each importing the simulator: FORK_CONFIG emptied and the
  old preparation); "session" is 34b1baf's (the lean upkeep and one client, workers
  spawned as in "wave"); "after" is the code as it is (workers forked from the warm server,
  auvdock/campaign/preload.py). Per arm: wall, CPU, the runs' own CPU (the rows'
  cpu_time_s) and the rest per trial; each arm's ratio to "after"; and whether the rows
  are the same bit for bit, timing columns aside (a difference fails the script).
  `--before-tree DIR` adds the arm "tree" (put first unless --arms says otherwise): the
  engine and the simulator of the package at DIR (a tree in the package's import shape,
  e.g. a `git archive` of another commit linked as .ci/typecheck does it; first on the
  arm's PYTHONPATH, so its workers and their fork server fly it too), run as "after" is:
  the simulator before and after a change, both sides in one run under the same load.

Wall times on a shared host are noisy: compare the ratios, not the seconds.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from distributed import get_task_stream

from auvdock.campaign import Campaign
from auvdock.campaign.draws import trial_list
from auvdock.campaign.executor import dask_client, execute


def campaign(trials: int, out: Path) -> Campaign:
    return Campaign.create("offline", "start", trials, seed=0, out=out)


def timed_campaign(workers: int, trials: list) -> tuple[float, list[dict], list[dict]]:
    rows: list[dict] = []
    with dask_client(workers, None) as client:
        with get_task_stream(client) as stream:
            t0 = time.perf_counter()
            execute(client, trials, lambda t, row, extras: rows.append(row))
            wall = time.perf_counter() - t0
        tasks = stream.data
    return wall, rows, tasks


def engine_overhead(rows: list[dict], tasks: list[dict]) -> tuple[float, float, float]:
    """(engine time / the trials' wall time, mean seconds a trial around the trial function,
    mean gap to the next trial), over the trials with a next trial on the same worker."""
    own = {r["trial"]: r["wall_time_s"] for r in rows}
    by_worker: dict[str, list[tuple[float, float, float]]] = {}
    for task in tasks:
        compute = next(s for s in task["startstops"] if s["action"] == "compute")
        trial = int(str(task["key"]).rsplit("-", 1)[1])
        by_worker.setdefault(task["worker"], []).append((compute["start"], compute["stop"], own[trial]))
    around, gaps, counted, n = 0.0, 0.0, 0.0, 0
    for spans in by_worker.values():
        spans.sort()
        for (start, stop, wall), (next_start, _, _) in itertools.pairwise(spans):
            around += stop - start - wall
            gaps += next_start - stop
            counted += wall
            n += 1
    return (around + gaps) / counted, around / max(n, 1), gaps / max(n, 1)


def speedup(trials_n: int, repeat: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        trials = trial_list(campaign(trials_n, Path(tmp) / "c"))
    walls: dict[int, list[float]] = {1: [], 2: []}
    overheads, efficiencies, around, gaps = [], [], [], []
    for _ in range(repeat):
        for workers in (1, 2):
            wall, rows, tasks = timed_campaign(workers, trials)
            walls[workers].append(wall)
            assert len(rows) == trials_n and all(r["status"] == "ok" for r in rows)
            if workers == 2:
                share, a, g = engine_overhead(rows, tasks)
                overheads.append(share)
                around.append(a)
                gaps.append(g)
                efficiencies.append(sum(r["wall_time_s"] for r in rows) / (2 * wall))
            busy = sum(r["wall_time_s"] for r in rows)
            core = sum(r["cpu_time_s"] for r in rows) / busy
            at_once = f"{busy / wall:.2f} trials at once, each with {100 * core:.0f}% of a core"
            print(f"  {workers} worker(s): {wall:6.2f} s wall for {trials_n} trials; {at_once}", flush=True)
    w1, w2 = statistics.median(walls[1]), statistics.median(walls[2])
    print(f"speed-up 1 -> 2 workers: {w1 / w2:.2f}x  (median wall {w1:.2f} s vs {w2:.2f} s, {repeat} alternated runs each)")
    print(f"  pairs: {', '.join(f'{a / b:.2f}x' for a, b in zip(walls[1], walls[2], strict=True))}; campaign offline --set start --trials {trials_n}")
    runs = ", ".join(f"{100 * o:.2f}%" for o in overheads)
    print(f"engine overhead per trial (2 workers): {100 * statistics.median(overheads):.2f}% of the trial's own wall time (runs: {runs})")
    a, g = 1e3 * statistics.median(around), 1e3 * statistics.median(gaps)
    print(f"  of which around the trial function {a:.2f} ms, gap to the next trial {g:.2f} ms (medians of the runs' means)")
    print(f"campaign efficiency (2 workers, tail included): {100 * statistics.median(efficiencies):.1f}% (sum of trial wall times / (2 x wall))")


def full(out: Path) -> None:
    cmd = [str(Path(sys.executable).parent / "auvdock"), "montecarlo", "offline", "--set", "both", "--trials", "200", "--workers", "2", "--out", str(out)]
    print("running:", " ".join(cmd[1:]), flush=True)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, check=False, stdout=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    summary = json.loads((out / "summary.json").read_text())
    print(proc.stdout[proc.stdout.find("campaign  ") :])
    print(f"full campaign: {summary['docked']} of {summary['done']} docked, {wall:.1f} s wall for the whole command (exit {proc.returncode}), results in {out}")


def overhead(campaign_args: list[str], out: Path) -> None:
    """The campaign's CPU beyond its runs' own, per trial (the module docstring)."""
    import resource

    cmd = [str(Path(sys.executable).parent / "auvdock"), "montecarlo", *campaign_args, "--workers", "2", "--out", str(out)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=False, stdout=subprocess.DEVNULL, cwd=_neutral())
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    total = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    rows = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    own = sum(r["cpu_time_s"] for r in rows)
    n = len(rows)
    print(f"campaign {' '.join(cmd[1:-2])}: {wall:.1f} s wall, {total:.1f} s CPU in all processes, the runs' own {own:.1f} s")
    print(f"  per trial: {total / n:.3f} s CPU, of which the run {own / n:.3f} s and the rest (overhead) {(total - own) / n:.3f} s ({n} trials)")
    print(f"  load average (1, 5, 15 min) at the end: {', '.join(f'{x:.1f}' for x in os.getloadavg())}; results in {out}")


TIMING = ("wall_time_s", "cpu_time_s", "worker", "plan_cpu_first_s", "plan_cpu_max_s", "replan_cpu_s", "hazard_replan_cpu_s")


# The campaigns' working folder: one without an auvdock/ in it. The local cluster's fork
# server is started with `python -c`, which puts the working folder first on sys.path, so
# started from a checkout its workers would import that checkout's package before the one
# on PYTHONPATH (--before-tree's arm, or `PYTHONPATH=TREE ... --overhead K`).
def _neutral() -> str:
    return tempfile.mkdtemp(prefix="bench_mc_cwd_")  # empty


ARMS = ("wave", "session", "after")
ALL_ARMS = ("tree", *ARMS)  # "tree": --before-tree's package, flown as "after" is


def _import_only() -> None:
    """A worker's preparation before the warm server: the simulator imported, nothing flown."""
    import auvdock.sim.simulation  # noqa: F401


def arm(name: str, what: str, size: int, out: Path) -> None:
    """One arm of --engine, run in a subprocess of its own (see the module docstring)."""
    from auvdock.campaign import executor, run_campaign

    before = name == "wave"
    if name in ("wave", "session"):
        executor.FORK_CONFIG = {}
        executor.import_sim = _import_only  # type: ignore[assignment]
    if before:
        executor.LEAN_CONFIG = {}
    if what == "campaign":
        run_campaign(Campaign.create("offline", "both", size, seed=0, out=out), workers=2)
        return
    from auvdock.benchmark import Benchmark, run_benchmark, runner

    bench = Benchmark.create(["idvd", "baseline"], "quick", size, None, out)
    if before:
        shared = runner.run_campaign

        def own_client(campaign, *, client, **kw):
            return shared(campaign, scheduler=client.scheduler.address, **kw)

        runner.run_campaign = own_client  # type: ignore[assignment]
    run_benchmark(bench, workers=2, progress=None, campaign_figures=before)


def _rows(out: Path) -> list[dict]:
    """Every campaign's rows in trial order (trials.jsonl holds them as they finished), the
    timing columns left out, the folder made neutral."""
    rows: list[dict] = []
    for f in sorted(out.rglob("trials.jsonl")):
        rows += sorted((json.loads(line) for line in f.read_text().splitlines()), key=lambda r: r["trial"])
    return [{k: (v.replace(str(out), "DIR") if isinstance(v, str) else v) for k, v in r.items() if k not in TIMING} for r in rows]


def engine(what: str, size: int, repeat: int, arms: tuple[str, ...], tree: str | None = None) -> None:
    """--engine: the arms alternated, each in a subprocess; CPU in all processes. The arm
    "tree" is "after" with the package at `tree` first on its PYTHONPATH."""
    import resource

    runs: dict[str, list[tuple[float, float, float, int]]] = {name: [] for name in arms}
    rows: dict[str, list] = {}
    for _ in range(repeat):
        for name in arms:
            out = Path(tempfile.mkdtemp(prefix=f"bench_engine_{name}_")) / what
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            env = dict(os.environ)
            if name == "tree":
                assert tree is not None
                env["PYTHONPATH"] = os.pathsep.join([tree, *filter(None, [env.get("PYTHONPATH")])])
            child = "after" if name == "tree" else name
            cmd = [sys.executable, os.path.abspath(__file__), "--arm", child, "--what", what, "--size", str(size), "--out", str(out)]
            subprocess.run(cmd, check=True, env=env, cwd=out.parent)
            wall = time.perf_counter() - t0
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
            mine = [json.loads(line) for f in out.rglob("trials.jsonl") for line in f.read_text().splitlines()]
            own = sum(r["cpu_time_s"] for r in mine)
            runs[name].append((wall, cpu, own, len(mine)))
            rows.setdefault(name, _rows(out))
            assert _rows(out) == rows[name], f"{name}: the rows differ between repeats"
            n = len(mine)
            rest = f"rest {(cpu - own) / n:.3f} s a trial ({n} trials)"
            print(f"  {name:6s} {what}: {wall:6.1f} s wall, {cpu:6.1f} s CPU in all processes, runs' own {own:6.1f} s, {rest}", flush=True)
    med = {k: [statistics.median(x[i] for x in v) for i in range(3)] for k, v in runs.items()}
    last = arms[-1]
    n = runs[last][0][3]
    wa, ca, oa = med[last]
    for name in arms[:-1]:
        wb, cb, ob = med[name]
        cpu = f"CPU {cb:.1f} s -> {ca:.1f} s ({cb / ca:.2f}x); wall {wb:.1f} s -> {wa:.1f} s ({wb / wa:.2f}x)"
        print(f"{what} ({n} trials, medians of {repeat}), {name} -> {last}: {cpu}")
        rest = f"{(cb - ob) / n:.3f} s -> {(ca - oa) / n:.3f} s a trial ({(cb - ob) / (ca - oa):.2f}x)"
        print(f"  overhead beyond the runs: {rest}; the runs' own {ob / n:.3f} s -> {oa / n:.3f} s a trial")
    same = all(rows[name] == rows[last] for name in arms)
    print(f"  rows the same bit for bit in every arm (timing columns aside): {same}")
    if not same:
        raise SystemExit("the rows differ between the arms")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=12, help="trials of the speed-up campaign")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--full", action="store_true", help="also the 400 offline trials with 2 workers")
    ap.add_argument("--out", default=None, help="--full: results directory (default: a new temporary one)")
    ap.add_argument("--overhead", type=int, metavar="K", help="only the overhead of `montecarlo offline --set both --trials K`")
    ap.add_argument("--overhead-of", metavar="ARGS", help="only the overhead of `montecarlo ARGS --workers 2` (ARGS quoted, e.g. a sweep)")
    ap.add_argument("--engine", type=int, metavar="K", help="before/after: `montecarlo offline --set both --trials K --workers 2`")
    ap.add_argument("--bench-seeds", type=int, metavar="S", help="before/after: `benchmark --suite quick --seeds S --workers 2`")
    ap.add_argument("--arms", default=None, help=f"--engine's arms, in order, the last the one compared with (of {', '.join(ALL_ARMS)})")
    ap.add_argument("--before-tree", metavar="DIR", help="--engine: the arm 'tree', the package at DIR (module docstring)")
    ap.add_argument("--arm", choices=ARMS, help=argparse.SUPPRESS)  # one arm of --engine
    ap.add_argument("--what", choices=("campaign", "benchmark"), help=argparse.SUPPRESS)
    ap.add_argument("--size", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.arm:
        arm(args.arm, args.what, args.size, Path(args.out))
        return
    if args.engine or args.bench_seeds:
        arms = tuple(args.arms.split(",")) if args.arms else (("tree",) if args.before_tree else ()) + ARMS
        if not set(arms) <= set(ALL_ARMS) or len(arms) < 2 or ("tree" in arms) != bool(args.before_tree):
            ap.error(f"--arms: two or more of {', '.join(ALL_ARMS)} ('tree' with --before-tree), got {args.arms!r}")
        if args.engine:
            engine("campaign", args.engine, args.repeat, arms, args.before_tree)
        if args.bench_seeds:
            engine("benchmark", args.bench_seeds, args.repeat, arms, args.before_tree)
        return
    if args.overhead or args.overhead_of:
        campaign_args = shlex.split(args.overhead_of) if args.overhead_of else ["offline", "--set", "both", "--trials", str(args.overhead)]
        overhead(campaign_args, Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="bench_mc_")) / "campaign")
        return
    speedup(args.trials, args.repeat)
    if args.full:
        full(Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="bench_mc_")) / "offline_both")


if __name__ == "__main__":
    main()
