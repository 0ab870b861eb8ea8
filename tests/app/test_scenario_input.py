"""Bad scenario input: one line naming the file, the key and why; exit 2; nothing written."""

import pytest

from auvdock.cli import main
from auvdock.models import models_dir
from auvdock.scenarios import load_scenario

OFFLINE = (models_dir() / "scenarios" / "offline.toml").read_text()


def edited(old: str, new: str) -> str:
    assert old in OFFLINE
    return OFFLINE.replace(old, new, 1)


CASES = {
    "unknown key": (edited("u = 0.4", "u = 0.4\nspeed = 1.0"), "dock.speed", "unknown key"),
    "missing field": (edited("psi_deg = 45.0\n", ""), "dock.psi_deg", "missing"),
    "wrong type": (edited("x = 150.0", 'x = "far"'), "dock.x", "must be a number"),
    "NaN": (edited("y = 75.0", "y = nan"), "dock.y", "NaN"),
    "T <= 0": (edited("T = 120.0", "T = 0.0"), "T", "> 0"),
    "start in no-fly zone": (OFFLINE + "\n[[obstacles]]\nx = 51.0\ny = 50.0\nz = 5.0\nradius = 3.0\n", "obstacles[0]", "start"),
    "dock in no-fly zone": (OFFLINE + "\n[[obstacles]]\nx = 150.0\ny = 74.0\nz = 10.0\nradius = 2.0\n", "obstacles[0]", "dock"),
    "u below current": (edited("u = 0.3", "u = 0.2"), "start.u", "current"),
    "dock depth <= 0": (edited("z = 10.0", "z = -1.0"), "dock.z", "depth"),
    "bad toml": ("T = = 3", "toml", ""),
    "no-fly zone on the funnel": (OFFLINE + "\n[[obstacles]]\nx = 151.5\ny = 76.5\nz = 10.0\nradius = 0.5\n", "obstacles[0]", "funnel"),
    "seabed above the dock": (edited("depth = 30.0", "depth = 8.0"), "seabed.depth", "below the dock"),
    "negative model mass": (OFFLINE + "\n[model]\nm = -30.5\n", "model.m", "> 0"),
    "usbl period <= 0": (OFFLINE + "\n[usbl]\nperiod_s = 0.0\n", "usbl.period_s", "> 0"),
    "radius <= 0": (OFFLINE + "\n[[obstacles]]\nx = 100.0\ny = 10.0\nz = 5.0\nradius = 0.0\n", "obstacles[0].radius", "> 0"),
    "unknown vehicle": (OFFLINE + '\n[vehicle]\nmodel = "nautilus"\n', "vehicle.model", "no such vehicle (have: remus100)"),
    "vehicle not a name": (OFFLINE + "\n[vehicle]\nmodel = 100\n", "vehicle.model", "must be a string"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_scenario_exits_2_with_one_line(tmp_path, capsys, case):
    text, key, why = CASES[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "plan.json"
    code = main(["plan", str(path), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert str(path) in lines[0] and f": {key}:" in lines[0] and why in lines[0], lines[0]
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [path]


def test_unknown_builtin_and_missing_file(tmp_path, capsys):
    assert main(["plan", "no_such_scenario"]) == 2
    assert main(["plan", str(tmp_path / "missing.toml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "no such built-in" in err[0] and "file not found" in err[1]


def test_cli_has_no_traceback_on_bad_input(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(CASES["NaN"][0])
    assert main(["plan", str(path)]) == 2  # what `python -m auvdock.cli` runs (a refusal as a process: tests/app/test_cli_hostile.py)
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_offline_scenario_is_the_papers_case():
    p = load_scenario("offline").problem
    assert p.x0[:3] == (50.0, 50.0, 5.0) and p.xf[:3] == (150.0, 75.0, 10.0)
    assert p.T == 120.0 and p.current == (0.25, 0.25)
    # steady motion: the initial surge thrust balances the drag at 0.3 m/s (Eq. 3)
    assert p.controls0[0] == pytest.approx(13.5 * 0.3 + 1.62 * 0.09)
    assert p.controlsf[0] == pytest.approx(13.5 * 0.4 + 1.62 * 0.16)


def test_estimator_noise_from_the_scenario(tmp_path):
    import math

    from auvdock.sim.estimator import EstimatorNoise

    path = tmp_path / "noisy.toml"
    path.write_text(OFFLINE + "\n[estimator]\nposition = 0.5\nheading_deg = 2.0\n")
    noise = load_scenario(path).estimator
    assert noise.position == 0.5 and noise.heading == pytest.approx(math.radians(2.0))
    assert noise.depth == EstimatorNoise().depth  # absent keys keep the defaults
    path.write_text(OFFLINE + "\n[estimator]\nposition = -1.0\n")
    assert main(["plan", str(path)]) == 2


def test_the_scenario_names_its_vehicle():
    assert load_scenario("offline").vehicle == "remus100"  # the default
