"""IDVD solve CPU time on the offline scenario, one core: the median and spread over repeated
solves at N = 15, 25, 50, 75, then a sweep over 200 boundary conditions drawn from the
paper's Monte Carlo ranges (Sec. 5.2) at N = 50.

    python benchmarks/bench_idvd.py [--repeat 30] [--sweep 200] [--seed 1]

Set-up (basis matrices, the factorisation of Eq. 55) is done once per node count and
reported apart (CPU time); the timed part is `IDVD.solve` alone, its `cpu_time_s`
(time.process_time). The sweep: the first half varies the start (x0 +- 5 m, y0 +- 5 m,
z0 +- 2 m, psi0 +- 20 deg, uniform), the second half the dock likewise; every solve is cold.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import _onecore  # noqa: F401  (must precede numpy)
import numpy as np

from auvdock.guidance.idvd import IDVD
from auvdock.guidance.problem import Problem
from auvdock.guidance.propagate import propagate
from auvdock.scenarios import load_scenario

SPREAD = np.array([5.0, 5.0, 2.0, math.radians(20.0)])  # x, y, z, psi half-widths (Sec. 5.2)


def monte_carlo_problems(problem: Problem, count: int, seed: int) -> list[Problem]:
    """`count` problems: the first half with x, y, z, psi of the start drawn uniformly within
    SPREAD of the nominal, the second half with those of the dock (Sec. 5.2)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        key = "x0" if i < count // 2 else "xf"
        state = np.array(getattr(problem, key), dtype=float)
        state[:4] += rng.uniform(-SPREAD, SPREAD)
        out.append(replace(problem, **{key: tuple(state)}))
    return out


def table(problem: Problem, repeat: int) -> None:
    print(f"{'N':>4} {'setup ms':>9} {'median ms':>10} {'p10 ms':>8} {'p90 ms':>8} {'evals':>6} {'J':>8} {'drho m':>8} {'dpsi deg':>9}")
    for n in (15, 25, 50, 75):
        t0 = time.process_time()
        gen = IDVD(n)
        setup = time.process_time() - t0
        times = []
        for _ in range(repeat):
            traj = gen.solve(problem)
            times.append(traj.cpu_time_s)
        _, err = propagate(traj, problem)
        ms = 1e3 * np.array(times)
        print(
            f"{n:>4} {setup * 1e3:>9.2f} {np.median(ms):>10.2f} {np.percentile(ms, 10):>8.2f} {np.percentile(ms, 90):>8.2f} "
            f"{traj.extras['evaluations']:>6} {traj.J:>8.5f} {err.drho_m:>8.3f} {err.dpsi_deg:>9.3f}"
        )


def sweep(problem: Problem, count: int, seed: int, nodes: int = 50) -> list:
    gen = IDVD(nodes)
    trajs = [gen.solve(p) for p in monte_carlo_problems(problem, count, seed)]
    ms = 1e3 * np.array([t.cpu_time_s for t in trajs])
    evals = np.array([t.extras["evaluations"] for t in trajs])
    feasible = sum(t.success for t in trajs)
    print(f"\nsweep: {count} boundary conditions (Sec. 5.2 ranges, seed {seed}), N = {nodes}, cold solves")
    print(f"CPU ms: median {np.median(ms):.2f}, p90 {np.percentile(ms, 90):.2f}, p99 {np.percentile(ms, 99):.2f}, max {ms.max():.2f}")
    print(f"evaluations: median {np.median(evals):.0f}, p99 {np.percentile(evals, 99):.0f}, max {evals.max()}")
    print(f"feasible: {feasible} of {count}; J median {np.median([t.J for t in trajs]):.4f}")
    return trajs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--sweep", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--scenario", default="offline")
    args = ap.parse_args()
    problem = load_scenario(args.scenario).problem
    print(f"IDVD on '{args.scenario}', {args.repeat} solves per N, one core, CPU time (process_time)")
    table(problem, args.repeat)
    if args.sweep:
        sweep(problem, args.sweep, args.seed)


if __name__ == "__main__":
    main()
