"""The benchmark's own cost: `auvdock benchmark` as a user runs it, timed, and the full
suite projected from the rows.

    python benchmarks/bench_benchmark.py [--suite quick] [--seeds S] [--planners idvd,baseline] [--workers 2] [--out DIR]

Runs `auvdock benchmark --suite SUITE [--seeds S] --planners P --workers W --out DIR` as a
subprocess and prints its wall time, its CPU in all processes (getrusage of it and of
every process it started: the scheduler's, the workers'), the load average of the host
before and after (the host is shared: wall time there is not a quiet machine's), and
per condition the trials and the runs' own CPU (the rows' cpu_time_s).

Two derived figures, both labelled as such:
- a quiet machine of W cores: the CPU in all processes over W (the trials run W at once;
  the serial part, start-up and report, is a few seconds of it). CPU time on a loaded host
  is itself inflated (caches and cores shared), so this is an upper bound of the quiet
  machine's wall time, not a measurement of it;
- the full suite (200 seeds per condition, paper-mc's two sets 2 x 200) for each planner:
  each condition's mean CPU a trial in these rows times its trials at 200 seeds, plus the
  overhead beyond the runs measured here per trial; over W cores.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from auvdock.benchmark.suite import condition_names

FULL = 200


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--suite", default="quick", choices=("quick", "full"))
    ap.add_argument("--seeds", type=int)
    ap.add_argument("--planners", default="idvd,baseline")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="bench_benchmark_")) / args.suite
    cmd = [str(Path(sys.executable).parent / "auvdock"), "benchmark", "--suite", args.suite, "--planners", args.planners, "--workers", str(args.workers)]
    cmd += ["--seeds", str(args.seeds)] if args.seeds else []
    cmd += ["--out", str(out)]
    load0 = os.getloadavg()
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, check=False, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    load1 = os.getloadavg()
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    per = _per_condition(out)
    own = sum(c for (_, _), (_, c) in per.items())
    n = sum(k for (_, _), (k, _) in per.items())
    print(f"{' '.join(cmd[1:])}  (exit {proc.returncode})")
    print(f"  {wall:.1f} s wall, {cpu:.1f} s CPU in all processes ({n} trials; the runs' own {own:.1f} s, the rest {(cpu - own) / n:.3f} s a trial)")
    print(f"  load average (1, 5, 15 min) before {_load(load0)}, after {_load(load1)}; the host has {os.cpu_count()} cores")
    print(f"  a quiet {args.workers}-core machine (derived, an upper bound): {cpu / args.workers:.0f} s wall")
    for planner in args.planners.split(","):
        rows = {c: per[(planner, c)] for c in condition_names() if (planner, c) in per}
        print(f"  {planner}:")
        full = 0.0
        for cond, (k, c) in rows.items():
            trials = 2 * FULL if cond == "paper-mc" else FULL
            full += trials * (c / k + (cpu - own) / n)
            print(f"    {cond:<14} {k:4d} trials {c:7.1f} s CPU, {c / k:.3f} s a trial")
        print(f"    the full suite for {planner} (derived): {full:.0f} s CPU, {full / args.workers / 60:.1f} min on {args.workers} quiet cores")


def _per_condition(out: Path) -> dict[tuple[str, str], tuple[int, float]]:
    per = {}
    for f in sorted(out.glob("campaigns/*/*/trials.jsonl")):
        rows = [json.loads(line) for line in f.read_text().splitlines()]
        per[(f.parent.parent.name, f.parent.name)] = (len(rows), sum(r["cpu_time_s"] for r in rows))
    return per


def _load(avg: tuple[float, float, float]) -> str:
    return ", ".join(f"{x:.1f}" for x in avg)


if __name__ == "__main__":
    main()
