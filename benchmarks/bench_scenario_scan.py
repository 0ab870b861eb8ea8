"""CPU time of the scenario loader on the worst files of about 1 MiB (auvdock/scenarios.py's
`_prescan` before Python's tomllib), and of tomllib alone on the same text where it is slow.

    python benchmarks/bench_scenario_scan.py
"""

import _onecore  # noqa: F401, I001  (one core, before numpy)
import contextlib
import tempfile
import time
import tomllib
from pathlib import Path

from auvdock.errors import ScenarioError
from auvdock.scenarios import MAX_FILE_BYTES, load_scenario

BODY = (Path(__file__).resolve().parents[1] / "tests" / "data" / "short.toml").read_text()
CASES = {
    "dotted key, 60 000 parts": "a" + ".a" * 60_000 + " = 1\n",
    "dotted key, 20 000 parts": "a" + ".a" * 20_000 + " = 1\n",
    "header, 20 000 parts": "[" + ".".join(["a"] * 20_000) + "]\n",
    "array of 500 000 items": "x = [" + "1," * 500_000 + "]\n",
    "100 000 tables": "".join(f"[t{i}]\n" for i in range(100_000)),
    "9 990 keys (within the cap)": "[junk]\n" + "".join(f"k{i} = 1.5\n" for i in range(9_990)),
    "one string of 1 MiB": 'x = "' + "a" * (MAX_FILE_BYTES - 2000) + '"\n',
    "unterminated escapes": 'x = "' + '\\"' * 450_000 + "\n",
    "nested arrays": "x = " + "[" * 1_000_000 + "\n",
}


def cpu(fn, *args, errors=()) -> float:
    t0 = time.process_time()
    with contextlib.suppress(*errors):
        fn(*args)
    return time.process_time() - t0


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for name, tail in CASES.items():
            text = (BODY + "\n" + tail)[:MAX_FILE_BYTES]
            path = Path(tmp) / "case.toml"
            path.write_text(text)
            load = cpu(load_scenario, path, errors=(ScenarioError,))
            raw = cpu(tomllib.loads, text, errors=(ValueError, RecursionError)) if "60 000" not in name else float("nan")  # about 53 s: not run
            print(f"{name:32s} {len(text) / 1e6:5.2f} MB   load_scenario {load:6.3f} s CPU   tomllib alone {raw:6.3f} s")


if __name__ == "__main__":
    main()
