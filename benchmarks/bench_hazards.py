"""Hazard re-plans: their CPU time and how soon a plan clear of a new zone is in force.

    python benchmarks/bench_hazards.py [--trials 20] [--seed 5000]
    python benchmarks/bench_hazards.py --from DIR
    python benchmarks/bench_hazards.py --evaluations
    python benchmarks/bench_hazards.py --before-tree DIR [--trials 40] [--seed 2000] [--chunk 10]


Flies the trials of `auvdock montecarlo offline --set hazards --seed S` (the same draws,
seeds and coefficient factors) one after the other on one core, and prints over every
re-plan whose cause is "hazard": its CPU time (time.process_time of the whole ladder, all
slices; median, 90th and 99th percentile, max), its planner evaluations, and the time from
the ping whose returns made or grew the blocking zone to the first plan in force after it
(simulated seconds: median, 90th, max), beside the trials' outcomes. The re-plan budget
is `[replan] max_evaluations` (1000 by default, sim/plan_manager.py): a count, so CPU
time is reported, never used. `--from DIR` reads the same figures from the rows of a
campaign already flown (`auvdock montecarlo offline --set hazards --out DIR`: its
trials.jsonl), with the trials that did not dock and why; its CPU times are then those of
the campaign's workers.

`--evaluations`: what one IDVD evaluation costs with Z no-fly zones (N = 50, residuals and
Jacobian; CPU ms, the least of 15 rounds of 100) and a solve's CPU per evaluation (at most
300 evaluations from the cold starts, the solver's own steps included), for Z = 0 to 60 zones
of 1-3 m across and beside the offline route, as a sonar makes them; the same parameters
for every Z (the zone-free plan's, which runs through the zones: the intrusions are
active). The figures the re-plan budget's calibration rests on (sim/plan_manager.py).

`--before-tree DIR`: the same trials flown in child processes, chunks of `--chunk` trials
alternating between the package at DIR (a tree in the package's import shape, e.g. a
`git archive` of another commit linked as .ci/typecheck does it; put first on the child's
PYTHONPATH) and this checkout, and both sides' figures with the ratios of their CPU
quantiles: a before/after measured in one run, both sides under the same load.
"""

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import _onecore  # noqa: F401  (must precede numpy)
import numpy as np

from auvdock.campaign.draws import Campaign, trial_list
from auvdock.campaign.trial import run_trial


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=5000)
    ap.add_argument("--from", dest="folder", type=Path, help="a hazards campaign's folder: its rows instead of flying trials")
    ap.add_argument("--evaluations", action="store_true", help="the CPU of one IDVD evaluation with 0-60 zones instead")
    ap.add_argument("--before-tree", metavar="DIR", help="compare with the package at DIR, chunks of trials alternating")
    ap.add_argument("--chunk", type=int, default=10, help="--before-tree: trials a child flies")
    ap.add_argument("--first", type=int, default=0, help=argparse.SUPPRESS)  # a child's first trial
    ap.add_argument("--rows", action="store_true", help=argparse.SUPPRESS)  # a child: its rows as JSON lines
    args = ap.parse_args()
    if args.evaluations:
        return evaluations()
    if args.before_tree:
        return compare(args.before_tree, args.trials, args.seed, args.chunk)
    if args.folder is not None:
        rows = [json.loads(line) for line in (args.folder / "trials.jsonl").read_text().splitlines() if line.strip()]
        what = f"{len(rows)} trials of {args.folder}"
    else:
        trials = trial_list(Campaign.create("offline", set="hazards", trials=args.first + args.trials, seed=args.seed))[args.first :]
        rows = [run_trial(trial)[0] for trial in trials]
        what = f"{args.trials} trials of --set hazards --seed {args.seed}"
        if args.rows:
            return print("\n".join(json.dumps(row) for row in rows))
    report(rows, what)


def report(rows: list[dict], what: str) -> np.ndarray:
    """The figures of the module docstring; returns the CPU quantiles (median, p90, p99, max, ms)."""
    cpu, latency = [], []
    for row in rows:
        cpu += json.loads(row.get("hazard_replan_cpu_s") or "[]")
        latency += json.loads(row.get("hazard_latencies_s") or "[]")
    docked = sum(bool(row["docked"]) for row in rows)
    contact = sum(row.get("ended") == "collision" for row in rows)
    cpu_ms, lat = 1e3 * np.array(cpu), np.array([v for v in latency if v is not None], dtype=float)
    print(f"{what}: {docked} docked, {contact} ended by a collision with a hazard")
    for row in rows:
        if not row["docked"]:
            why = row.get("fallback") or row.get("message") or row.get("error")
            print(f"  not docked: seed {row['seed']}: {row.get('ended')}, drho {row.get('drho_m')}, {why}")
    clear = [row["hazard_clearance_min_m"] for row in rows if row.get("hazard_clearance_min_m") is not None]
    if clear:
        print(f"smallest hull-to-hazard distance over the trials: {min(clear):.2f} m (MuJoCo's geom distance)")
    if not len(cpu_ms):
        return np.full(4, np.nan)
    q = np.percentile(cpu_ms, [50, 90, 99])
    print(f"hazard re-plans: {len(cpu_ms)}; CPU ms median {q[0]:.1f}, p90 {q[1]:.1f}, p99 {q[2]:.1f}, max {cpu_ms.max():.1f}")
    if len(lat):
        m = np.percentile(lat, [50, 90])
        print(f"from the ping to a plan in force: median {m[0]:.2f} s, p90 {m[1]:.2f} s, max {lat.max():.2f} s (simulated)")
    return np.array([*q, cpu_ms.max()])


def compare(tree: str, trials: int, seed: int, chunk: int) -> None:
    """--before-tree: chunks of trials in children, alternating between the trees (which
    goes first alternates too); each side's figures and the ratios after / before."""
    rows: dict[str, list[dict]] = {"before": [], "after": []}
    loads = [os.getloadavg()[0]]
    for i, first in enumerate(range(0, trials, chunk)):
        for side in ("before", "after") if i % 2 == 0 else ("after", "before"):
            env = dict(os.environ)
            if side == "before":
                env["PYTHONPATH"] = os.pathsep.join([tree, *filter(None, [env.get("PYTHONPATH")])])
            n = min(chunk, trials - first)
            cmd = [sys.executable, __file__, "--trials", str(n), "--seed", str(seed), "--first", str(first), "--rows"]
            out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout
            rows[side] += [json.loads(line) for line in out.splitlines() if line.startswith("{")]
            loads.append(os.getloadavg()[0])
    print(f"load average (1 min) over the run: {min(loads):.1f}-{max(loads):.1f}")
    where = {"before": tree, "after": "this checkout"}
    q = {side: report(r, f"{side} ({where[side]}): {trials} trials of --set hazards --seed {seed}") for side, r in rows.items()}
    ratio = q["after"] / q["before"]
    print(f"CPU after / before: median {ratio[0]:.2f}, p90 {ratio[1]:.2f}, p99 {ratio[2]:.2f}, max {ratio[3]:.2f}")


def _zones(problem, count: int, rng) -> tuple:
    """`count` zones of 1-3 m radius, two in three in a band across the straight route at
    40-70% of the way, the others beside it, none holding the start or the DS."""
    from auvdock.guidance.problem import Obstacle

    a, b = np.array(problem.x0[:3]), np.array(problem.xf[:3])
    e = (b - a) / np.linalg.norm(b - a)
    across = np.array([-e[1], e[0], 0.0]) / np.hypot(e[0], e[1])
    out = []
    while len(out) < count:
        band = len(out) % 3 != 2
        c = a + rng.uniform(0.4, 0.7) * (b - a) + across * (rng.uniform(-8.0, 8.0) if band else rng.choice([-1, 1]) * rng.uniform(12.0, 25.0))
        c[2] = float(np.clip(c[2] + rng.uniform(-3.0, 3.0), 2.0, problem.limits.z_max - 2.0))
        r = float(rng.uniform(1.0, 3.0))
        if min(np.linalg.norm(c - a), np.linalg.norm(c - b)) > r + 3.0:
            out.append(Obstacle(tuple(float(v) for v in c), r))
    return tuple(out)


def evaluations():
    import time
    from dataclasses import replace

    from auvdock.guidance.idvd import IDVD
    from auvdock.scenarios import load_scenario

    base = load_scenario("offline").problem
    base = replace(base, obstacles=())
    gen = IDVD(50)
    p = gen.solve(base).params
    print("zones  residuals  evaluation ms  solve: evaluations, ms each")
    for count in (0, 4, 8, 15, 30, 60):
        problem = replace(base, obstacles=_zones(base, count, np.random.default_rng(count)))
        ev = gen.evaluate(problem, p, full=False, jac=True)
        best = np.inf
        for _ in range(15):
            c0 = time.process_time()
            for _ in range(100):
                gen.evaluate(problem, p, full=False, jac=True)
            best = min(best, (time.process_time() - c0) / 100)
        c0 = time.process_time()
        traj = gen.solve(problem, max_evaluations=300)
        solve = (time.process_time() - c0) / traj.extras["evaluations"]
        print(f"{count:5d}  {ev['residuals'].shape[1]:9d}  {1e3 * best:13.3f}  {traj.extras['evaluations']:18d}, {1e3 * solve:.3f}")


if __name__ == "__main__":
    main()
