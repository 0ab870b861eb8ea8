"""The current estimate's error in `gusty` runs (sim/current_estimator.py): per seed the
RMS over the last 60 s and the worst over the run of |c_hat - c| (horizontal, m/s, the
estimate the guidance saw against the true current at the vehicle), with the default
navigation noise; then their median and largest over the seeds, and how many runs keep
the RMS within the issue's 0.03 m/s.

    python benchmarks/bench_current.py [--scenario gusty] [--seeds 0:20]

The estimator's filter was chosen on seeds 1000-1002 and the re-plan trigger on seeds
1000-1019; report on others (the default 0-19).
"""

import argparse

import _onecore  # noqa: F401  (must precede numpy)
import numpy as np

from auvdock.scenarios import load_scenario
from auvdock.sim.simulation import RunConfig, run

TARGET = 0.03  # m/s


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="gusty")
    ap.add_argument("--seeds", default="0:20", help="a range a:b")
    args = ap.parse_args()
    a, b = (int(v) for v in args.seeds.split(":"))
    scenario = load_scenario(args.scenario)
    rms, worst = [], []
    print(f"{args.scenario}: current estimate error, seeds {a}-{b - 1}")
    print("  seed  RMS last 60 s  worst  re-plans (current)  docked")
    for seed in range(a, b):
        result, _ = run(scenario, RunConfig(seed=seed))
        rms.append(result.current_error_rms_mps)
        worst.append(result.current_error_max_mps)
        by_current = sum(1 for p in result.plans if p.get("cause") == "current")
        print(f"  {seed:4d}  {rms[-1]:.4f} m/s     {worst[-1]:.4f}  {by_current:18d}  {result.docked}", flush=True)
    rms_a = np.array(rms)
    print(
        f"RMS over the last 60 s: median {np.median(rms_a):.4f} m/s, largest {rms_a.max():.4f} m/s; "
        f"{int(np.sum(rms_a <= TARGET))} of {len(rms_a)} runs within {TARGET} m/s; worst instant {max(worst):.4f} m/s"
    )


if __name__ == "__main__":
    main()
