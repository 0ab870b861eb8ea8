"""One campaign trial end to end in CPU (time.process_time): where a trial's time goes, and
what a worker process costs before its first trial.

    python benchmarks/bench_trial.py [--scenario offline] [--set both] [--trials 6]
    python benchmarks/bench_trial.py --before-tree DIR [--trials 5] [--rounds 4]

- A worker's start, in fresh interpreters (the CPU of each child, getrusage, its exit
  included): Python with `distributed` imported (what a spawned Dask worker is before it
  prepares), then with the worker's preparation too (`trial.import_sim`: the simulator
  and the built-in planners imported, numba's compiled routines loaded by a short flight).
  A spawned worker pays the second; a worker forked from the local cluster's warm server
  (auvdock/campaign/preload.py) pays neither: the server pays it once a cluster.
- The trials of `auvdock montecarlo SCENARIO --set SET` (campaign seed 0), run in this
  process after that preparation, each split into: the scenario built from the trial's
  tables (no file); the world (the MJCF compiled: vehicle, funnel, zones, hazards); the
  planner's set-up; the rest of the simulation's set-up (the first plan among it); the
  loop's physics (World.step: MuJoCo and the hydrodynamics callback); the loop's rest
  (estimation, guidance, control, actuators, the log, the monitor, the terminal phase);
  and the result, the row's columns and the path kept. Each trial's row is checked equal,
  timing columns aside, to `run_trial`'s for the same trial (the split measures the run a
  campaign flies), and the sum of the parts against `run_trial`'s own CPU.

--before-tree DIR: a trial's CPU before and after a change, in one run: children alternating
between the package at DIR (first on PYTHONPATH; a tree as .ci/typecheck lays it out) and
this checkout, --rounds a side, each running `run_trial` on every trial of the campaign
after `trial.import_sim` (as a warm worker does); the median of the rows' cpu_time_s a side
and their ratio, and whether both sides' rows are the same (timing columns aside). BLAS
threads spin on a free core after the planner's linear algebra and count as the trial's
CPU: set OPENBLAS_NUM_THREADS=1, as a campaign's workers have it, to measure what a
campaign pays.

CPU time on a shared host is inflated by the other jobs (caches, cores): read the shares,
not the milliseconds.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time

from auvdock.campaign.draws import PLAN_NODES, Campaign, trial_list
from auvdock.campaign.trial import RESULT_COLUMNS, _result_columns, import_sim, run_trial
from auvdock.guidance.planners import make_planner
from auvdock.scenarios import load_scenario
from auvdock.sim.simulation import RunConfig, Simulation, build_world

TIMING = ("wall_time_s", "cpu_time_s", "worker", "plan_cpu_first_s", "plan_cpu_max_s", "replan_cpu_s", "hazard_replan_cpu_s")
PARTS = ("scenario", "world", "planner", "set-up", "physics", "loop rest", "result")


def child_cpu(code: str) -> float:
    """CPU of a fresh interpreter running `code`, its start and exit included."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-c", code], check=True)
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def phases(trial) -> tuple[dict[str, float], dict]:
    """One trial's CPU by part, and its row's result columns."""
    T = time.process_time
    t0 = T()
    scenario = load_scenario(trial.tables, trial.scenario_name)
    config = RunConfig(method=trial.method, nodes=PLAN_NODES, seed=trial.seed, noise=scenario.estimator, uncertainty=dict(trial.factors))
    t1 = T()
    world = build_world(scenario, config)
    t2 = T()
    planner, _ = make_planner(config.method, config.nodes, scenario.problem)
    t3 = T()
    sim = Simulation(scenario, config, planner=planner, world=world)
    t4 = T()
    physics = [0.0]
    step = world.step

    def timed(n: int = 1) -> None:
        a = T()
        step(n)
        physics[0] += T() - a

    world.step = timed  # type: ignore[method-assign]
    while sim.step():
        pass
    t5 = T()
    result, log = sim.result(), sim.log()
    columns = _result_columns(result)
    path = log.position[:: max(1, round(0.5 / float(log.t[1] - log.t[0])))].round(3).tolist()
    t6 = T()
    parts = {"scenario": t1 - t0, "world": t2 - t1, "planner": t3 - t2, "set-up": t4 - t3}
    parts |= {"physics": physics[0], "loop rest": t5 - t4 - physics[0], "result": t6 - t5}
    assert path, "a run logs its path"
    return parts, columns


def rows(scenario: str, set_name: str, trials: int) -> list[dict]:
    """--rows: every trial of the campaign by run_trial, after the worker's preparation."""
    import_sim()
    return [run_trial(t)[0] for t in trial_list(Campaign.create(scenario, set_name, trials, seed=0, out="/nonexistent/bench_trial"))]


def compare(args) -> None:
    """--before-tree: children alternating between the tree and this checkout (module docstring)."""
    sides: dict[str, list[list[dict]]] = {"before": [], "after": []}
    for _ in range(args.rounds):
        for side, runs in sides.items():
            env = dict(os.environ)
            if side == "before":
                env["PYTHONPATH"] = os.pathsep.join([args.before_tree, *filter(None, [env.get("PYTHONPATH")])])
            cmd = [sys.executable, __file__, "--scenario", args.scenario, "--set", args.set, "--trials", str(args.trials), "--rows"]
            runs.append(json.loads(subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout))
    median = {side: statistics.median(r["cpu_time_s"] for run in runs for r in run) for side, runs in sides.items()}

    def untimed(run: list[dict]) -> list[dict]:
        return [{k: v for k, v in r.items() if k not in TIMING} for r in run]

    same = all(untimed(run) == untimed(sides["after"][0]) for runs in sides.values() for run in runs)
    n, (b, a) = len(sides["after"][0]), (median["before"], median["after"])
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"load average (1, 5, 15 min) at the end: {load}; OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    print(f"a trial ({args.rounds} children x {n} trials a side): median {b:.3f} -> {a:.3f} s CPU ({b / a:.2f}x); rows the same: {same}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="offline")
    ap.add_argument("--set", default="both")
    ap.add_argument("--trials", type=int, default=6, help="trials of the campaign (per set)")
    ap.add_argument("--before-tree", metavar="DIR", help="a trial's CPU here against the package at DIR, children alternating")
    ap.add_argument("--rounds", type=int, default=4, help="--before-tree: children a side")
    ap.add_argument("--rows", action="store_true", help=argparse.SUPPRESS)  # a child's answer
    args = ap.parse_args()
    if args.rows:
        print(json.dumps(rows(args.scenario, args.set, args.trials)))
        return
    if args.before_tree:
        compare(args)
        return
    bare = child_cpu("import distributed")
    prepared = child_cpu("import distributed\nfrom auvdock.campaign.trial import import_sim\nimport_sim()")
    print(f"a worker's start (fresh interpreters, exit included): Python with distributed {bare:.2f} s CPU; with the preparation {prepared:.2f} s")
    print(f"  (a spawned worker pays {prepared - bare:.2f} s beyond distributed; one forked from the warm server pays neither)")
    import distributed  # noqa: F401  (a worker has it: run_trial's announcement imports it otherwise)

    import_sim()
    trials = trial_list(Campaign.create(args.scenario, args.set, args.trials, seed=0, out="/nonexistent/bench_trial"))
    shares: dict[str, list[float]] = {p: [] for p in PARTS}
    for trial in trials:
        parts, columns = phases(trial)
        row, _ = run_trial(trial)
        same = {k: columns.get(k) for k in RESULT_COLUMNS if k not in TIMING} == {k: row.get(k) for k in RESULT_COLUMNS if k not in TIMING}
        assert same, f"trial {trial.trial}: the split run's result differs from run_trial's"
        total = sum(parts.values())
        for p in PARTS:
            shares[p].append(parts[p] / total)
        line = ", ".join(f"{p} {1e3 * parts[p]:.1f}" for p in PARTS)
        print(f"trial {trial.trial} ({trial.set}): {total:.3f} s CPU (run_trial {row['cpu_time_s']:.3f} s): {line} ms")
    print(f"median shares over {len(trials)} trials: " + ", ".join(f"{p} {100 * statistics.median(shares[p]):.1f}%" for p in PARTS))


if __name__ == "__main__":
    main()
