"""Start-up cost of the command line: the CPU time (user + system, of the child process,
from resource.getrusage) of commands that do little or nothing but start, and what each
imports, measured in fresh interpreters.

    python benchmarks/bench_startup.py [--repeat 5]

The targets (issue 18): `auvdock --help` and a refused input at most 0.3 s of CPU,
`auvdock plan offline` at most 1 s. CPU time, not wall time: on a loaded host the wall
time grows with the load, the CPU time much less (the median of --repeat runs is printed,
with the range). Each row also names the heavy libraries the command imported.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

AUVDOCK = str(Path(sys.executable).parent / "auvdock")
HEAVY = ("numpy", "scipy", "matplotlib", "distributed", "mujoco", "rerun", "casadi", "numba", "pyarrow")
COMMANDS = (  # (label, arguments, expected exit status, target CPU s)
    ("auvdock --help", ["--help"], 0, 0.3),
    ("auvdock run --help", ["run", "--help"], 0, 0.3),
    ("refused flag: run offline --seed -1", ["run", "offline", "--seed", "-1"], 2, 0.3),
    ("refused flag: montecarlo offline --trials 0", ["montecarlo", "offline", "--trials", "0"], 2, 0.3),
    ("refused scenario: plan no_such_scenario", ["plan", "no_such_scenario"], 2, 0.3),
    ("auvdock plan offline", ["plan", "offline"], 0, 1.0),
)
PROBE = (  # the modules a command imported, printed by the interpreter at exit
    "import atexit, sys\n"
    "atexit.register(lambda: print('IMPORTED ' + ' '.join(sorted({m.split('.')[0] for m in sys.modules})), file=sys.stderr))\n"
    "from auvdock.cli import main\n"
    "sys.exit(main(sys.argv[1:]))\n"
)


def child_cpu(argv: list[str], cwd: str) -> tuple[float, int, str]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, check=False)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, proc.returncode, proc.stderr


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f}; median of {args.repeat} runs (range) of the child's CPU time")
    with tempfile.TemporaryDirectory() as cwd:
        for label, flags, status, target in COMMANDS:
            times = []
            for _ in range(args.repeat):
                cpu, code, _ = child_cpu([AUVDOCK, *flags], cwd)
                assert code == status, (label, code)
                times.append(cpu)
            _, _, err = child_cpu([sys.executable, "-c", PROBE, *flags], cwd)
            imported = next((line.split()[1:] for line in err.splitlines() if line.startswith("IMPORTED ")), [])
            heavy = [m for m in HEAVY if m in imported] or ["none"]
            med = statistics.median(times)
            verdict = "ok" if med <= target else "OVER"
            print(f"{label:<46} {med:6.3f} s CPU ({min(times):.3f}-{max(times):.3f})  target {target:g} s {verdict:<4}  imports: {', '.join(heavy)}")


if __name__ == "__main__":
    main()
