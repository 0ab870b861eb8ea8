"""The project's docs stand alone and match the code: every scenario key documented,
every built-in scenario loads, no doc points outside the repository."""

import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from auvdock.scenarios import REQUIRED, _schema, builtin_scenarios, load_scenario

ROOT = Path(__file__).resolve().parents[2]


def accepted_keys() -> set[str]:
    keys = set()
    for table, spec in _schema().items():
        if spec is REQUIRED:
            keys.add(table)
        else:
            for key in spec[0] if isinstance(spec, list) else spec:
                keys.add(f"{table}.{key}")
    return keys


def test_every_scenario_key_is_documented():
    text = (ROOT / "docs" / "scenarios.md").read_text()
    documented = set(re.findall(r"^\| `([A-Za-z_.]+)` \|", text, flags=re.M))
    assert accepted_keys() - documented == set(), "keys the loader accepts but docs/scenarios.md does not describe"
    assert documented - accepted_keys() == set(), "keys docs/scenarios.md describes but the loader refuses"


@pytest.mark.parametrize("name", builtin_scenarios())
def test_every_builtin_scenario_loads_as_its_file_says(name):
    """The problem carries the file's own numbers (read here with tomllib, degrees converted here)."""
    path = ROOT / "models" / "scenarios" / f"{name}.toml"
    raw = tomllib.loads(path.read_text())
    p = load_scenario(name).problem
    start, dock = raw["start"], raw["dock"]
    assert raw["T"] == p.T
    assert p.x0[:5] == (start["x"], start["y"], start["z"], math.radians(start["psi_deg"]), start["u"])
    assert p.xf == (dock["x"], dock["y"], dock["z"], math.radians(dock["psi_deg"]), dock["u"], 0.0, 0.0)
    current = raw.get("current", {})
    if "profile" in current:  # a stratified current: its profile at the start's depth, interpolated here
        z, n, e = zip(*current["profile"], strict=True)
        assert p.current == pytest.approx((np.interp(start["z"], z, n), np.interp(start["z"], z, e)), abs=1e-12)
    else:
        assert p.current == (current.get("x", 0.0), current.get("y", 0.0))
    assert [(o.center, o.radius) for o in p.obstacles] == [((o["x"], o["y"], o["z"]), o["radius"]) for o in raw.get("obstacles", [])]


def test_the_code_stands_alone():
    """No module or test points at a document outside the repository."""
    for folder in ("auvdock", "guidance", "control", "sim", "models", "tests", "benchmarks"):
        for path in (ROOT / folder).rglob("*.py"):
            if path == Path(__file__).resolve():
                continue
            text = path.read_text()
            assert "DESIGN.md" not in text and "/work/shared" not in text, f"{path.relative_to(ROOT)} points outside the repository"


def test_docs_stand_alone():
    for path in [ROOT / "README.md", *(ROOT / "docs").glob("*.md")]:
        text = path.read_text()
        assert "shared/" not in text and "DESIGN.md" not in text, f"{path.name} points outside the repository"
        for link in re.findall(r"\]\(([^)#]+)\)", text):
            if not link.startswith("http"):
                assert (path.parent / link).exists(), f"{path.name}: broken link {link}"


def _synopsis() -> dict[str, str]:
    """docs/cli.md's synopsis: each subcommand's lines (continuation lines joined)."""
    block = (ROOT / "docs" / "cli.md").read_text().split("```\n", 2)[1]
    out: dict[str, str] = {}
    command = ""
    for line in block.splitlines():
        if line.startswith("auvdock "):
            command = line.split()[1]
            out[command] = line
        elif line.strip() and command:
            out[command] += " " + line.strip()
    return out


def test_the_cli_synopsis_is_the_parsers():
    """Every subcommand of the parser is in docs/cli.md's synopsis with every option it takes, and nothing else."""
    import argparse

    from auvdock.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    synopsis = _synopsis()
    assert set(synopsis) == set(sub.choices)
    for name, parser in sub.choices.items():
        options = {o for a in parser._actions if a.help != argparse.SUPPRESS for o in a.option_strings if o.startswith("--") and o != "--help"}
        documented = set(re.findall(r"--[a-z][a-z-]*", synopsis[name])) - {"--debug"}
        assert options == documented, f"{name}: the parser's {sorted(options - documented)}, the doc's {sorted(documented - options)}"
