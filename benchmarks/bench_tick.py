"""The SITL loop's CPU per control tick: all of it, and its physics (World.step: MuJoCo
and the hydrodynamics callback) apart, so the rest is the Python of a tick (estimation,
guidance, control, allocation, actuators, the log, the monitor).

    python benchmarks/bench_tick.py [--runs offline,online] [--repeat 5]
    python benchmarks/bench_tick.py --before-tree DIR [--rounds 3]

Each named run (a built-in scenario at seed 0 with its estimator noise) is flown once to
load numba's routines, then --repeat times by `Simulation.run` (as a campaign's trial is);
the median of its loop's CPU (time.process_time, from the first tick to the last: the
set-up and the first plan excluded, the result's cost timed again and taken out) per tick
is printed.

--before-tree DIR: the same in child processes alternating between the package at DIR
(a tree in the package's import shape, e.g. a `git archive` of another commit linked as
.ci/typecheck does it; put first on PYTHONPATH) and this checkout, --rounds times, and the
ratio of their medians: a speed-up measured in one run, both sides under the same load.
Whether both fly the same runs bit for bit is tests/sim/test_seeded_runs.py's to say
(`--compare`).

--callgrind (with or without --before-tree): instead of CPU time, the machine
instructions of one flight per run (`Simulation.run`: the loop and the result, the set-up
and the first plan excluded; after an uncounted first flight that loads numba's routines,
a process's once-only cost) counted by
valgrind's callgrind, which is switched on around the flight only (callgrind_control):
a count that the host's load does not move, so a small change is seen where CPU time on a
shared host cannot resolve it. A flight under callgrind takes about 50 times its CPU.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time


def timed(name: str) -> tuple[int, float, float]:
    """(ticks, loop CPU s, physics CPU s) of one flight of built-in scenario `name`."""
    from auvdock.scenarios import load_scenario
    from auvdock.sim.simulation import RunConfig, Simulation

    scenario = load_scenario(name)
    sim = Simulation(scenario, RunConfig(seed=0, noise=scenario.estimator))
    T = time.process_time
    physics = [0.0]
    step = sim.world.step

    def physics_step(n: int = 1) -> None:
        a = T()
        step(n)
        physics[0] += T() - a

    sim.world.step = physics_step  # type: ignore[method-assign]
    t0 = T()
    sim.run()  # as a campaign's trial flies it
    t1 = T()
    sim.result()  # its cost, taken out of the loop's
    return sim.k, 2 * t1 - t0 - T(), physics[0]


def counted(name: str) -> int:
    """One flight of `name` with callgrind's instrumentation on around it (the process runs
    under valgrind --tool=callgrind --instr-atstart=no); its ticks."""
    from auvdock.scenarios import load_scenario
    from auvdock.sim.simulation import RunConfig, Simulation

    scenario = load_scenario(name)
    Simulation(scenario, RunConfig(seed=0, noise=scenario.estimator)).run()  # numba's routines loaded (once a process), uncounted
    sim = Simulation(scenario, RunConfig(seed=0, noise=scenario.estimator))
    toggle = ["callgrind_control", "--instr=on", str(os.getpid())]
    subprocess.run(toggle, check=True, capture_output=True)
    sim.run()  # as a campaign's trial flies it (the result included: a few thousandths of the flight)
    subprocess.run([*toggle[:1], "--instr=off", toggle[2]], check=True, capture_output=True)
    return sim.k


def instructions(names: list[str], tree: str | None) -> None:
    """--callgrind: each run's instructions a tick, here (and in the tree at `tree`)."""
    sides = {"before": tree, "after": None} if tree else {"now": None}
    counts: dict[str, dict[str, tuple[int, int]]] = {}
    for side, path in sides.items():
        env = dict(os.environ)
        if path:
            env["PYTHONPATH"] = os.pathsep.join([path, *filter(None, [env.get("PYTHONPATH")])])
        for name in names:
            cmd = ["valgrind", "--tool=callgrind", "--instr-atstart=no", "--callgrind-out-file=/dev/null"]
            proc = subprocess.run([*cmd, sys.executable, __file__, "--runs", name, "--counted"], env=env, check=True, capture_output=True, text=True)
            refs = int(next(line for line in proc.stderr.splitlines() if "Collected" in line).split(":")[1].replace(",", ""))
            counts.setdefault(name, {})[side] = (int(proc.stdout.split()[-1]), refs)
    for name, by_side in counts.items():
        text = ", ".join(f"{side} {refs / k / 1e3:.1f}k ({k} ticks)" for side, (k, refs) in by_side.items())
        ratio = f"; {by_side['before'][1] / by_side['after'][1]:.3f}x fewer" if tree else ""
        print(f"{name}: machine instructions a tick (the loop, callgrind): {text}{ratio}")


def measure(names: list[str], repeat: int) -> dict[str, tuple[int, float, float]]:
    """Per run: (ticks, median loop CPU a tick, median physics CPU a tick)."""
    from auvdock.campaign.trial import import_sim

    import_sim()
    out = {}
    for name in names:
        timed(name)  # numba's routines loaded, the caches warm
        flights = [timed(name) for _ in range(repeat)]
        k = flights[0][0]
        out[name] = (k, statistics.median(f[1] / f[0] for f in flights), statistics.median(f[2] / f[0] for f in flights))
    return out


def line(name: str, k: int, loop: float, physics: float) -> str:
    return f"{name}: {k} ticks, loop {1e6 * loop:.1f} us CPU a tick: physics {1e6 * physics:.1f}, the rest {1e6 * (loop - physics):.1f}"


def compare(names: list[str], repeat: int, rounds: int, tree: str) -> None:
    """--before-tree: children alternating between the trees; medians and their ratios."""
    sides: dict[str, list[dict]] = {"before": [], "after": []}
    for _ in range(rounds):
        for side in sides:
            env = dict(os.environ)
            if side == "before":
                env["PYTHONPATH"] = os.pathsep.join([tree, *filter(None, [env.get("PYTHONPATH")])])
            cmd = [sys.executable, __file__, "--runs", ",".join(names), "--repeat", str(repeat), "--json"]
            sides[side].append(json.loads(subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout))
    print(f"load average (1, 5, 15 min) at the end: {', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    for name in names:
        med = {s: [statistics.median(r[name][i] for r in runs) for i in (1, 2)] for s, runs in sides.items()}
        (lb, pb), (la, pa) = med["before"], med["after"]
        k = sides["after"][0][name][0]
        print(f"{name} ({k} ticks; medians of {rounds} children x {repeat} flights): loop {1e6 * lb:.1f} -> {1e6 * la:.1f} us a tick ({lb / la:.2f}x)")
        rest = f"the rest {1e6 * (lb - pb):.1f} -> {1e6 * (la - pa):.1f} us ({(lb - pb) / (la - pa):.2f}x)"
        print(f"  physics {1e6 * pb:.1f} -> {1e6 * pa:.1f} us ({pb / pa:.2f}x); {rest}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", default="offline,online", help="built-in scenarios, comma-separated")
    ap.add_argument("--repeat", type=int, default=5, help="flights of each run (a child's, with --before-tree)")
    ap.add_argument("--before-tree", metavar="DIR", help="compare with the package at DIR, children alternating")
    ap.add_argument("--rounds", type=int, default=3, help="--before-tree: children per side")
    ap.add_argument("--callgrind", action="store_true", help="count machine instructions a tick under valgrind instead")
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)  # a child's answer
    ap.add_argument("--counted", action="store_true", help=argparse.SUPPRESS)  # a child under callgrind
    args = ap.parse_args()
    names = args.runs.split(",")
    if args.counted:
        from auvdock.campaign.trial import import_sim

        import_sim()
        timed(names[0])  # numba's routines loaded, uncounted
        print(counted(names[0]))
        return
    if args.callgrind:
        instructions(names, args.before_tree)
        return
    if args.before_tree:
        compare(names, args.repeat, args.rounds, args.before_tree)
        return
    figures = measure(names, args.repeat)
    if args.json:
        print(json.dumps(figures))
        return
    for name, (k, loop, physics) in figures.items():
        print(line(name, k, loop, physics))


if __name__ == "__main__":
    main()
