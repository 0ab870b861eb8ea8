"""IDVD solve time on the offline scenario: median and spread over repeated solves, one core.

    python benchmarks/bench_idvd.py [--repeat 30]

Set-up (basis matrices, the factorisation of Eq. 55) is done once per node count and
reported apart; the timed part is `IDVD.solve` alone.
"""

import argparse
import time

import _onecore  # noqa: F401  (must precede numpy)
import numpy as np
from auvdock.guidance.idvd import IDVD
from auvdock.guidance.propagate import propagate
from auvdock.scenarios import load_scenario


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--scenario", default="offline")
    args = ap.parse_args()
    problem = load_scenario(args.scenario).problem
    print(f"IDVD on '{args.scenario}', {args.repeat} solves per N, one core")
    print(f"{'N':>4} {'setup ms':>9} {'median ms':>10} {'p10 ms':>8} {'p90 ms':>8} {'J':>8} {'drho m':>8} {'dpsi deg':>9}")
    for n in (15, 25, 50, 75):
        t0 = time.perf_counter()
        gen = IDVD(n)
        setup = time.perf_counter() - t0
        times = []
        for _ in range(args.repeat):
            traj = gen.solve(problem)
            times.append(traj.cpu_time_s)
        _, err = propagate(traj, problem)
        ms = 1e3 * np.array(times)
        print(
            f"{n:>4} {setup * 1e3:>9.2f} {np.median(ms):>10.2f} {np.percentile(ms, 10):>8.2f} "
            f"{np.percentile(ms, 90):>8.2f} {traj.J:>8.5f} {err.drho_m:>8.3f} {err.dpsi_deg:>9.3f}"
        )


if __name__ == "__main__":
    main()
