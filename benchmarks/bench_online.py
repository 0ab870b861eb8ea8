"""The online scenario (Sec. 5.3) and its stress variants (benchmarks/stress.py) over many
USBL realisations: docking rate, no-fly-zone contact, aim error at T, relaxations, and the
re-plan work (evaluations, ticks, CPU time per slice and per re-plan).

    python benchmarks/bench_online.py [--variant nominal|usbl-2x|...|all] [--seeds 50000:50200]
                                      [--error scalar|per_axis] [--jobs 1] [--json out.json]

Each seed is `auvdock run online --seed S --no-record` through the Python API with the
variant's changes. A run that raises is counted, with its last line: a RunError is a run
that did not fly, anything else a traceback. Re-plan work is counted in planner
evaluations (what decides a run, the same on every host) and timed in CPU time
(time.process_time) per control-tick slice and per re-plan; the first plan, made before
the mission clock starts, is reported apart. Workers are pinned to one core each
(benchmarks/_onecore.py pins the first).
"""

import argparse
import json
import os
import traceback
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import _onecore  # noqa: F401  (must precede numpy)
import numpy as np
import stress

from auvdock.errors import RunError
from auvdock.sim.simulation import run


def one(seed: int, error: str, variant: str = "nominal") -> dict:
    scenario, config = stress.variant(variant, seed)
    scenario = replace(scenario, usbl=replace(scenario.usbl, error=error))
    try:
        result, _ = run(scenario, config)
    except RunError as err:
        return {"seed": seed, "outcome": "not flown", "message": str(err)}
    except Exception:
        return {"seed": seed, "outcome": "traceback", "message": traceback.format_exc().strip().splitlines()[-1]}
    out = result.to_json()
    out["seed"], out["outcome"] = seed, "docked" if result.docked else result.ended
    out.pop("dock_fixes"), out.pop("final_position")
    for p in out["plans"]:
        p.pop("violation", None)
    return out


def _pin(counter) -> None:
    with counter.get_lock():
        i = counter.value
        counter.value += 1
    cores = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    if cores:
        os.sched_setaffinity(0, {cores[i % len(cores)]})


def summary(runs: list[dict]) -> dict:
    """The figures of a set of runs (one variant)."""
    flown = [r for r in runs if r["outcome"] not in ("not flown", "traceback")]
    plans = [p for r in flown for p in r["plans"] if p["posed"]]
    replans = [p for p in plans if p["t"] > 0]
    slices = np.array([p["cpu_time_s"] / p["ticks"] for p in replans if p["ticks"]])
    per_plan = np.array([p["cpu_time_s"] for p in replans])
    contact = [r["seed"] for r in flown if r["ended"] == "collision" or (r["min_clearance_m"] is not None and r["min_clearance_m"] < 0)]
    drho = np.array([r["drho_m"] for r in flown if r["drho_m"] is not None])
    aim = np.array([r["aim_error_m"] for r in flown if r["aim_error_m"] is not None])
    pct = lambda a, q: float(np.percentile(a, q)) if a.size else float("nan")  # noqa: E731
    return {
        "runs": len(runs),
        "docked": sum(r["outcome"] == "docked" for r in runs),
        "not_flown": [r["seed"] for r in runs if r["outcome"] == "not flown"],
        "tracebacks": [(r["seed"], r["message"]) for r in runs if r["outcome"] == "traceback"],
        "missed": [(r["seed"], round(r["drho_m"], 3)) for r in flown if r["outcome"] != "docked" and r["drho_m"] is not None],
        "contact": contact,
        "min_clearance_m": min((r["min_clearance_m"] for r in flown if r["min_clearance_m"] is not None), default=float("nan")),
        "drho_median_m": pct(drho, 50),
        "drho_max_m": float(drho.max()) if drho.size else float("nan"),
        "aim_error_max_m": float(aim.max()) if aim.size else float("nan"),
        "fallbacks": [r["seed"] for r in flown if r.get("fallback")],
        "replans": len(replans),
        "replans_kept_previous": sum(not p["flown"] for p in replans),
        "replans_at_total": sum(p["budget_hit"] for p in replans),
        "relaxed_flown": sum(p["flown"] and p["relaxation"] != "none" for p in plans),
        "evaluations_median": pct(np.array([p["evaluations"] for p in replans]), 50),
        "evaluations_max": max((p["evaluations"] for p in replans), default=0),
        "ticks_median": pct(np.array([p["ticks"] for p in replans]), 50),
        "ticks_max": max((p["ticks"] for p in replans), default=0),
        "slice_cpu_median_ms": 1e3 * pct(slices, 50),
        "slice_cpu_p99_ms": 1e3 * pct(slices, 99),
        "replan_cpu_median_ms": 1e3 * pct(per_plan, 50),
        "replan_cpu_p99_ms": 1e3 * pct(per_plan, 99),
    }


def row(name: str, s: dict) -> str:
    return (
        f"| {name} | {s['docked']}/{s['runs']} | {len(s['contact'])} | {s['min_clearance_m']:.2f} | {s['drho_median_m']:.3f} / {s['drho_max_m']:.3f} "
        f"| {s['aim_error_max_m']:.3f} | {s['relaxed_flown']} | {s['replans_kept_previous']}/{s['replans']} "
        f"| {s['evaluations_median']:.0f} / {s['evaluations_max']} | {s['ticks_median']:.0f} / {s['ticks_max']} "
        f"| {s['slice_cpu_median_ms']:.1f} / {s['slice_cpu_p99_ms']:.1f} | {s['replan_cpu_median_ms']:.1f} / {s['replan_cpu_p99_ms']:.1f} |"
    )


HEADER = (
    "| variant | docked | contacts | min clearance m | Delta-rho median / max m | aim error max m | relaxed plans flown "
    "| re-plans not flown | evaluations median / max | ticks median / max | slice CPU median / p99 ms | re-plan CPU median / p99 ms |\n"
    "|---|---:|---:|---:|---|---:|---:|---:|---|---|---|---|"
)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--variant", default="nominal", help=f"one of {', '.join(stress.VARIANTS)}, or all")
    ap.add_argument("--seeds", default="50000:50200", help="first:last (last excluded)")
    ap.add_argument("--error", choices=("scalar", "per_axis"), default="scalar", help="USBL error model ([usbl] error)")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--json", help="write every run's result here")
    args = ap.parse_args()
    lo, hi = (int(v) for v in args.seeds.split(":"))
    seeds = list(range(lo, hi))
    names = stress.VARIANTS if args.variant == "all" else tuple(args.variant.split(","))
    print(f"online scenario, seeds {lo}-{hi - 1}, USBL error {args.error}, N = 50, {args.jobs} worker(s)\n")
    print(HEADER)
    out = {}
    for name in names:
        stress.variant(name, 0)  # an unknown name fails here, before any run
        if args.jobs > 1:
            import multiprocessing

            counter = multiprocessing.Value("i", 0)
            with ProcessPoolExecutor(args.jobs, initializer=_pin, initargs=(counter,)) as pool:
                runs = list(pool.map(one, seeds, [args.error] * len(seeds), [name] * len(seeds)))
        else:
            runs = [one(s, args.error, name) for s in seeds]
        out[name] = {"summary": summary(runs), "runs": runs}
        print(row(name, out[name]["summary"]), flush=True)
    for name, v in out.items():
        s = v["summary"]
        bad = {k: s[k] for k in ("missed", "contact", "not_flown", "tracebacks", "fallbacks") if s[k]}
        if bad:
            print(f"{name}: {bad}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f)


if __name__ == "__main__":
    main()
