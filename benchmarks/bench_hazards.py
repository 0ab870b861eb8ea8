"""Hazard re-plans: their CPU time and how soon a plan clear of a new zone is in force.

    python benchmarks/bench_hazards.py [--trials 20] [--seed 5000]

Flies the trials of `auvdock montecarlo offline --set hazards --seed S` (the same draws,
seeds and coefficient factors) one after the other on one core, and prints over every
re-plan whose cause is "hazard": its CPU time (time.process_time of the whole ladder, all
slices; median, 90th and 99th percentile, max), its planner evaluations, and the time from
the ping whose returns made or grew the blocking zone to the first plan in force after it
(simulated seconds: median, 90th, max), beside the trials' outcomes. The re-plan budget
is `[replan] max_evaluations` (1000 by default, sim/plan_manager.py): a count, so CPU
time is reported, never used.
"""

import argparse
import json

import _onecore  # noqa: F401  (must precede numpy)
import numpy as np

from auvdock.campaign.draws import Campaign, trial_list
from auvdock.campaign.trial import run_trial


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=5000)
    args = ap.parse_args()
    campaign = Campaign.create("offline", set="hazards", trials=args.trials, seed=args.seed)
    cpu, latency, docked, contact = [], [], 0, 0
    for trial in trial_list(campaign):
        row, _ = run_trial(trial)
        docked += bool(row["docked"])
        contact += row.get("ended") == "collision"
        cpu += json.loads(row.get("hazard_replan_cpu_s") or "[]")
        latency += json.loads(row.get("hazard_latencies_s") or "[]")
    cpu_ms, lat = 1e3 * np.array(cpu), np.array(latency)
    print(f"{args.trials} trials of --set hazards --seed {args.seed}: {docked} docked, {contact} ended by a collision")
    if len(cpu_ms):
        q = np.percentile(cpu_ms, [50, 90, 99])
        print(f"hazard re-plans: {len(cpu_ms)}; CPU ms median {q[0]:.1f}, p90 {q[1]:.1f}, p99 {q[2]:.1f}, max {cpu_ms.max():.1f}")
    if len(lat):
        q = np.percentile(lat, [50, 90])
        print(f"from the ping to a plan in force: median {q[0]:.2f} s, p90 {q[1]:.2f} s, max {lat.max():.2f} s (simulated)")


if __name__ == "__main__":
    main()
