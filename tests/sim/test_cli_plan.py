"""`auvdock plan`: the printed figures and the trajectory JSON of DESIGN.md."""

import json

import numpy as np

from auvdock.guidance.problem import performance_index
from auvdock.sim.cli import main
from auvdock.sim.scenario import load_scenario

KEYS = ["t", "x", "y", "z", "psi", "u", "w", "r", "Tu", "Tw", "Tr"]


def test_plan_writes_the_trajectory_json(tmp_path, capsys):
    out = tmp_path / "traj.json"
    assert main(["plan", "offline", "--nodes", "25", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    for label in ("J (Eq. 16)", "CPU time", "arrival time", "max |r|", "BC residuals", "open loop"):
        assert label in text
    data = json.loads(out.read_text())
    assert data["method"] == "idvd" and data["nodes"] == 25 and data["scenario"] == "offline"
    assert all(len(data[k]) == 25 for k in KEYS)
    problem = load_scenario("offline").problem
    J = performance_index(np.array(data["t"]), np.array([data["Tu"], data["Tw"], data["Tr"]]).T, problem)
    assert abs(J - data["J"]) < 1e-12
    assert data["cpu_time_s"] > 0
