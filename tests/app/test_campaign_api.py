"""The campaign as a library (auvdock.campaign): scenarios from tables (no TOML round trip),
a trial's file that reads back to its tables, a new draw set through the extension point,
and the rule that no command removes or replaces what it did not make (reproduce and
montecarlo refuse a folder holding something else, before any work, and leave it as it was).
None of these fly a trial."""

from __future__ import annotations

import dataclasses
import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from auvdock.campaign import Campaign, DrawSet, Existing, run_campaign
from auvdock.campaign import draws as draws_module
from auvdock.campaign.draws import trial_list
from auvdock.campaign.store import Store
from auvdock.cli import main
from auvdock.errors import FieldError, ScenarioError
from auvdock.scenarios import load_scenario, read_tables
from auvdock.seeds import SEED_LIMIT, check_seeds

SHORT = Path(__file__).resolve().parents[1] / "data" / "short.toml"


def snapshot(folder: Path) -> dict:
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_tables_load_as_their_file_does():
    path, _, tables = read_tables("online")
    from_file, from_tables = load_scenario(path), load_scenario(tables, "online")
    assert from_tables.problem == from_file.problem and from_tables.usbl == from_file.usbl
    assert from_tables.estimator == from_file.estimator and from_tables.dock == from_file.dock
    assert from_tables.path is None and from_tables.name == "online"
    bad = {**tables, "start": {**tables["start"], "u": "fast"}}
    with pytest.raises(ScenarioError) as err:
        load_scenario(bad, "trial_0007")
    assert str(err.value).startswith("trial_0007: start.u: must be a number")


def test_a_trials_file_reads_back_to_its_tables_bit_for_bit():
    c = Campaign.create(str(SHORT), "both", trials=3, seed=11, out="/nonexistent/mc")
    for t in trial_list(c):
        if t.set == "seeds":
            continue
        text = t.scenario_text()
        assert text.startswith(f"# trial {t.trial} of `auvdock montecarlo")
        assert tomllib.loads(text) == t.tables  # floats through repr: the same bits
        assert load_scenario(tomllib.loads(text), "x").problem == load_scenario(t.tables, "y").problem


def test_a_new_draw_set_is_one_registration(monkeypatch):
    """The extension point of docs/architecture.md: a set that draws the current."""

    def draw_current(rng: np.random.Generator, tables: dict, c: Campaign) -> dict:
        x, y = rng.uniform(-0.2, 0.2, 2)
        return {**tables, "current": {"x": float(x), "y": float(y)}}

    monkeypatch.setattr(draws_module, "SETS", dict(draws_module.SETS))
    spec = draws_module.register(DrawSet("uniform_current", 9, "the current drawn", draw_current, "[current] x, y", columns=("current.x", "current.y")))
    with pytest.raises(ValueError, match="code 9 is taken"):
        draws_module.register(dataclasses.replace(spec, name="other"))
    c = Campaign.create(str(SHORT), "uniform_current", trials=4, seed=3, out="/nonexistent/mc")
    trials = trial_list(c)
    assert c.hydro == 0.1 and [t.seed for t in trials] == [3, 4, 5, 6]
    for t in trials:
        assert t.changes_scenario and "[current] x, y drawn" in t.header
        row = t.columns()
        assert row["current_x"] == t.tables["current"]["x"] and abs(row["current_y"]) <= 0.2
        assert t.command.split()[2] == f"/nonexistent/mc/scenarios/trial_{t.trial:04d}.toml"
        assert load_scenario(t.tables, t.scenario_name).problem.current == (row["current_x"], row["current_y"])
    assert len({t.tables["current"]["x"] for t in trials}) == 4
    assert c.tables == tomllib.loads(SHORT.read_text())  # the campaign's own tables untouched


def test_a_draw_the_loader_refuses_is_bad_input(monkeypatch):
    monkeypatch.setattr(draws_module, "SETS", dict(draws_module.SETS))
    draws_module.register(DrawSet("too_fast", 98, "a current faster than the dock", lambda rng, t, c: {**t, "current": {"x": 50.0, "y": 0.0}}, "[current] x"))
    with pytest.raises(ScenarioError, match="trial 0's draw is not a valid scenario"):
        trial_list(Campaign.create(str(SHORT), "too_fast", trials=1, out="/nonexistent/mc"))


@pytest.mark.parametrize(
    "kw, field",
    [({"trials": 0}, "trials"), ({"set": "nope"}, "set"), ({"hydro": 1.0}, "hydro"), ({"seed": -1}, "seed"), ({"seed": SEED_LIMIT - 2, "trials": 2}, "seed")],
)
def test_campaign_fields_are_named_in_errors(kw, field):
    with pytest.raises(FieldError) as err:
        Campaign.create(str(SHORT), **kw)
    assert err.value.field == field and str(err.value).startswith(f"campaign: {field}: ")


def test_one_seed_rule():
    assert check_seeds(SEED_LIMIT - 1) == SEED_LIMIT - 1
    assert check_seeds(SEED_LIMIT - 4, 4) == SEED_LIMIT - 4
    for seed, count in ((SEED_LIMIT, 1), (SEED_LIMIT - 4, 5), (-1, 1), (True, 1), (1.0, 1)):
        with pytest.raises(FieldError):
            check_seeds(seed, count)  # type: ignore[arg-type]
    with pytest.raises(FieldError, match=rf"must be at most 2\*\*63 - 4 = {SEED_LIMIT - 4} "):  # the bound itself, accepted above
        check_seeds(SEED_LIMIT - 3, 4)


def test_another_campaigns_folder_is_refused_and_left_as_it_was(tmp_path):
    out = tmp_path / "mc"
    first = Campaign.create(str(SHORT), "dock", trials=2, seed=0, out=out)
    with Store(first) as store:
        store.begin(trial_list(first))
    (out / "notes.txt").write_text("mine")
    before = snapshot(out)
    other = dataclasses.replace(first, seed=1)
    for existing in Existing:
        with pytest.raises(FieldError, match=r"another campaign|already holds") as err:
            run_campaign(other, workers=1, existing=existing)
        assert err.value.field == "out"
    for existing in (Existing.RESUME, Existing.RESUME_OR_START):
        with Store(first, existing) as store:  # one at a time: a store holds the folder's lock
            assert store.resumed
    assert snapshot(out) == before


def _reproduce_folder(tmp_path: Path) -> tuple[Path, dict]:
    """A report folder whose montecarlo-offline/ holds a trials.jsonl and an unrelated file."""
    out = tmp_path / "report"
    folder = out / "montecarlo-offline"
    folder.mkdir(parents=True)
    (folder / "trials.jsonl").write_text(json.dumps({"trial": 0, "docked": True}) + "\n")
    (folder / "my_notes.md").write_text("not the campaign's")
    return out, snapshot(out)


def test_reproduce_refuses_a_folder_it_did_not_make_before_any_work(tmp_path, capsys):
    out, before = _reproduce_folder(tmp_path)
    assert main(["reproduce", "--tiny", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("auvdock: --out: ") and "montecarlo-offline" in err and "\n" not in err
    assert snapshot(out) == before and sorted(p.name for p in tmp_path.iterdir()) == ["report"]


def test_reproduce_with_a_scheduler_in_the_environment_refuses_workers_first(tmp_path, capsys, monkeypatch):
    """The data-loss path of issue 18: DASK_SCHEDULER_ADDRESS set and --workers given."""
    out, before = _reproduce_folder(tmp_path)
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "tcp://127.0.0.1:1")
    assert main(["reproduce", "--tiny", "--workers", "2", "--out", str(out)]) == 2
    assert capsys.readouterr().err.startswith("auvdock: --workers: sizes a local cluster")
    assert snapshot(out) == before


def test_reproduce_refuses_a_seed_its_campaigns_cannot_use(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["reproduce", "--tiny", "--seed", str(SEED_LIMIT - 1), "--out", str(out)]) == 2
    assert capsys.readouterr().err.startswith("auvdock: --seed: must be at most 2**63 - ")
    assert not out.exists()


def test_montecarlo_refuses_another_campaigns_folder(tmp_path, capsys):
    out = tmp_path / "mc"
    c = Campaign.create(str(SHORT), "both", trials=2, seed=0, out=out)
    with Store(c) as store:
        store.begin(trial_list(c))
    before = snapshot(out)
    argv = ["montecarlo", str(SHORT), "--trials", "2", "--seed", "5", "--out", str(out)]
    assert main([*argv, "--resume"]) == 2
    assert capsys.readouterr().err.startswith(f"auvdock: --out: {out} holds another campaign (seed 0, not 5)")
    assert main(argv) == 2
    assert capsys.readouterr().err.startswith(f"auvdock: --out: {out} already holds a campaign")
    assert snapshot(out) == before
