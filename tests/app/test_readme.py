"""The README's Python example runs as written, and prints what it promises."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def python_blocks() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", (ROOT / "README.md").read_text(), flags=re.M | re.S)


def test_the_python_example_runs_as_written(tmp_path):
    (block,) = python_blocks()
    proc = subprocess.run([sys.executable, "-c", block], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "docked True" in proc.stdout and "J = 0.207" in proc.stdout
    assert (tmp_path / "runs" / "api_example.rrd").stat().st_size > 10_000
