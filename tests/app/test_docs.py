"""The project's docs stand alone and match the code: every scenario key documented,
every built-in scenario loads, no doc points outside the repository."""

import re
from pathlib import Path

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
def test_every_builtin_scenario_loads(name):
    assert load_scenario(name).problem.T > 0


def test_docs_stand_alone():
    for path in [ROOT / "README.md", *(ROOT / "docs").glob("*.md")]:
        text = path.read_text()
        assert "shared/" not in text and "DESIGN.md" not in text, f"{path.name} points outside the repository"
        for link in re.findall(r"\]\(([^)#]+)\)", text):
            if not link.startswith("http"):
                assert (path.parent / link).exists(), f"{path.name}: broken link {link}"
