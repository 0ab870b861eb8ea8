"""Wall time of one 120 s offline docking run (plan, SITL loop, result), without and with
the Rerun recording, one core.

    python benchmarks/bench_run.py [--repeat 5]
"""

import argparse
import tempfile
import time
from pathlib import Path

import _onecore  # noqa: F401  (must precede numpy)
import numpy as np
from auvdock.sim.simulation import RunConfig, run
from auvdock.recording import write_recording
from auvdock.scenarios import load_scenario


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    scenario = load_scenario("offline")
    run(scenario, RunConfig())  # warm caches
    bare, recorded = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            t0 = time.perf_counter()
            result, log = run(scenario, RunConfig(seed=i))
            t1 = time.perf_counter()
            write_recording(Path(tmp) / f"r{i}.rrd", scenario, result, log)
            t2 = time.perf_counter()
            bare.append(t1 - t0)
            recorded.append(t2 - t0)
    T = scenario.problem.T
    for name, times in (("without recording", bare), ("with recording", recorded)):
        med = float(np.median(times))
        print(f"{name:<18} median {med:.3f} s wall for {T:.0f} s simulated ({T / med:.0f}x real time), min {min(times):.3f} s")
    print(f"last run: drho {result.drho_m:.3f} m, dpsi {result.dpsi_deg:.2f} deg, docked {result.docked}")


if __name__ == "__main__":
    main()
