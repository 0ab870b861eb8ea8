"""Operating envelopes (`auvdock montecarlo SCENARIO --sweep KEY=START:STOP:COUNT`): the
grid's trials (the same seeds at every point, the keys' values in the scenario and the
row), bad input refused before any trial, and a small sweep flown to its envelope."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from auvdock.campaign import Campaign
from auvdock.campaign.draws import trial_list
from auvdock.campaign.sweep import nominal, parse_axis, point_values, points
from auvdock.cli import main
from auvdock.errors import FieldError, ScenarioError
from auvdock.scenarios import load_scenario
from auvdock.stats import wilson

SHORT = Path(__file__).resolve().parents[1] / "data" / "short.toml"


def test_a_two_key_grid_flies_the_same_seeds_at_every_point():
    axes = (parse_axis("current.x=-0.1:0.1:3"), parse_axis("dock.y=0:3:4"))
    c = Campaign.create(str(SHORT), None, trials=2, seed=7, out="/nonexistent/sw", sweep=axes)
    trials = trial_list(c)
    assert c.set == "sweep" and len(trials) == 3 * 4 * 2
    assert [t.seed for t in trials] == [7, 8] * 12
    expected = [(x, y) for x in (-0.1, 0.0, 0.1) for y in (0.0, 1.0, 2.0, 3.0)]
    for t in trials:
        x, y = expected[t.index // 2]
        row = t.columns()
        assert row["point"] == t.index // 2 and row["sweep_current_x"] == pytest.approx(x) and row["sweep_dock_y"] == pytest.approx(y)
        sc = load_scenario(t.tables, t.scenario_name)
        assert sc.problem.current[0] == pytest.approx(x) and sc.problem.xf[1] == pytest.approx(y)
        assert t.command.split()[2] == f"/nonexistent/sw/scenarios/trial_{t.trial:04d}.toml"
    assert c.identity()["sweep"] == ["current.x=-0.1:0.1:3", "dock.y=0.0:3.0:4"]
    assert nominal(c.tables, "dock.y") == 2.0 and nominal(c.tables, "current.x") == 0.0  # short.toml has no [current]: the default


@pytest.mark.parametrize(
    ("sweeps", "says"),
    [
        (["nope.x=0:1:3"], "nope.x is not a key of a scenario"),
        (["current.model=0:1:3"], "current.model is not a number"),
        (["usbl.sigma_coeff=0:1e-5:3"], "has no [usbl] table"),
        (["dock.y=0:1:1"], "COUNT must lie in [2, 100], got 1"),
        (["dock.y=0:1:101"], "COUNT must lie in [2, 100], got 101"),
        (["dock.y=0:one:3"], "needs numbers START:STOP"),
        (["dock.y"], "needs KEY=START:STOP:COUNT"),
        (["dock.y=0:1:3", "dock.x=0:1:3", "dock.z=5:6:3"], "at most 2 keys"),
        (["dock.y=0:1:3", "dock.y=1:2:3"], "sweeps dock.y twice"),
        (["T=0:30:3"], "--sweep: at T = 0.0 the scenario is not valid (T: "),
    ],
)
def test_bad_sweeps_are_refused_before_any_trial(tmp_path, capsys, sweeps, says):
    out = tmp_path / "sw"
    flags = [f for s in sweeps for f in ("--sweep", s)]
    assert main(["montecarlo", str(SHORT), *flags, "--trials", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and says in err, err
    assert not out.exists()


def test_a_grid_point_is_found_by_its_index():
    axes = (parse_axis("current.x=-0.1:0.1:3"), parse_axis("dock.y=0:3:4"))
    assert [point_values(axes, i) for i in range(12)] == points(axes)
    assert [point_values(axes[1:], i) for i in range(4)] == points(axes[1:])


def test_a_sweep_whose_point_leaves_a_key_unread_is_refused_naming_the_point(tmp_path, capsys):
    """usbl.outlier swept from 0 with the file's outlier_range: at 0 nothing reads it, so
    that trial's scenario file would be refused by `auvdock run`; the sweep names the point."""
    scenario = tmp_path / "u.toml"
    scenario.write_text(SHORT.read_text() + "\n[usbl]\noutlier = 0.05\noutlier_range = 40.0\n")
    out = tmp_path / "sw"
    assert main(["montecarlo", str(scenario), "--sweep", "usbl.outlier=0:0.1:3", "--trials", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("auvdock: --sweep: at usbl.outlier = 0.0 the scenario is not valid (usbl.outlier_range: is read only with outlier > 0"), err
    assert len(err.splitlines()) == 1 and not out.exists()
    axes = (parse_axis("usbl.outlier=0.01:0.1:3"),)
    assert len(trial_list(Campaign.create(str(scenario), None, trials=1, out="/nonexistent/sw", sweep=axes))) == 3


@pytest.mark.parametrize(
    "usbl, sweep",
    [
        ("outlier_range = 40.0", "usbl.outlier=0.01:0.1:3"),  # the file's outlier is 0
        ("latency = false\nsound_speed = 1480.0", "usbl.retries=1:3:3"),  # no latency, no retries in the file
        ("latency = false\nprocessing_delay_s = 0.3", "usbl.retries=1:3:3"),
    ],
)
def test_a_key_that_every_point_makes_read_is_taken_from_the_file(tmp_path, usbl, sweep):
    """The file alone was refused ('usbl.outlier_range: is read only with outlier > 0 ...;
    remove it') though every point of the sweep reads the key (hostile5 E2); each point's
    scenario is checked, with the key read there. At a point that leaves it unread: refused."""
    scenario = tmp_path / "u.toml"
    scenario.write_text(SHORT.read_text() + f"\n[usbl]\n{usbl}\n")
    with pytest.raises(ScenarioError, match="is read only with"):
        load_scenario(scenario)
    trials = trial_list(Campaign.create(str(scenario), None, trials=1, out="/nonexistent/sw", sweep=(parse_axis(sweep),)))
    key, value = usbl.splitlines()[-1].split(" = ")
    assert len(trials) == 3 and all(t.tables["usbl"][key] == float(value) for t in trials)
    at_zero = sweep.replace("0.01:", "0:").replace("1:3:3", "0:2:3")
    with pytest.raises(FieldError, match=r"at usbl\.\w+ = 0\.0 the scenario is not valid"):
        trial_list(Campaign.create(str(scenario), None, trials=1, out="/nonexistent/sw", sweep=(parse_axis(at_zero),)))


@pytest.mark.slow
def test_a_one_key_sweep_gives_its_curve(tmp_path, capsys, monkeypatch):
    out = tmp_path / "sw"
    args = ["montecarlo", str(SHORT), "--sweep", "dock.y=0:4:3", "--trials", "2", "--workers", "1", "--out", str(out)]
    main(args)
    rows = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    env = json.loads((out / "envelope.json").read_text())
    assert env["keys"] == ["dock.y"] and env["operating_point"] == {"dock.y": 2.0} and len(env["points"]) == 3
    for p in env["points"]:
        mine = [r for r in rows if r["point"] == p["point"]]
        assert p["runs"] == 2 and p["docked"] == sum(r["docked"] for r in mine) and (p["low"], p["high"]) == wilson(p["docked"], 2)
        assert {r["seed"] for r in mine} == {0, 1} and {r["sweep_dock_y"] for r in mine} == {p["dock.y"]}
    assert (out / "envelope.png").read_bytes()[:4] == b"\x89PNG"
    capsys.readouterr()
    import auvdock.campaign.report as report

    monkeypatch.setattr(report, "write_figures", lambda *a: [])  # the rows are the claim here: the figures were drawn above
    assert main([*args, "--resume"]) in (0, 1)  # nothing left to fly: the same rows
    assert len((out / "trials.jsonl").read_text().splitlines()) == 6
