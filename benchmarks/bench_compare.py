"""The paper's Table 1 on one core: `auvdock compare` for every method at N = 15, 25, 50, 75.

    python benchmarks/bench_compare.py [--repeat 15] [--out compare.json]
"""

import sys

import _onecore  # noqa: F401  (must precede numpy)
from auvdock.cli import main

if __name__ == "__main__":
    args = sys.argv[1:]
    if "--repeat" not in args:
        args += ["--repeat", "15"]
    sys.exit(main(["compare", "offline", *args]))
