"""The terminal phase after T (sim/terminal.py) in whole runs of the short scenario: the
plan aimed off the DS axis (as a stale DS estimate would), the homing law on the nose
camera (sim/homing.py) takes the vehicle in, the outcome and contacts reach the result,
the printed table and the recording."""

import dataclasses
import math

import numpy as np
import pytest
import rerun

from auvdock.recording import write_recording
from auvdock.run_command import run_report
from auvdock.scenarios import load_scenario
from auvdock.sim.homing import HomingModel, HomingSensor
from auvdock.sim.simulation import RunConfig, run

SHORT = load_scenario(__import__("pathlib").Path(__file__).resolve().parents[1] / "data" / "short.toml")


def aimed_off(offset: float):
    """The short scenario with the plan's DS `offset` m to the side of the true one (the dock)."""
    p = SHORT.problem
    psi = p.xf[3]
    xf = (p.xf[0] - offset * math.sin(psi), p.xf[1] + offset * math.cos(psi), *p.xf[2:])
    return dataclasses.replace(SHORT, problem=dataclasses.replace(p, xf=xf))


@pytest.fixture(scope="module")
def off_axis_run():
    return run(aimed_off(0.25), RunConfig(seed=1))


def test_a_plan_aimed_0_25_m_off_the_axis_meets_the_cone_and_is_captured(off_axis_run):
    result, _ = off_axis_run
    assert result.ended == "terminal" and result.outcome == "captured" and result.captured
    assert result.dock_contacts >= 1 and result.first_contact_t_s >= SHORT.problem.T - 1.0
    assert 0 < result.capture_time_s < SHORT.terminal.timeout
    assert result.latch_speed_m_s <= SHORT.terminal.capture.speed_max
    assert result.peak_contact_force_N < SHORT.terminal.capture.force_max
    assert result.max_penetration_m < 0.01
    assert result.homing_frames >= 1
    assert result.t_final_s == pytest.approx(SHORT.problem.T + result.capture_time_s, abs=0.02)


def test_without_the_terminal_phase_the_run_ends_at_T_with_the_same_eq67(off_axis_run):
    result, _ = off_axis_run
    at_T, _ = run(aimed_off(0.25), RunConfig(seed=1, terminal=False))
    assert at_T.ended == "arrival time" and at_T.outcome is None and not at_T.captured
    assert at_T.t_final_s == pytest.approx(SHORT.problem.T)
    assert (at_T.drho_m, at_T.dpsi_deg, at_T.docked) == (result.drho_m, result.dpsi_deg, result.docked)


def test_a_plan_aimed_beside_the_funnel_is_not_captured():
    result, _ = run(aimed_off(1.2), RunConfig(seed=1))
    assert result.ended == "terminal" and result.outcome in ("missed", "bounced", "timeout") and not result.captured


def test_a_vehicle_beyond_the_terminal_phases_reach_at_T_is_missed_without_homing():
    """The plan aimed 15 m beside the DS: at T the nose is farther from the funnel's mouth
    than approach_speed x timeout; the phase judges it missed at T and never homes (the
    homing law knows no no-fly zone)."""
    result, _ = run(aimed_off(15.0), RunConfig(seed=1))
    cg_off = np.linalg.norm(np.asarray(result.position_at_T) - np.asarray(SHORT.dock.position))  # the DS frame's origin: the mouth
    assert cg_off > SHORT.terminal.approach_speed * SHORT.terminal.timeout + 2.0  # the nose is within 2 m of the CG
    assert result.ended == "terminal" and result.outcome == "missed" and "reach" in result.message
    assert result.t_final_s == pytest.approx(SHORT.problem.T, abs=0.02) and result.homing_frames == 0


def test_the_table_and_the_recording_show_the_capture_and_the_contacts(tmp_path, off_axis_run):
    result, log = off_axis_run
    table = run_report(result)
    assert "captured            yes" in table and f"dock contacts       {result.dock_contacts}," in table
    assert len(log.contacts) >= result.dock_contacts
    path = write_recording(tmp_path / "run.rrd", SHORT, result, log)
    chunks = list(rerun.chunk.RrdReader(path).store().stream())
    entities = {c.entity_path for c in chunks}
    assert {"/world/dock_contacts/points", "/world/dock_contacts/forces"} <= entities


def test_homing_camera_field_of_view_range_and_noise():
    """The light straight ahead at 5 m: the mean and spread of 2000 fixes against the
    configured sigmas; behind the camera, beyond the range, or between frames: none."""
    model = HomingModel()
    light = np.array([5.0, 0.0, 0.0])
    sensor = HomingSensor(model, light, np.zeros(3), np.random.default_rng(3), dt_c=1.0 / model.rate_hz)
    fixes = np.array([sensor.measure(0, np.zeros(3), np.eye(3)) for _ in range(2000)])
    assert np.allclose(fixes.mean(axis=0), light, atol=0.01)
    assert np.std(fixes[:, 1]) == pytest.approx(5.0 * model.bearing_sigma, rel=0.1)
    assert np.std(fixes[:, 0]) == pytest.approx(5.0 * model.range_sigma, rel=0.1)
    turned = np.array([[math.cos(2.0), -math.sin(2.0), 0.0], [math.sin(2.0), math.cos(2.0), 0.0], [0.0, 0.0, 1.0]])
    assert sensor.measure(0, np.zeros(3), turned) is None  # 115 deg off the camera axis
    assert sensor.measure(0, np.array([-model.range_m, 0.0, 0.0]), np.eye(3)) is None
    slow = HomingSensor(model, light, np.zeros(3), np.random.default_rng(3), dt_c=0.02)
    assert slow.every == 5 and slow.measure(1, np.zeros(3), np.eye(3)) is None
