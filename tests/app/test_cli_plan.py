"""`auvdock plan`: the printed figures and the trajectory JSON it writes."""

import json
import re
import time

import numpy as np
import pytest

from auvdock.cli import main
from auvdock.guidance import planners
from auvdock.guidance.problem import performance_index
from auvdock.scenarios import load_scenario

KEYS = ["t", "x", "y", "z", "psi", "u", "w", "r", "Tu", "Tw", "Tr"]


def test_plan_writes_the_trajectory_json(tmp_path, capsys):
    out = tmp_path / "traj.json"
    cpu0 = time.process_time()
    assert main(["plan", "offline", "--nodes", "25", "--out", str(out)]) == 0
    cpu_call = time.process_time() - cpu0
    text = capsys.readouterr().out
    for label in ("J (Eq. 16)", "CPU time", "arrival time", "max |r|", "BC residuals", "open loop"):
        assert label in text
    data = json.loads(out.read_text())
    assert data["method"] == "idvd" and data["nodes"] == 25 and data["scenario"] == "offline"
    assert all(len(data[k]) == 25 for k in KEYS)
    problem = load_scenario("offline").problem
    J = performance_index(np.array(data["t"]), np.array([data["Tu"], data["Tw"], data["Tr"]]).T, problem)
    assert abs(J - data["J"]) < 1e-12
    # the solve's and the set-up's CPU times: this process's, parts of the call, each the printed one
    assert data["cpu_time_s"] > 0 and data["cpu_time_s"] + data["setup_cpu_time_s"] <= cpu_call
    printed = re.search(r"CPU time +([0-9.]+) ms solve +\(([0-9.]+) ms one-off set-up\)", text)
    assert printed and printed.groups() == (f"{1e3 * data['cpu_time_s']:.2f}", f"{1e3 * data['setup_cpu_time_s']:.2f}")


def test_plan_lglps_writes_costates_and_hamiltonian(tmp_path, capsys):
    out = tmp_path / "l.json"
    assert main(["plan", "offline", "--method", "lglps10", "--nodes", "20", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["method"] == "lglps10" and data["status"] == "Solve_Succeeded"
    assert len(data["hamiltonian"]) == 20 and len(data["costates"]["lambda_Tu"]) == 20
    assert "Solve_Succeeded" in capsys.readouterr().out


def test_missing_casadi_is_one_line_exit_2(monkeypatch, capsys):
    import builtins

    real_import = builtins.__import__

    def no_casadi(name, *args, **kwargs):
        if name == "casadi":
            raise ImportError("No module named 'casadi'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_casadi)
    assert main(["plan", "offline", "--method", "lglps7"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'auvdock[lglps]'" in err[0]


@pytest.mark.slow
def test_compare_writes_table_1(tmp_path, capsys):
    out = tmp_path / "c.json"
    assert main(["compare", "offline", "--nodes", "15,20", "--repeat", "1", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    assert {(r["method"], r["nodes"]) for r in data["rows"]} == {(m, n) for m in planners.names() for n in (15, 20)}
    row = next(r for r in data["rows"] if r["method"] == "lglps10" and r["nodes"] == 20)
    for key in ("cpu_time_s", "cpu_time_spread_s", "J", "J_dense", "ratio_to_idvd", "bc_err_max", "arrival_time_s", "drho_m", "dpsi_deg", "status"):
        assert key in row
    assert "CPU time, ms (ratio to IDVD)" in capsys.readouterr().out
    idvd = next(r for r in data["rows"] if r["method"] == "idvd" and r["nodes"] == 20)
    assert abs(idvd["J_dense"] - idvd["J"]) < 0.01 * idvd["J"]  # the node trapezoid is close to the dense J


def test_unwritable_output_is_bad_input(tmp_path, capsys):
    target = tmp_path / "dir"
    target.mkdir()
    assert main(["plan", "offline", "--out", str(target)]) == 2  # a directory, not a file
    assert main(["run", "offline", "--json", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all("cannot write" in line for line in err)
