"""The online scenario (Sec. 5.3) over many USBL realisations: docking rate, failures,
no-fly-zone contact, plans outside their bounds, relaxations, and the re-plan CPU time.

    python benchmarks/bench_online.py [--seeds 0:200] [--error scalar|per_axis] [--jobs 1] [--json out.json]

Each seed is `auvdock run online --seed S --no-record` through the Python API (the same
Simulation, in one process per worker). A run that raises is counted, with its last
line: a RunError is a run that did not fly, anything else a traceback. Re-plan CPU time
is each re-plan's time.process_time over the whole relaxation ladder (the first plan,
made before the mission clock starts, is reported apart). Workers are pinned to one
core each (benchmarks/_onecore.py pins the first); with --jobs 1 all runs share one
core, the figures the README quotes.
"""

import argparse
import json
import os
import traceback
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import _onecore  # noqa: F401  (must precede numpy)
import numpy as np

from auvdock.errors import RunError
from auvdock.scenarios import load_scenario
from auvdock.sim.simulation import RunConfig, run

BOUND_TOLERANCE = 0.01  # a plan's controls may exceed their bounds by 1% unflagged


def one(seed: int, error: str) -> dict:
    scenario = load_scenario("online")
    scenario = replace(scenario, usbl=replace(scenario.usbl, error=error))
    try:
        result, _ = run(scenario, RunConfig(seed=seed))
    except RunError as err:
        return {"seed": seed, "outcome": "not flown", "message": str(err)}
    except Exception:
        return {"seed": seed, "outcome": "traceback", "message": traceback.format_exc().strip().splitlines()[-1]}
    out = result.to_json()
    out["seed"], out["outcome"] = seed, "docked" if result.docked else result.ended
    return out


def _pin(counter) -> None:
    with counter.get_lock():
        i = counter.value
        counter.value += 1
    cores = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    if cores:
        os.sched_setaffinity(0, {cores[i % len(cores)]})


def summary(runs: list[dict]) -> list[str]:
    n = len(runs)
    flown = [r for r in runs if r["outcome"] not in ("not flown", "traceback")]
    plans = [p for r in flown for p in r["plans"] if p["posed"]]
    replans = [p for p in plans if p["t"] > 0]
    cpu = np.array([p["cpu_time_s"] for p in replans])
    first = np.array([p["cpu_time_s"] for p in plans if p["t"] == 0])
    over = [p for p in plans if p["relaxation"] == "none" and p["violation"].get("controls", 0.0) > BOUND_TOLERANCE]
    relaxed = {}
    for p in plans:
        if p["flown"] and p["relaxation"] != "none":
            relaxed[p["relaxation"]] = relaxed.get(p["relaxation"], 0) + 1
    contact = [r for r in flown if r["ended"] == "collision" or (r["min_clearance_m"] is not None and r["min_clearance_m"] < 0)]
    drho = np.array([r["drho_m"] for r in flown if r["drho_m"] is not None])
    lines = [
        f"docked {sum(r['outcome'] == 'docked' for r in runs)} of {n}"
        f"   not flown {sum(r['outcome'] == 'not flown' for r in runs)}   traceback {sum(r['outcome'] == 'traceback' for r in runs)}",
        f"missed (seed, drho m): {[(r['seed'], round(r['drho_m'], 3)) for r in flown if r['outcome'] != 'docked' and r['drho_m'] is not None]}",
        f"no-fly-zone contact or negative hull clearance: {[r['seed'] for r in contact]}"
        f"   smallest clearance {min((r['min_clearance_m'] for r in flown if r['min_clearance_m'] is not None), default=float('nan')):.2f} m",
        f"drho median {np.median(drho):.3f} m, max {np.max(drho):.3f} m" if drho.size else "drho: no runs flown",
        f"plans {len(plans)} ({len(replans)} re-plans); unflagged plans outside their bounds (> 1%): {len(over)}",
        f"flown with a relaxation: {relaxed or 'none'}; re-plans past their budget: {sum(p['deadline_hit'] for p in replans)}",
        f"re-plans kept the previous plan: {sum(not p['flown'] for p in replans)}",
    ]
    if cpu.size:
        lines.append(
            f"re-plan CPU time: median {1e3 * np.median(cpu):.1f} ms, p99 {1e3 * np.percentile(cpu, 99):.1f} ms, max {1e3 * cpu.max():.1f} ms"
            f"   (first plan: median {1e3 * np.median(first):.1f} ms, max {1e3 * first.max():.1f} ms)"
        )
    for r in runs:
        if r["outcome"] in ("not flown", "traceback"):
            lines.append(f"seed {r['seed']}: {r['outcome']}: {r['message']}")
    return lines


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="0:200", help="first:last (last excluded)")
    ap.add_argument("--error", choices=("scalar", "per_axis"), default="scalar", help="USBL error model ([usbl] error)")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--json", help="write every run's result here")
    args = ap.parse_args()
    lo, hi = (int(v) for v in args.seeds.split(":"))
    seeds = list(range(lo, hi))
    if args.jobs > 1:
        import multiprocessing

        counter = multiprocessing.Value("i", 0)
        with ProcessPoolExecutor(args.jobs, initializer=_pin, initargs=(counter,)) as pool:
            runs = list(pool.map(one, seeds, [args.error] * len(seeds)))
    else:
        runs = [one(s, args.error) for s in seeds]
    print(f"online scenario, seeds {lo}-{hi - 1}, USBL error {args.error}, N = 50, {args.jobs} worker(s)")
    print("\n".join(summary(runs)))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(runs, f)


if __name__ == "__main__":
    main()
