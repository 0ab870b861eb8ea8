"""ActivePlan.setpoint (sim/active_plan.py) on a plan known by hand: 60 m due north at
0.5 m/s in 120 s at 5 m depth, its drag balanced by the surge force (no acceleration), its
heading column a ramp (so that where along the plan the heading is read shows). The
vehicle's estimate is placed by hand: on the plan, behind it and to one side, past its end."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvdock.control.smc import Estimate
from auvdock.guidance.problem import Limits, Problem, ReducedModel
from auvdock.guidance.trajectory import Trajectory
from auvdock.sim.active_plan import ActivePlan

DT = 0.02
K = 6000  # 120 s
U = 0.5
MODEL = ReducedModel(m=30.5, Iz=3.45, Xu=-1.0, Xuu=-3.0, Zw=-5.0, Zww=-100.0, Nr=-2.0, Nrr=-3.0)
PROBLEM = Problem(
    x0=(0.0, 0.0, 5.0, 0.0, U, 0.0, 0.0), xf=(60.0, 0.0, 5.0, 0.0, U, 0.0, 0.0), T=120.0, model=MODEL,
    limits=Limits(Tu_max=20.0, Tw_max=20.0, Tr_max=20.0, r_max=math.radians(15.0), z_max=math.inf, dT_max=0.5),
)  # fmt: skip
PSI_RATE = 0.001  # rad per metre along the plan: the heading column's ramp


def straight_plan() -> Trajectory:
    t = np.linspace(0.0, 120.0, 13)
    x = U * t
    states = np.zeros((13, 7))
    states[:, 0], states[:, 2], states[:, 3], states[:, 4], states[:, 6] = x, 5.0, PSI_RATE * x, U, PSI_RATE * U
    controls = np.zeros((13, 3))
    controls[:, 0] = -(MODEL.Xu + MODEL.Xuu * U) * U  # the drag balanced: du = 0
    return Trajectory("hand", t, states, controls, J=0.0, cpu_time_s=0.0)


def estimate(x: float, y: float = 0.0, psi: float = 0.0) -> Estimate:
    return Estimate(position=(x, y, 5.0), euler=(0.0, 0.0, psi), nu=(U, 0.0, 0.0, 0.0, 0.0, 0.0), v_ground=(U, 0.0, 0.0))


def flown_to(plan: ActivePlan, k_end: int, behind: float = 0.0):
    """Setpoints at every step up to k_end with the vehicle on the plan (`behind` metres short of it)."""
    for k in range(0, k_end + 1, 25):
        plan.setpoint(k, estimate(max(U * k * DT - behind, 0.0)))


@pytest.fixture()
def plan():
    return ActivePlan(straight_plan(), 0, K, PROBLEM, extension=6.0, lookahead=1.0)


def test_on_the_plan(plan):
    k = 1000  # t = 20 s: the plan is at x = 10 m
    flown_to(plan, k - 25)
    sp, where = plan.setpoint(k, estimate(10.0, psi=PSI_RATE * 10.0))
    assert where == pytest.approx((10.0, 0.0, 5.0), abs=1e-9)
    assert sp.wp == pytest.approx((11.0, 0.0, 5.0), abs=1e-6)  # the WP 1 m ahead on the path
    assert sp.chord == pytest.approx(0.0, abs=1e-9) and sp.cross == pytest.approx(0.0, abs=1e-9)
    assert sp.s_error == pytest.approx(0.0, abs=1e-6) and plan.offset == pytest.approx(0.0, abs=1e-9)
    assert sp.u_ref == pytest.approx(U) and sp.du_ref == pytest.approx(0.0, abs=1e-9)
    assert sp.psi_ref == pytest.approx(PSI_RATE * 10.0, abs=1e-9) and sp.r_ref == pytest.approx(PSI_RATE * U, abs=1e-9)


def test_behind_and_to_starboard(plan):
    """2 m behind the plan and 0.3 m east of the path, heading north: the along-track error
    is +2 m, the cross-track error +0.3 m (body y is east), the WP where the 1 m sphere
    about the vehicle meets the path ahead, and the heading read at the vehicle's place."""
    k = 1000
    flown_to(plan, k - 25, behind=2.0)
    sp, where = plan.setpoint(k, estimate(8.0, 0.3))
    assert where == pytest.approx((10.0, 0.0, 5.0), abs=1e-9)  # the plan's own position at step k
    assert sp.s_error == pytest.approx(2.0, abs=1e-6)
    assert sp.cross == pytest.approx(0.3, abs=1e-9) and plan.offset == pytest.approx(0.3, abs=1e-9)
    assert sp.wp == pytest.approx((8.0 + math.sqrt(1.0 - 0.3**2), 0.0, 5.0), abs=1e-6)
    assert sp.psi_ref == pytest.approx(PSI_RATE * 8.0, abs=1e-9)  # at x = 8 m, not at the plan's 10 m
    assert sp.u_ref == pytest.approx(U)  # the speed at time k (the timing error is the controller's to correct)


def test_the_cross_track_error_is_along_the_body_y_axis(plan):
    """Heading 30 deg east of north, 0.3 m east of the path: the cross-track error is that
    offset along the body y axis, east offset x cos(psi) - north offset x sin(psi)."""
    flown_to(plan, 975)
    psi = math.radians(30.0)
    sp, _ = plan.setpoint(1000, estimate(10.0, 0.3, psi))
    assert sp.cross == pytest.approx(0.3 * math.cos(psi), abs=1e-9)


def test_past_the_end_no_turn_is_commanded(plan):
    flown_to(plan, K)
    sp, where = plan.setpoint(K + 50, estimate(61.5, psi=PSI_RATE * 60.0))  # on the extension past the DS
    assert where == pytest.approx((60.0, 0.0, 5.0), abs=1e-9)  # the plan's end
    assert sp.r_ref == 0.0 and sp.dr_ref == 0.0
    assert sp.psi_ref == pytest.approx(PSI_RATE * 60.0, abs=1e-9) and sp.wp[0] == pytest.approx(62.5, abs=1e-6)


def test_a_correction_and_a_changed_current_ask_for_ground_velocity(plan):
    """The end moved 1 m east from t = 60 s: the reference moves by delta b(s), b = 3 s^2 - 2 s^3
    over the final 60 s, so at s = 0.5 it asks for delta b' = 1 m x 6 s (1 - s) / 60 s = 0.025
    m/s east more than the plan's speeds give; a current seen 0.05 m/s further north than the
    plan's own asks for 0.05 m/s less north (control/smc.py turns both into speeds)."""
    flown_to(plan, 3000)
    corrected = plan.retarget(plan.corrected(plan.end + np.array([0.0, 1.0, 0.0]), 3000))
    flown_to(corrected, 4475)
    cx, cy = PROBLEM.current
    sp, _ = corrected.setpoint(4500, estimate(45.0))
    assert sp.extra_velocity == pytest.approx((0.0, 0.025), abs=1e-6)
    sp, _ = corrected.setpoint(4500, estimate(45.0), seen=(cx + 0.05, cy))
    assert sp.extra_velocity == pytest.approx((-0.05, 0.025), abs=1e-6)
    sp, _ = plan.setpoint(4500, estimate(45.0), seen=(cx, cy))  # uncorrected, in its own current: none
    assert sp.extra_velocity == (0.0, 0.0)


def test_predicted_conflict_is_where_the_offset_vehicle_first_meets_a_zone():
    """The tracking guard's prediction (sim/plan_manager.py): the vehicle keeps its present
    offset from the path. On the straight plan (x = 0.01 m per node) with the vehicle at
    x = 10 m, offset dy to the side of a zone of radius 1 m centred 3 m off the path at
    x = 30 m, a clearance of 0.5 m is first lost where (x - 30)^2 + (3 - dy)^2 = 1.5^2."""
    from auvdock.guidance.problem import Obstacle

    zone = (Obstacle((30.0, 3.0, 5.0), 1.0),)
    for dy, hit in ((0.0, False), (1.2, False), (1.8, True), (2.5, True), (-1.8, False)):
        plan = ActivePlan(straight_plan(), 0, K, PROBLEM, 6.0, 1.0)
        plan.setpoint(1000, estimate(10.0, dy))
        ahead = plan.predicted_conflict(zone, 0.5, 3000)
        if not hit:
            assert ahead is None, dy
            continue
        first = 30.0 - math.sqrt(1.5**2 - (3.0 - dy) ** 2) - 10.0  # m ahead of the vehicle
        assert ahead is not None and 0.0 <= ahead * 0.01 - first < 0.1 + 1e-9, (dy, ahead, first)
    plan.setpoint(1000, estimate(10.0, 2.5))
    assert plan.predicted_conflict(zone, 0.5, 1000) is None  # beyond the horizon (18.6 m ahead > 10 m)
