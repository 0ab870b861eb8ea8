"""Actuator faults without MuJoCo: the allocation over the actuators left against closed
forms on a REMUS-like layout, the reduced plan limits, the stuck fin's moments fed
forward, and the fault specification's checks."""

import math

import numpy as np
import pytest

from auvdock.control.allocation import DEGRADED_ROW_WEIGHTS, FinAllocator, ThrustAllocator
from auvdock.guidance.problem import Limits
from auvdock.sim.faults import Fault, FaultError, FaultSchedule, check_fault, parse_fault, reduced_limits

X_T = 0.4  # m, the tunnel thrusters' lever arm fore and aft of the CG
NAMES = ["prop", "lat_fore", "lat_aft", "vert_fore", "vert_aft"]
POS = [(-0.6, 0, 0), (X_T, 0, 0), (-X_T, 0, 0), (X_T, 0, 0), (-X_T, 0, 0)]
AXES = [(1, 0, 0), (0, 1, 0), (0, 1, 0), (0, 0, 1), (0, 0, 1)]
LIMITS = [25.0, 15.0, 15.0, 15.0, 15.0]
FINS = ["fin_top", "fin_bottom", "fin_port", "fin_stbd"]
FIN_POS = [(-0.64, 0, -0.1), (-0.64, 0, 0.1), (-0.64, -0.1, 0), (-0.64, 0.1, 0)]
FIN_AXES = [(0, 1, 0), (0, 1, 0), (0, 0, 1), (0, 0, 1)]


def healthy() -> ThrustAllocator:
    return ThrustAllocator(POS, AXES, LIMITS)


def test_a_dead_lateral_thruster_leaves_yaw_to_the_other_by_weighted_least_squares():
    """lat_fore dead: lat_aft alone gives Y = f and N = -X_T f. The weighted least squares
    (weights w_Y, w_N) of a pure yaw request N has f = -w_N X_T N / (w_Y + w_N X_T^2) (by
    hand): 94% of N delivered, with a sway force the cross-track loop sees; the dead
    thruster gets 0 N whatever is asked."""
    alloc = healthy().degraded({1: 0.0})
    w_y, w_n = DEGRADED_ROW_WEIGHTS[1], DEGRADED_ROW_WEIGHTS[4]
    for N in (-3.0, 0.5, 2.0):
        f = alloc.allocate((0.0, 0.0, 0.0, 0.0, N))
        assert f[1] == 0.0
        assert f[2] == pytest.approx(-w_n * X_T * N / (w_y + w_n * X_T**2), rel=1e-12)
    rng = np.random.default_rng(0)
    for _ in range(200):  # saturating requests too: every thruster within its limit, the dead one at 0
        f = alloc.allocate(rng.uniform(-1, 1, 5) * [40.0, 30.0, 30.0, 12.0, 12.0])
        assert f[1] == 0.0 and np.all(np.abs(f) <= np.array(LIMITS) + 1e-12)


def test_a_stuck_thruster_is_fed_forward_and_the_others_cancel_what_they_can():
    """vert_aft stuck at 6 N: its heave force is taken off the vertical request (vert_fore
    gives Z - 6 N when only heave is asked, exactly: the Z row outweighs the M row) and the
    stuck thruster's command stays 6 N."""
    alloc = healthy().degraded({4: 6.0})
    w_z, w_m = DEGRADED_ROW_WEIGHTS[2], DEGRADED_ROW_WEIGHTS[3]
    Z = 2.0
    f = alloc.allocate((0.0, 0.0, Z, 0.0, 0.0))
    assert f[4] == 6.0
    # minimise w_Z (f + 6 - Z)^2 + w_M (-X_T f - X_T (-6))^2 ... by hand: M = -x f for a z-thruster at x
    m_stuck = X_T * 6.0  # M of the aft thruster (-x_aft F)
    expected = (w_z * (Z - 6.0) + w_m * X_T * m_stuck) / (w_z + w_m * X_T**2)
    assert f[3] == pytest.approx(expected, rel=1e-12)


def test_capability_and_reduced_limits_against_the_lever_arms():
    """Healthy, a pure yaw moment uses both lateral thrusters at their limits: 2 x 15 N x
    0.4 m = 12 N m; one dead leaves 15 N x 0.4 m = 6 N m (the weighted least squares
    delivers a share and needs that much more thrust, the two cancel): Tr_max halves. A dead
    vertical halves Tw_max; the propeller untouched, Tu_max stays."""
    h = healthy()
    assert h.capability(4) == pytest.approx(2 * 15.0 * X_T, rel=1e-12)
    assert h.degraded({1: 0.0}).capability(4) == pytest.approx(15.0 * X_T, rel=1e-12)
    limits = Limits(Tu_max=20.0, Tw_max=10.0, Tr_max=20.0, r_max=math.radians(15), z_max=30.0, dT_max=0.5)
    lat = reduced_limits(limits, h, h.degraded({1: 0.0}))
    assert (lat.Tu_max, lat.Tw_max, lat.Tr_max) == pytest.approx((20.0, 10.0, 10.0), rel=1e-9)
    vert = reduced_limits(limits, h, h.degraded({3: 0.0}))
    assert (vert.Tu_max, vert.Tr_max) == pytest.approx((20.0, 20.0), rel=1e-9) and vert.Tw_max == pytest.approx(5.0, rel=0.02)
    assert reduced_limits(limits, h, h.degraded({0: 0.0})).Tu_max == 0.0  # no propeller, no surge


def test_a_stuck_fin_is_cancelled_by_the_fins_left_and_its_force_fed_to_the_thrusters():
    """The top rudder stuck at 5 deg: the other three fins give the requested roll and
    pitch moments plus what cancels the stuck fin's (the total per u^2 equals the request
    exactly), and `held_wrench` is the stuck fin's own force and yaw moment (by hand: a
    side force k delta along y at x = -0.64 m, yaw -0.64 k delta)."""
    k, travel = 4.82, math.radians(20.0)
    fins = FinAllocator(FIN_POS, FIN_AXES, k, travel).degraded({0: math.radians(5.0)})
    u2 = 0.16
    for K, M in ((0.0, 0.0), (0.01, -0.02), (-0.015, 0.01)):
        delta, rest = fins.allocate((K, M), u2)
        assert delta[0] == math.radians(5.0)
        total = u2 * (fins.B @ np.array(delta))
        assert total + np.array(rest) == pytest.approx([K, M], abs=1e-12)
        assert max(abs(d) for d in delta[1:]) <= 0.5 * travel + 1e-12
    hx, hy, hz, hn = fins.held_wrench
    d = math.radians(5.0)
    assert (hx, hy, hz) == pytest.approx((0.0, k * d, 0.0), abs=1e-12) and hn == pytest.approx(-0.64 * k * d, rel=1e-12)


def test_fault_specifications_are_checked():
    thrusters = dict(zip(NAMES, LIMITS, strict=True))
    fin_max = math.radians(20.0)
    check_fault(Fault("lat_fore", "dead", 30.0), thrusters, tuple(FINS), fin_max, 120.0)
    cases = [
        (Fault("lat_middle", "dead", 30.0), "no actuator 'lat_middle'"),
        (Fault("lat_fore", "dead", 130.0), r"\[0, T = 120\]"),
        (Fault("lat_fore", "dead", -1.0), r"\[0, T = 120\]"),
        (Fault("fin_top", "dead", 30.0), "sticks"),
        (Fault("lat_fore", "melted", 30.0), "kind"),
        (Fault("lat_fore", "stuck", 30.0, 16.0), "15 N"),
        (Fault("fin_top", "stuck", 30.0, math.radians(25.0)), "20 deg"),
    ]
    for fault, message in cases:
        with pytest.raises(FaultError, match=message):
            check_fault(fault, thrusters, tuple(FINS), fin_max, 120.0)
    assert parse_fault("lat_fore:dead@30") == Fault("lat_fore", "dead", 30.0)
    assert parse_fault("fin_top:stuck=5@12.5", tuple(FINS)) == Fault("fin_top", "stuck", 12.5, math.radians(5.0))
    for bad in ("lat_fore@30", "lat_fore:dead", "lat_fore:stuck@3", "lat_fore:dead@soon", "lat_fore:stuck=nan@3"):
        with pytest.raises(FaultError):
            parse_fault(bad)


def test_the_schedule_declares_each_fault_once_at_its_time():
    s = FaultSchedule([Fault("vert_aft", "dead", 30.0), Fault("lat_fore", "dead", 10.0)])
    assert s.due(9.98) == []
    assert [f.actuator for f in s.due(10.0)] == ["lat_fore"]
    assert s.due(10.02) == [] and [f.actuator for f in s.due(30.0)] == ["vert_aft"]
    assert [(t, f.actuator) for t, f in s.declared] == [(10.0, "lat_fore"), (30.0, "vert_aft")]


def test_a_lost_lateral_thruster_hands_the_cross_track_to_the_heading():
    """Sway lost (a lateral thruster dead: the pair's common mode halves): the line-of-sight
    correction's weight goes from k_los = 0.1 to 0.5 (control/smc.py): the heading asked
    for is the plan's plus half the angle to the traveling WP (here 1 m ahead and 0.2 m to
    the side: atan(0.2) = 11.3 deg, so 5.65 deg, not 1.13). A vertical thruster lost
    leaves it."""
    from auvdock.control.smc import LOS_GAIN_WITHOUT_SWAY, ControlModel, Estimate, Setpoint, SlidingModeController

    fins = FinAllocator(FIN_POS, FIN_AXES, 4.82, math.radians(20.0))
    model = ControlModel(30.0, 66.0, 10.0, -1.0, -3.0, -5.0, -30.0, -2.0, -1.0, 0.0, 24.0, -20.0, -30.0, 5.0, healthy(), fins)
    est = Estimate((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.4, 0.0, 0.0, 0.0, 0.0, 0.0), (0.4, 0.0, 0.0))
    sp = Setpoint((1.0, 0.2, 5.0), 0.0, 0.4, 0.0, 0.0, 0.2, 0.0, 0.0, 0.0)

    def psi_d(declared: dict) -> float:
        c = SlidingModeController(model)
        if declared:
            c.declare(declared, {})
        return c.command(est, sp)[2]["psi_d"]

    assert psi_d({}) == pytest.approx(0.1 * math.atan(0.2), rel=1e-12)
    assert LOS_GAIN_WITHOUT_SWAY == 0.5 and psi_d({2: 0.0}) == pytest.approx(0.5 * math.atan(0.2), rel=1e-12)
    assert psi_d({4: 0.0}) == pytest.approx(0.1 * math.atan(0.2), rel=1e-12)
