"""Hazard re-plans: their CPU time and how soon a plan clear of a new zone is in force.

    python benchmarks/bench_hazards.py [--trials 20] [--seed 5000]
    python benchmarks/bench_hazards.py --from DIR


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
"""

import argparse
import json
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
    args = ap.parse_args()
    if args.folder is not None:
        rows = [json.loads(line) for line in (args.folder / "trials.jsonl").read_text().splitlines() if line.strip()]
        what = f"{len(rows)} trials of {args.folder}"
    else:
        rows = [run_trial(trial)[0] for trial in trial_list(Campaign.create("offline", set="hazards", trials=args.trials, seed=args.seed))]
        what = f"{args.trials} trials of --set hazards --seed {args.seed}"
    cpu, latency = [], []
    for row in rows:
        cpu += json.loads(row.get("hazard_replan_cpu_s") or "[]")
        latency += json.loads(row.get("hazard_latencies_s") or "[]")
    docked = sum(bool(row["docked"]) for row in rows)
    contact = sum(row.get("ended") == "collision" for row in rows)
    cpu_ms, lat = 1e3 * np.array(cpu), np.array(latency)
    print(f"{what}: {docked} docked, {contact} ended by a collision with a hazard")
    for row in rows:
        if not row["docked"]:
            why = row.get("fallback") or row.get("message") or row.get("error")
            print(f"  not docked: seed {row['seed']}: {row.get('ended')}, drho {row.get('drho_m')}, {why}")
    clear = [row["hazard_clearance_min_m"] for row in rows if row.get("hazard_clearance_min_m") is not None]
    if clear:
        print(f"smallest hull-to-hazard distance over the trials: {min(clear):.2f} m (MuJoCo's geom distance)")
    if len(cpu_ms):
        q = np.percentile(cpu_ms, [50, 90, 99])
        print(f"hazard re-plans: {len(cpu_ms)}; CPU ms median {q[0]:.1f}, p90 {q[1]:.1f}, p99 {q[2]:.1f}, max {cpu_ms.max():.1f}")
    if len(lat):
        q = np.percentile(lat, [50, 90])
        print(f"from the ping to a plan in force: median {q[0]:.2f} s, p90 {q[1]:.2f} s, max {lat.max():.2f} s (simulated)")


if __name__ == "__main__":
    main()
