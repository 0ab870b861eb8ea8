"""Closed-loop SITL docking on the 6-DOF vehicle (paper Sec. 5.2, Table 3)."""

import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import rerun.chunk

from auvdock.cli import main
from auvdock.guidance.planners import make_planner
from auvdock.guidance.problem import Obstacle
from auvdock.recording import ENTITIES, write_recording
from auvdock.scenarios import load_scenario
from auvdock.sim.estimator import EstimatorNoise
from auvdock.sim.simulation import RunConfig, Simulation, build_world, run
from auvdock.sim.vehicle import GROUPS

pytestmark = pytest.mark.slow  # whole SITL runs


@pytest.fixture(scope="module")
def offline_scenario():
    return load_scenario("offline")


@pytest.fixture(scope="module")
def exact_run(offline_scenario):
    return run(offline_scenario, RunConfig(noise=EstimatorNoise.none()))


def test_table_3_accuracy_without_sensor_noise(exact_run):
    result, log = exact_run
    assert result.ended == "terminal" and result.captured and result.t_final_s == pytest.approx(120.0 + result.capture_time_s)
    assert result.drho_m <= 0.1 and result.dpsi_deg <= 1.1  # the paper's Table 3: 0.1 m, 1.1 deg
    assert result.docked


def test_the_vehicle_is_data_a_permuted_layout_flies_the_same_run(tmp_path, exact_run, offline_scenario):
    """The scenario's vehicle is a table and an MJCF: the same REMUS with its actuators listed
    in another order flies the same run (allocation, physics and log follow the MJCF's order)."""
    import re

    from auvdock.sim.vehicle import vehicle_table

    table = vehicle_table("remus100")
    order = ["vert_aft", "lat_fore", "prop", "vert_fore", "lat_aft", "fin_stbd", "fin_top", "fin_port", "fin_bottom"]
    block = "\n".join(f'    <general name="{a}" site="{a}"/>' for a in order)
    xml = re.sub(r"<actuator>.*</actuator>", f"<actuator>\n{block}\n  </actuator>", (table.parent / "auv.xml").read_text(), flags=re.S)
    (tmp_path / "auv.xml").write_text(xml)
    (tmp_path / "permuted.toml").write_text(table.read_text())
    result, log = run(replace(offline_scenario, vehicle=str(tmp_path / "permuted.toml")), RunConfig(noise=EstimatorNoise.none()))
    reference, ref_log = exact_run
    assert result.drho_m == pytest.approx(reference.drho_m, abs=1e-6) and result.dpsi_deg == pytest.approx(reference.dpsi_deg, abs=1e-4)
    assert log.vehicle.thruster_names == tuple(order[:5])
    by_name = dict(zip(log.vehicle.thruster_names, log.thrust.T, strict=True))
    for i, name in enumerate(ref_log.vehicle.thruster_names):
        assert np.allclose(by_name[name], ref_log.thrust[:, i], atol=1e-6)


def test_thrusters_unsaturated_and_hull_level(exact_run):
    result, log = exact_run
    assert result.saturation_fraction <= 0.01
    assert result.max_roll_deg <= 5.0 and result.max_pitch_deg <= 5.0
    assert np.max(np.abs(log.thrust)) <= 25.0 + 1e-9


def test_result_is_the_true_final_state_and_eq67_the_state_at_T(exact_run, offline_scenario):
    result, log = exact_run
    assert np.allclose(result.final_position, log.position[-1])
    at_T = log.position[int(np.searchsorted(log.t, offline_scenario.problem.T - 1e-9))]
    assert np.allclose(result.position_at_T, at_T)
    dock = np.array(offline_scenario.problem.xf[:3])
    assert result.drho_m == pytest.approx(float(np.linalg.norm(at_T - dock)))


@pytest.fixture(scope="module")
def noisy_run(offline_scenario):
    """The offline run with the estimator's noise (seed 3), shared by the tests below: the
    nominal vehicle's case, the determinism test's first run, the chattering bound's."""
    return run(offline_scenario, RunConfig(seed=3))


@pytest.mark.parametrize("factor", [None, 0.9, 1.1])
def test_docks_with_estimator_noise_and_10_percent_model_error(offline_scenario, noisy_run, factor):
    if factor is None:
        result, _ = noisy_run
    else:
        result, _ = run(offline_scenario, RunConfig(seed=3, uncertainty={g: factor for g in GROUPS}))
    assert result.docked, result
    assert result.saturation_fraction <= 0.01


def test_recording_holds_the_run(tmp_path, exact_run, offline_scenario):
    result, log = exact_run
    path = write_recording(tmp_path / "run.rrd", offline_scenario, result, log)
    reader = rerun.chunk.RrdReader(path)
    assert len(reader.recordings()) == 1 and reader.blueprints()  # one recording, a default blueprint
    store = reader.store()
    chunks = list(store.stream())
    entities = {c.entity_path for c in chunks}
    for name in ENTITIES:
        assert "/" + name in entities, name
    pose = [c for c in chunks if c.entity_path == "/world/vehicle" and not c.is_static]
    translations = np.concatenate([np.array(c.to_record_batch().column("Transform3D:translation").to_pylist()).reshape(-1, 3) for c in pose])
    assert np.allclose(translations[-1], result.final_position, atol=1e-5)
    assert len(translations) == len(log.t)
    env = dict(os.environ, CI="true")
    rerun_bin = Path(sys.executable).parent / "rerun"
    proc = subprocess.run([str(rerun_bin), "rrd", "verify", str(path)], capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stderr
    assert not list(tmp_path.glob(".*.tmp"))


class FailingPlanner:
    """IDVD whose solves for which `fail(call number, problem)` holds come back failed (as if
    infeasible; `broken`: with non-finite states, a solve that blew up)."""

    def __init__(self, fail, broken: bool = False):
        self.inner, self.fail, self.calls, self.broken = make_planner("idvd", 50)[0], fail, 0, broken
        self.name, self.nodes = "idvd", 50

    def solve(self, problem, warm=None):
        self.calls += 1
        traj = self.inner.solve(problem, warm)
        if not self.fail(self.calls, problem):
            return traj
        states = np.full_like(traj.states, np.nan) if self.broken else traj.states
        return replace(traj, states=states, success=False, status="constraint violation (forced)")


def test_a_failed_first_plan_flies_the_next_stage_of_the_relaxation_ladder(offline_scenario):
    """A plan is always flown: the problem as posed fails, u_f free (stage 2) is flown."""
    sim = Simulation(offline_scenario, RunConfig(), planner=FailingPlanner(lambda call, problem: call == 1))
    first = sim.plans.records[0]
    assert first.flown and first.relaxation == "final speed" and "forced" not in first.status


def test_physics_divergence_ends_the_run_and_the_recording_stays_valid(tmp_path, offline_scenario):
    """The naive explicit added mass blows up: the run reports it, the .rrd still verifies."""
    cfg = RunConfig(noise=EstimatorNoise.none())
    result, log = run(offline_scenario, cfg, world=build_world(offline_scenario, cfg, naive_added_mass=True))
    assert result.ended == "diverged" and "diverged" in result.message and not result.docked
    assert result.t_final_s < 5.0
    path = write_recording(tmp_path / "div.rrd", offline_scenario, result, log)
    proc = subprocess.run(
        [str(Path(sys.executable).parent / "rerun"), "rrd", "verify", str(path)], capture_output=True, text=True, env=dict(os.environ, CI="true")
    )
    assert proc.returncode == 0, proc.stderr


def test_cli_run_exit_codes_and_json(tmp_path, capsys):
    import json

    out = tmp_path / "res.json"
    rrd = tmp_path / "r.rrd"
    assert main(["run", "offline", "--rrd", str(rrd), "--json", str(out)]) == 0
    data = json.loads(out.read_text(), parse_constant=lambda c: pytest.fail(f"non-standard JSON constant {c}"))
    assert data["min_clearance_m"] is None  # no no-fly zones
    for key in ("docked", "drho_m", "dpsi_deg", "t_final_s", "min_clearance_m", "max_abs_thrust", "replans", "plan_cpu_time_s", "rrd"):
        assert key in data
    assert data["docked"] is True and data["rrd"] == str(rrd) and rrd.is_file()
    assert "docked (Eq. 67)" in capsys.readouterr().out
    assert main(["run", "offline", "--method", "magic", "--no-record"]) == 2
    assert main(["run", "offline", "--uncertainty", "added_mass=abc", "--no-record"]) == 2
    assert main(["replay", str(tmp_path / "missing.rrd")]) == 2


def test_collision_with_a_no_fly_zone_ends_the_run(offline_scenario):
    """A zone the plan does not know of (as if uncharted) sits on the path: the run stops there."""
    mid = tuple(0.5 * (np.array(offline_scenario.problem.x0[:3]) + np.array(offline_scenario.problem.xf[:3])))
    uncharted = replace(offline_scenario, problem=replace(offline_scenario.problem, obstacles=(Obstacle(mid, 2.0),)))
    cfg = RunConfig(noise=EstimatorNoise.none())
    result, _ = run(offline_scenario, cfg, world=build_world(uncharted, cfg))
    assert result.ended == "collision" and "no-fly zone" in result.message
    assert 20.0 < result.t_final_s < 100.0 and not result.docked


def test_replay_without_a_display_says_how(tmp_path, monkeypatch, capsys, exact_run, offline_scenario):
    path = write_recording(tmp_path / "r.rrd", offline_scenario, *exact_run)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setenv("PATH", str(Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", ""))
    assert main(["replay", str(path)]) == 1
    err = capsys.readouterr().err
    assert "no display" in err and f"rerun {path}" in err


@pytest.fixture(scope="module")
def online_run():
    return run(load_scenario("online"), RunConfig(seed=4))


def test_online_scenario_replans_around_no_fly_zones_and_docks(online_run):
    """Sec. 5.3: USBL fixes every 10 s, re-plans from the current state, six no-fly zones."""
    result, log = online_run
    assert result.docked, result
    assert result.replans >= 6 and len(result.dock_fixes) == 1 + 11  # t = 0, 10, ..., 110 s
    assert result.min_clearance_m > 0.0
    # the fixes sharpen as the range closes (Eq. 68): the last is within a few decimetres
    true = np.array([180.0, 70.0, 11.0])
    errors = [np.linalg.norm(np.array(f[1:]) - true) for f in result.dock_fixes]
    assert errors[-1] < 0.5 and errors[-1] < errors[0]
    assert len(log.plans) == 1 + result.replans


def test_online_recording_shows_the_fixes_and_plans(tmp_path, online_run):
    result, log = online_run
    path = write_recording(tmp_path / "online.rrd", load_scenario("online"), result, log)
    entities = {c.entity_path for c in rerun.chunk.RrdReader(path).store().stream()}
    assert "/world/dock_fixes" in entities and "/world/no_fly_zones" in entities
    assert sum(e.startswith("/world/plans/") for e in entities) == len(log.plans)


def test_a_failed_replan_keeps_the_previous_plan():
    """A failed solve never crashes a run: the plan in force stays, and the result says so
    (every stage of the relaxation ladder blows up at the first re-plan, t = 10 s)."""
    planner = FailingPlanner(lambda call, problem: abs(problem.T - 110.0) < 1e-6, broken=True)
    result, log = run(load_scenario("online"), RunConfig(seed=0), planner=planner)
    assert "previous plan kept" in result.plan_status[1] and "forced" in result.plan_status[1]
    assert result.plans[1]["relaxation"] == "least violation"
    assert result.replans == len(result.dock_fixes) - 2  # every re-plan but the failed one
    assert result.plans[1]["flown"] is False and all(p["flown"] for p in result.plans[2:])
    assert result.ended == "terminal"  # it reached T


def test_runs_are_deterministic_per_seed_and_recordings_unique(tmp_path, offline_scenario, noisy_run):
    a, log_a = noisy_run  # seed 3
    b, _ = run(offline_scenario, RunConfig(seed=3))
    c, _ = run(offline_scenario, RunConfig(seed=6))
    assert a.final_position == b.final_position and a.final_position != c.final_position
    ids = {rerun.chunk.RrdReader(write_recording(tmp_path / f"{i}.rrd", offline_scenario, a, log_a)).recordings()[0].recording_id for i in range(2)}
    assert len(ids) == 2


def _high_frequency_rms(log):
    """RMS of each delivered thrust about its 1 s moving average, mid-run (t in 20-100 s)."""
    m = (log.t > 20) & (log.t < 100)
    d = log.thrust[m]
    k = int(round(1.0 / (log.t[1] - log.t[0])))
    smooth = np.array([np.convolve(d[:, i], np.ones(k) / k, mode="same") for i in range(d.shape[1])]).T
    return np.sqrt(np.mean((d - smooth)[k:-k] ** 2, axis=0))


def test_no_chattering_at_the_thrusters(exact_run, noisy_run):
    """The boundary layer keeps the thrusters smooth: no switching without noise, and with the
    estimator's noise the delivered thrust jitters by well under a tenth of its limit."""
    _, log = exact_run
    assert np.all(_high_frequency_rms(log) < 0.05)
    _, noisy = noisy_run
    assert np.all(_high_frequency_rms(noisy) < 1.0)  # N, against 15-25 N limits
