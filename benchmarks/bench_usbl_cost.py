"""What the USBL sensor and the DS filter cost an online run: the code before the change
against the code after it, alternated in one run, and today's share of it.

    python benchmarks/bench_usbl_cost.py [--seeds 0:20] [--repeat 2] [--before 582e99a] [--after a005d50]

- The pair: `before` is main just before the sensor was wired into the run (582e99a: Eq.
  68's fix drawn at each ping and flown as it comes), `after` the commit that wired it
  (a005d50: the sensor's schedule, losses and outliers, the gated DS filter, the delay
  compensation, the re-plan rule; nothing else of the run changed in it). Each is taken
  from git (`git archive`) into a temporary folder laid out as the installed package
  (pyproject's package-dir mapping), so neither arm is the checkout's editable install.
- Each arm is one subprocess per repeat that flies `online` for every seed (the Python
  API, `run(scenario, RunConfig(seed=s))`, the terminal phase included) and reports each
  run's CPU time (time.process_time, after one warm-up run that pays numba's and MuJoCo's
  first-call costs); the arms alternate `--repeat` times, so a change in the host's load
  falls on both. The ratio compared with the issue's 15% is after / before of the summed
  CPU of the same seeds, beside the docked counts and the planner evaluations of the
  runs (a count, the same on any host): most of a run's CPU is its re-plans, and a DS
  estimate that is the filter's rather than the last fix poses other re-plans, so the
  evaluations say how much of the ratio is the guidance's work, not the sensor's.
- Today's share (the checkout, HEAD): `online` and `online-harsh` with
  `DsTracker.first` and `DsTracker.tick` (every ping, every fix through the filter and
  the re-plan rule) timed by process_time, as a share of the run's CPU.

One process at a time, pinned to one core (benchmarks/_onecore.py); on a shared host read
the ratio, not the seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAPPING = {"guidance": "guidance", "control": "control", "sim": "sim", "models": "models"}  # auvdock.<key> = <folder>

RUNNER = r"""
import json, sys, time
sys.path.insert(0, sys.argv[1])
import _onecore  # noqa
import auvdock
assert auvdock.__file__.startswith(sys.argv[2]), auvdock.__file__
from auvdock.scenarios import load_scenario
from auvdock.sim.simulation import RunConfig, run
share = sys.argv[4] == "share"
spent = [0.0]
if share:
    from auvdock.sim.ds_tracker import DsTracker
    def timed(f):
        def g(*a, **k):
            t0 = time.process_time()
            try:
                return f(*a, **k)
            finally:
                spent[0] += time.process_time() - t0
        return g
    DsTracker.tick, DsTracker.first = timed(DsTracker.tick), timed(DsTracker.first)
out = []
for name in sys.argv[5].split(","):
    scenario = load_scenario(name)
    seeds = [int(s) for s in sys.argv[3].split(",")]
    run(scenario, RunConfig(seed=seeds[0]))  # warm-up: first-call costs
    for seed in seeds:
        spent[0] = 0.0
        t0 = time.process_time()
        result, _ = run(scenario, RunConfig(seed=seed))
        evaluations = sum(p.get("evaluations") or 0 for p in result.plans)
        cpu = time.process_time() - t0
        out.append({"scenario": name, "seed": seed, "cpu_s": cpu, "tracker_s": spent[0], "docked": bool(result.docked), "evaluations": evaluations})
print(json.dumps(out))
"""


def tree(rev: str, into: Path) -> Path:
    """The package at `rev` laid out as installed: into/pkg/auvdock with its subpackages."""
    src, pkg = into / "src", into / "pkg"
    src.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev], check=True, capture_output=True).stdout
    tar = into / "tree.tar"
    tar.write_bytes(archive)
    with tarfile.open(tar) as t:
        t.extractall(src, filter="data")
    (pkg).mkdir()
    (pkg / "auvdock").symlink_to(src / "auvdock", target_is_directory=True)
    for sub, folder in MAPPING.items():
        link = src / "auvdock" / sub
        if not link.exists():
            link.symlink_to(src / folder, target_is_directory=True)
    return pkg


def fly(pkg: Path, seeds: list[int], scenarios: str, share: bool) -> list[dict]:
    env = {**os.environ, "PYTHONPATH": str(pkg), "PYTHONDONTWRITEBYTECODE": "1"}
    args = [sys.executable, "-c", RUNNER, str(ROOT / "benchmarks"), str(pkg), ",".join(map(str, seeds)), "share" if share else "-", scenarios]
    done = subprocess.run(args, env=env, cwd=pkg, check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0:20", help="START:STOP (stop excluded)")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--before", default="582e99a")
    ap.add_argument("--after", default="a005d50")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    lo, hi = (int(v) for v in a.seeds.split(":"))
    seeds = list(range(lo, hi))
    with tempfile.TemporaryDirectory() as tmp:
        arms = {name: tree(rev, Path(tmp) / name) for name, rev in (("before", a.before), ("after", a.after), ("today", "HEAD"))}
        cpu: dict[str, list[float]] = {"before": [], "after": []}
        docked: dict[str, set] = {"before": set(), "after": set()}
        evaluations: dict[str, set] = {"before": set(), "after": set()}
        for r in range(a.repeat):
            for name in ("before", "after") if r % 2 == 0 else ("after", "before"):
                rows = fly(arms[name], seeds, "online", share=False)
                cpu[name].append(sum(x["cpu_s"] for x in rows))
                docked[name].add(sum(x["docked"] for x in rows))
                evaluations[name].add(sum(x["evaluations"] for x in rows))
                n = sum(x["docked"] for x in rows)
                print(f"repeat {r + 1}: {name:6s} ({getattr(a, name)}) online seeds {a.seeds}: {cpu[name][-1]:.2f} s CPU, docked {n}", flush=True)
        today = fly(arms["today"], seeds, "online,online-harsh", share=True)
    med = {k: statistics.median(v) for k, v in cpu.items()}
    ratio = med["after"] / med["before"]
    print(f"\nonline, seeds {a.seeds}, median of {a.repeat}: before {med['before']:.2f} s, after {med['after']:.2f} s CPU")
    print(f"  after / before = {ratio:.3f} (issue: <= 1.15)")
    print(f"  docked: before {sorted(docked['before'])}, after {sorted(docked['after'])} of {len(seeds)}")
    ev = {k: sorted(v) for k, v in evaluations.items()}
    print(f"  planner evaluations (host-independent): before {ev['before']}, after {ev['after']}: after / before = {ev['after'][0] / ev['before'][0]:.3f}")
    report = {"seeds": seeds, "before": a.before, "after": a.after, "cpu_s": cpu, "ratio": ratio, "evaluations": ev, "today": today}
    for name in ("online", "online-harsh"):
        rows = [x for x in today if x["scenario"] == name]
        run_s, tracker_s = sum(x["cpu_s"] for x in rows), sum(x["tracker_s"] for x in rows)
        report[f"today_share_{name}"] = tracker_s / run_s
        per, share = 1e3 * tracker_s / len(rows), 100 * tracker_s / run_s
        print(f"today (HEAD) {name}: the sensor and the filter (DsTracker) {per:.1f} ms CPU a run of {run_s / len(rows):.2f} s: {share:.1f}%")
    if a.json:
        a.json.write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
