"""SlidingModeController.command and trim against values computed by hand (in the
comments) for a made-up vehicle whose allocation is invertible on paper: a propeller on
the centreline, a lateral pair and a vertical pair at x = +-1 m, every limit far away."""

import dataclasses
import math

import pytest

from auvdock.control.allocation import FinAllocator, ThrustAllocator
from auvdock.control.smc import ControlModel, Estimate, Setpoint, SlidingModeController, SMCGains

# thrusters: propeller (x), lateral fore/aft (y at x = +1 / -1), vertical fore/aft (z at x = +1 / -1)
POSITIONS = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)]
AXES = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, 1.0)]


def model(fin_travel: float = 0.0, limits=(100.0,) * 5) -> ControlModel:
    fins = FinAllocator([(-1.0, 0.0, 0.1), (-1.0, 0.0, -0.1)], [(0.0, 0.0, 1.0), (0.0, 0.0, 1.0)], lift=2.0, travel=fin_travel)
    return ControlModel(
        m_u=40.0, m_w=60.0, I_r=10.0, Xu=-2.0, Xuu=-3.0, Zw=-4.0, Zww=-5.0, Nr=-1.0, Nrr=-2.0, B_minus_W=1.5, Muw=3.0,
        Yv=-6.0, Yvv=-7.0, Yuv=-8.0, thrusters=ThrustAllocator(POSITIONS, AXES, limits), fins=fins,
    )  # fmt: skip


EST = Estimate(position=(0.0, 0.0, 5.0), euler=(0.02, -0.01, 0.1), nu=(0.5, 0.01, 0.02, 0.03, 0.04, 0.05), v_ground=(0.5, 0.0, 0.02))
SP = Setpoint(wp=(1.0, 0.0, 5.5), chord=0.0, u_ref=0.5, du_ref=0.01, s_error=0.04, cross=0.02, psi_ref=0.08, r_ref=0.03, dr_ref=0.001)

# By hand, with the default gains (K_u 4, phi_u 0.05, k_s 0.25; lam_psi 3, K_psi 6, phi_psi 0.05;
# K_w 8, phi_w 0.04; K_y 6, lam_y 0.5, phi_y 0.03; k_theta 40, k_q 15; k_phi 2, k_p 0.5; k_los 0.1):
U_D = 0.51  # 0.5 + 0.25 * 0.04
TU = 2.95  # 40 * 0.01 - (-2 - 3 * 0.5) * 0.5 - 4 * sat((0.5 - 0.51) / 0.05 = -0.2) = 0.4 + 1.75 + 0.8
PSI_D = 0.08  # the WP dead ahead on the chord: no line-of-sight correction
TR = -6.535  # s_r = 0.02 + 3 * 0.02 = 0.08 (saturated): 10 * (0.001 - 3 * 0.02) - (-1 - 2 * 0.05) * 0.05 - 6
W_D = 0.25  # V_h (z_wp - z) / d_h = 0.5 * 0.5 / 1
TW = 9.582  # 1.5 - (-4 - 5 * 0.02) * 0.02 - 8 * sat((0.02 - 0.25) / 0.04, saturated at -1) = 1.5 + 0.082 + 8
TY = -4.0  # -6 * sat((0.01 + 0.5 * 0.02) / 0.03 = 2/3)
M_CMD = -0.23  # -3 * 0.5 * 0.02 - 40 * (-0.01) - 15 * 0.04 = -0.03 + 0.4 - 0.6
K_CMD = -0.055  # -2 * 0.02 - 0.5 * 0.03


def by_hand(Tu, Ty, Tw, M, N):
    """Propeller Tu; lateral pair f1 + f2 = Ty, (f1 - f2) x 1 m = N; vertical pair
    f3 + f4 = Tw, -(f3 - f4) x 1 m = M."""
    return [Tu, (Ty + N) / 2, (Ty - N) / 2, (Tw - M) / 2, (Tw + M) / 2]


def test_command_is_the_hand_computed_one():
    thrust, fins, info = SlidingModeController(model()).command(EST, SP)
    assert info["u_d"] == pytest.approx(U_D, abs=1e-12) and info["psi_d"] == pytest.approx(PSI_D, abs=1e-12)
    assert info["w_d"] == pytest.approx(W_D, abs=1e-12)
    assert info["tau"] == pytest.approx((TU, TW, TR, M_CMD), abs=1e-12)
    assert thrust == pytest.approx(by_hand(TU, TY, TW, M_CMD, TR), abs=1e-12)  # no fin travel: the thrusters take the pitch moment
    assert fins == [0.0, 0.0]


def test_the_fins_take_the_pitch_moment_they_can():
    """Two stern planes at x = -1 m, lift 2 per u^2 rad along z: pitch moment 2 u^2 (d1 + d2)
    (arm 1 m). With 0.3 rad of travel the fins may use half (0.15 rad): at u^2 = 0.25 equal
    deflections give at most 2 x 0.25 x 2 x 0.15 = 0.15 N m, so of -0.23 N m the fins take
    -0.15 and the thrusters the other -0.08."""
    thrust, fins, info = SlidingModeController(model(fin_travel=0.3)).command(EST, SP)
    assert fins == pytest.approx([-0.15, -0.15], abs=1e-12)
    assert thrust == pytest.approx(by_hand(TU, TY, TW, M_CMD + 0.15, TR), abs=1e-12)
    assert info["tau"][3] == pytest.approx(M_CMD, abs=1e-12)  # the commanded moment, before the split


def test_the_line_of_sight_and_the_speed_correction_are_bounded():
    gains = SMCGains()
    far_behind = dataclasses.replace(SP, s_error=10.0, wp=(0.0, 1.0, 5.0))  # 10 m behind the plan, the WP abeam (east, starboard)
    _, _, info = SlidingModeController(model(), gains).command(EST, far_behind)
    assert info["u_d"] == pytest.approx(0.5 + gains.du_max, abs=1e-12)  # k_s * 10 m clipped at du_max
    # the sight line is 90 deg off the chord: k_los * pi/2 = 0.157 rad, within los_max (45 deg)
    assert info["psi_d"] == pytest.approx(0.08 + gains.k_los * math.pi / 2, abs=1e-12)
    assert info["w_d"] == 0.0  # the WP at the vehicle's depth


def test_a_ground_velocity_the_plan_does_not_give_is_taken_by_surge_and_sway():
    """extra_velocity e = (0.1, -0.05) m/s (north, east) at heading 0.1 rad: the surge reference
    takes e . x_b, the sway loop is taken about v_d = e . y_b with the drag and lift that hold
    v_d fed forward; the heading is left alone."""
    c, s = math.cos(0.1), math.sin(0.1)
    u_c = 0.1 * c - 0.05 * s  # e . x_b, x_b = (cos psi, sin psi)
    v_d = -0.05 * c - 0.1 * s  # e . y_b, y_b = (-sin psi, cos psi): -0.1047
    ff = -(-6.0 - 7.0 * abs(v_d) - 8.0 * 0.5) * v_d  # -(Yv + Yvv |v_d| + Yuv u) v_d = -1.124 N
    fb = -6.0 * max(-1.0, min(1.0, (0.01 - v_d + 0.5 * 0.02) / 0.03))  # saturated: -6 N
    thrust, _, info = SlidingModeController(model()).command(EST, dataclasses.replace(SP, extra_velocity=(0.1, -0.05)))
    assert info["u_d"] == pytest.approx(U_D + u_c, abs=1e-12) and info["v_d"] == pytest.approx(v_d, abs=1e-12)
    assert info["psi_d"] == pytest.approx(PSI_D, abs=1e-12)
    TU_e = 40 * 0.01 - (-2 - 3 * 0.5) * 0.5 + 4.0  # sat((0.5 - (0.51 + 0.0945)) / 0.05 = -2.09) = -1: 6.15 N
    assert thrust == pytest.approx(by_hand(TU_e, fb + ff, TW, M_CMD, TR), abs=1e-12)


def test_the_sway_feed_forward_yields_to_the_yaw_moment():
    """Lateral thrusters of 4 N: f1 = (Ty + N) / 2, f2 = (Ty - N) / 2 (arm 1 m) with the yaw
    moment N = -6.535 N m leave |Ty| <= 2 x 4 - |N| = 1.465 N. 0.2 m/s asked along the body y
    axis (v_d = 0.2, the cross-track error 0.38 m putting the sway loop's sliding variable at
    0): its feed-forward -(-6 - 7 x 0.2 - 8 x 0.5) x 0.2 = 2.28 N is cut to 1.465 N and the
    yaw moment is the one asked for."""
    weak = model(limits=(100.0, 4.0, 4.0, 100.0, 100.0))
    across = (-0.2 * math.sin(0.1), 0.2 * math.cos(0.1))  # 0.2 m/s along the body y axis: u_d unchanged
    sp = dataclasses.replace(SP, extra_velocity=across, cross=(0.2 - 0.01) / 0.5)
    thrust, _, info = SlidingModeController(weak).command(EST, sp)
    assert info["v_d"] == pytest.approx(0.2, abs=1e-12) and info["u_d"] == pytest.approx(U_D, abs=1e-12)
    assert thrust == pytest.approx(by_hand(TU, 2 * 4.0 + TR, TW, M_CMD, TR), abs=1e-9)
    assert max(abs(f) for f in thrust[1:3]) == pytest.approx(4.0, abs=1e-9)


def test_trim_holds_level_flight():
    """Surge thrust Tu and the net buoyancy 1.5 N shared by the vertical pair, no moment."""
    assert SlidingModeController(model()).trim(3.0) == pytest.approx([3.0, 0.0, 0.0, 0.75, 0.75], abs=1e-12)
