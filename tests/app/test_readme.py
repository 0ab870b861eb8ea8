"""The README's Python example runs as written, and prints what it promises."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # the README's commands run as written (a whole run)

ROOT = Path(__file__).resolve().parents[2]


def python_blocks() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", (ROOT / "README.md").read_text(), flags=re.M | re.S)


def test_the_python_example_runs_as_written(tmp_path):
    (block,) = python_blocks()
    proc = subprocess.run([sys.executable, "-c", block], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "docked True" in proc.stdout and "J = 0.207" in proc.stdout
    assert (tmp_path / "runs" / "api_example.rrd").stat().st_size > 10_000


def readme_commands() -> list[str]:
    """Every concrete `auvdock ...` command the README quotes (in code blocks, after the
    first block's `&&`, or in backticks); synopses with placeholders are left out."""
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"^```[^\n]*\n(.*?)^```", text, flags=re.M | re.S)
    prose = re.sub(r"^```.*?^```", "", text, flags=re.M | re.S)
    found = re.findall(r"`(auvdock [^`\n]+)`", prose)
    for block in blocks:
        for line in block.splitlines():
            line = line.split("#")[0].strip()
            if "auvdock " in line:
                found.append(line[line.index("auvdock ") :])
    concrete = [c.strip() for c in found if not re.search(r"\.\.\.|\[|\$|\b[A-Z]{2,}\b|^auvdock \w+$", c)]
    return sorted(set(concrete))


# Runs as written; the others (minutes of work each: Table 1 at 15 repeats, 400-trial
# campaigns, the full report, a re-run of a campaign's trial) are parsed and their
# scenario loaded here, and run in reduced form by their own tests.
RUN_AS_WRITTEN = ("auvdock run offline", "auvdock replay")


def test_readme_commands_parse_and_the_quick_ones_run(tmp_path, monkeypatch, capsys):
    from auvdock.cli import build_parser, main
    from auvdock.scenarios import builtin_scenarios, load_scenario

    commands = readme_commands()
    assert len(commands) >= 8, commands
    run = sorted((c for c in commands if c.startswith(RUN_AS_WRITTEN)), key=lambda c: c.startswith("auvdock replay"))
    for command in commands:
        args = build_parser().parse_args(command.split()[1:])
        if getattr(args, "scenario", None) in builtin_scenarios():
            load_scenario(args.scenario)
    monkeypatch.chdir(tmp_path)  # in-process: the same argv, the same exit rule (auvdock.cli.main)
    for command in run:
        code = main(command.split()[1:])
        err = capsys.readouterr().err
        expected = 1 if command.startswith("auvdock replay") else 0  # no display here: replay says how
        assert code == expected and "Traceback" not in err, (command, err)
