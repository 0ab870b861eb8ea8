"""Bare-vehicle speed: wall time per simulated second (physics, hydrodynamics callback,
actuator lags; no controller), one core.

    python benchmarks/bench_sim.py [--seconds 600]
"""

import argparse
import time

import _onecore  # noqa: F401  (must precede numpy)

from auvdock.sim.world import World


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=600.0)
    args = ap.parse_args()
    world = World(current=(0.25, 0.25))
    world.set_state((0, 0, 5), nu=(0.4, 0, 0, 0, 0, 0))
    world.data.ctrl[:] = [5.66, 2, -2, 2, 2, 0.05, 0.05, 0.1, 0.1]
    steps = int(args.seconds / world.model.opt.timestep)
    with world.physics():
        world.step(100)
        t0 = time.perf_counter()
        world.step(steps)
        wall = time.perf_counter() - t0
    per_s = wall / args.seconds
    print(f"timestep {world.model.opt.timestep * 1e3:.1f} ms, {steps} steps")
    print(f"wall per simulated second: {per_s * 1e3:.2f} ms  ({1 / per_s:.0f}x real time, {wall / steps * 1e6:.1f} us/step)")


if __name__ == "__main__":
    main()
