"""The paper's Table 1 on one core: `auvdock compare offline` for every method at N = 15, 25,
50, 75 (each cell the median CPU time of `--repeat` solves, the methods' solves interleaved
so that the host's drift meets them alike), then the headline ratios of the same run:
the 10-state LGLPS's median CPU time over IDVD's at 50 and 75 nodes.

    python benchmarks/bench_compare.py [--repeat 15] [--nodes 15,25,50,75] [--out compare.json]
"""

import json
import sys
import tempfile
from pathlib import Path

import _onecore  # noqa: F401  (must precede numpy)

from auvdock.cli import main

TARGETS = {50: "target >= 50, goal 100", 75: "target >= 500"}


def headline(rows: list[dict]) -> list[str]:
    cell = {(r["method"], r["nodes"]): r for r in rows}
    lines = []
    for n, target in TARGETS.items():
        if ("idvd", n) in cell and ("lglps10", n) in cell:
            idvd, lgl = cell[("idvd", n)]["cpu_time_s"], cell[("lglps10", n)]["cpu_time_s"]
            lines.append(f"N = {n}: lglps10 / idvd median CPU time = {lgl / idvd:.0f} ({target}); idvd {1e3 * idvd:.2f} ms, lglps10 {1e3 * lgl:.1f} ms")
    return lines


if __name__ == "__main__":
    args = sys.argv[1:]
    if "--repeat" not in args:
        args += ["--repeat", "15"]
    with tempfile.TemporaryDirectory() as tmp:
        out = args[args.index("--out") + 1] if "--out" in args else str(Path(tmp) / "compare.json")
        if "--out" not in args:
            args += ["--out", out]
        status = main(["compare", "offline", *args])
        print("\n".join(headline(json.loads(Path(out).read_text())["rows"])))
    sys.exit(status)
