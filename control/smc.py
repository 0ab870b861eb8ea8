"""Sliding-mode control of surge speed, depth and heading with a boundary layer, pitch and
roll hold, and the allocation of the wrench to the vehicle's thrusters and fins (paper
Sec. 2.1, Fig. 3; the SMC details of its ref. [28] are not given, so this is our design).

Per axis, sliding variable sigma and control = model feed-forward - K sat(sigma / phi):
- surge:  sigma_u = u - u_d, with u_d = u_ref(t) + e . x_b + k_s (s_ref(t) - s): the
  reference speed, the ground velocity it does not give (below) and a correction of the
  along-track timing error, so the vehicle is where the plan says at each time and
  arrives at T;
- heave:  sigma_w = w - w_d, with w_d the vertical line-of-sight rate to the traveling WP
  (V_h (z_wp - z) / d_h) plus the buoyancy offset in the feed-forward;
- yaw:    sigma_r = (r - r_d) + lambda e_psi, with psi_d the plan's heading at the
  vehicle's place along the path (it already holds the crab angle the current needs)
  plus the line-of-sight correction: the angle between the sight line to the WP and
  the path's own chord to it (zero on the path, -atan(e_y / R) off it), weighted;
- sway:   sigma_y = (v - v_d) + lambda_y e_y, e_y the cross-track error along the body's y axis:
  at docking speed the lateral thruster pair corrects the cross-track error directly,
  so the heading need not leave the plan's to do it (the heading at T is judged too).
Ground velocity the plan's speeds do not give (`Setpoint.extra_velocity`, e, world
north-east). A plan's speeds and headings are those that give its ground path in the
current it was posed with, c_p (guidance model, Eqs. 1-2: ground velocity R(psi) [u, 0] +
c_p). Two things ask the vehicle for another ground velocity than that: the current the
guidance sees now, c (sim/current_estimator.py; never the truth unless the scenario says
it is known), when it differs from c_p, which asks for c_p - c; and the terminal
correction (sim/active_plan.py), whose blended end moves the reference by delta b(t) and
so asks for delta b'(t) more. So e = delta b'(t) - (c - c_p), and the same ground path
needs the velocity through the water to change by R(psi)^T e: surge by e . x_b and a sway
of e . y_b (x_b, y_b the body axes, horizontal). Without that feed-forward the loops take
e up only through their errors: the timing loop settles with the vehicle (e . x_b) / k_s
behind the plan (0.4 m for 0.1 m/s at k_s = 0.25 1/s), and the sway loop, whose switching
gain K_y (6 N) is below the sway drag at 0.1 m/s (8 N at u = 0, 10 N at 0.8 m/s), drifts
off the path. In online-gusty's final 10 s, where no re-plan is made, gusts of 0.1 m/s left
the vehicle 0.4-0.6 m behind and up to 0.8 m beside the path at T (seeds 27, 127, 145;
Eq. 67 allows 0.6 m). So the surge reference takes e . x_b, and the sway loop's sliding
variable is taken about v_d = e . y_b (at most `v_max`), with the drag and lift that hold it
fed forward, -(Y_v + Y_vv |v_d| + Y_uv u) v_d, but only within what the thrusters have
left once the other rows are served (`ThrustAllocator.room`): the lateral pair also turns
the vehicle (11 N m at most, both at 15 N), and the final turn onto the DS heading needs
nearly all of it; given sway first, the heading lagged the plan's by 30-40 deg at T (seeds
87, 145). The heading is left the plan's: Eq. (67) judges it against the DS heading, so the
change is taken by the speeds, not by crabbing. e is zero (and the law the paper's) for a
plan flown uncorrected in the current it was posed with.
With a vertical thruster lost (a fault declared, `declare`), the vehicle changes depth by
pitching instead: the pitch reference is -asin(w_d / u), at most DEPTH_PITCH_MAX.
Pitch is held level with the pitch moment of w (Munk moment and lift, M_uw u w) fed
forward: the stern planes take what half their travel gives at the current speed (their
lift grows with u^2, little at 0.3-0.5 m/s) and the thrusters the rest. Roll is held by
the differential fins (the hull's righting moment does most of it). The thrusters take
the surge, sway and heave forces and the pitch and yaw moments together, by an
allocation derived from their positions and axes (control/allocation.py); on REMUS the
propeller takes surge, the vertical pair heave and pitch, the lateral pair sway and yaw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .allocation import FinAllocator, ThrustAllocator, fin_angles, room_within, thrusts_within
from .jit import compiled, hypot, square
from .signals import (
    SETPOINT_SIZE,
    SP_CHORD,
    SP_CROSS,
    SP_DR_REF,
    SP_DU_REF,
    SP_EE,
    SP_EN,
    SP_PSI_REF,
    SP_R_REF,
    SP_S_ERROR,
    SP_U_REF,
    SP_WP,
    Estimate,
    Setpoint,
)

__all__ = ["SETPOINT_SIZE", "ControlModel", "Estimate", "SMCGains", "Setpoint", "SlidingModeController", "control_law"]

# With a lateral thruster lost the pair has no common mode left to hold the cross-track
# (sway), so the line of sight to the traveling WP takes it over, through the heading, as
# on a torpedo without tunnel thrusters: its weight goes from k_los (0.1) to this (tuned
# among 0.1, 0.3, 0.5, 1 and 2 on the offline scenario with lat_aft dead at 30 s, seeds
# 0-5, and lat_fore dead, seeds 0 and 11: 1 and 2 turn a lone stern thruster's runs
# past Eq. 67's 9 deg, 0.1 leaves a lone bow thruster's 0.3 m off the axis).
LOS_GAIN_WITHOUT_SWAY = 0.5
DEPTH_PITCH_MAX = math.radians(15.0)  # with a vertical thruster lost, depth is changed by pitching up to this


TWO_PI = 2.0 * math.pi  # angles wrapped to [-pi, pi): (a + pi) % TWO_PI - pi


@dataclass(frozen=True, slots=True)
class ControlModel:
    """The controller's nominal knowledge of the vehicle (inertias include added mass)."""

    m_u: float
    m_w: float
    I_r: float
    Xu: float
    Xuu: float
    Zw: float
    Zww: float
    Nr: float
    Nrr: float
    B_minus_W: float
    Muw: float  # pitch moment per u w (Munk, body and fin lift together; destabilising > 0)
    Yv: float  # sway drag, linear and quadratic, and the sway force per u v (body and fin lift)
    Yvv: float
    Yuv: float
    thrusters: ThrustAllocator  # rows X, Y, Z, M, N
    fins: FinAllocator  # rows K, M, per u^2

    @staticmethod
    def from_vehicle(P) -> ControlModel:
        """From a vehicle's parameters (sim.vehicle.VehicleParams, read here by its fields:
        mass properties, coefficients, actuator limits, the geometry from its MJCF): the
        surge, heave and yaw inertias with added mass, the drag terms, the pitch moment per
        u w, and the allocation from the thrusters' and fins' positions and axes. Which
        parameters the controller is given (the nominal table, not the simulated vehicle's
        scaled one) is the caller's choice."""
        c = P.coef
        g = P.geometry
        if g is None:
            raise ValueError("the vehicle's geometry is read from its MJCF (VehicleParams.with_geometry)")
        k_fin = 0.5 * c["Yuudr"]
        # the fins' pitch moment per u w: lift -k u w n_z along each fin's axis n at its point
        fin_Muw = sum(k_fin * n[2] * (r[0] * n[2] - r[2] * n[0]) for r, n in zip(g.fin_pos, g.fin_axis, strict=True))
        fin_Yuv = -sum(k_fin * n[1] ** 2 for n in g.fin_axis)  # and their sway force per u v: -k u v n_y along n
        return ControlModel(
            m_u=P.m - c["Xudot"],
            m_w=P.m - c["Zwdot"],
            I_r=P.I_cg[2] - c["Nrdot"],
            Xu=c["Xu"],
            Xuu=c["Xuu"],
            Zw=c["Zw"],
            Zww=c["Zww"],
            Nr=c["Nr"],
            Nrr=c["Nrr"],
            B_minus_W=P.B_minus_W,
            Muw=(c["Xudot"] - c["Zwdot"]) + c["Muwl"] + fin_Muw,
            Yv=c["Yv"],
            Yvv=c["Yvv"],
            Yuv=c["Yuvl"] + fin_Yuv,
            thrusters=ThrustAllocator(g.thruster_pos, g.thruster_axis, [t.max for t in P.thrusters]),
            fins=FinAllocator(g.fin_pos, g.fin_axis, k_fin, P.fins.max),
        )


@dataclass(frozen=True, slots=True)
class SMCGains:
    K_u: float = 4.0  # N
    phi_u: float = 0.05  # m/s
    k_s: float = 0.25  # 1/s, along-track timing
    du_max: float = 0.25  # m/s
    K_w: float = 8.0  # N
    phi_w: float = 0.04  # m/s
    w_max: float = 0.4  # m/s
    lam_psi: float = 3.0  # 1/s
    K_psi: float = 6.0  # N m
    phi_psi: float = 0.05  # rad/s
    k_los: float = 0.1  # weight of the line-of-sight heading correction (the sway loop does most)
    lam_y: float = 0.5  # 1/s, cross-track
    K_y: float = 6.0  # N
    phi_y: float = 0.03  # m/s
    los_max: float = math.radians(45.0)  # largest line-of-sight heading correction
    k_theta: float = 40.0  # N m/rad, vertical pair
    k_q: float = 15.0  # N m s/rad
    k_phi: float = 2.0  # N m/rad, fins (as a moment)
    k_p: float = 0.5  # N m s/rad
    lookahead: float = 1.0  # m, radius of the traveling-WP sphere
    v_max: float = 0.25  # m/s, largest sway fed forward (the lateral pair's 30 N hold about this at 0.8 m/s)


class SlidingModeController:
    """One call per control step: estimate + setpoint -> thruster forces (N) and fin angles (rad).

    The law is the compiled kernel `control_law` (control/jit.py: the same numbers bit for bit
    as the Python it replaced), on the model's and gains' numbers packed into `numbers` when
    either is set (`m`, `g`, and `declare`, which replaces the model) and the allocators'
    tables; sim/tick.py's compiled tick calls the same kernel. A saturated allocation's
    redistribution (pseudo-inverses) is the one part left in Python."""

    def __init__(self, model: ControlModel, gains: SMCGains = SMCGains()):
        self._m, self._g = model, gains
        self.pitch_max = 0.0  # sin of the largest pitch taken to change depth (0: pitch held level)
        self.k_los = gains.k_los  # the line-of-sight heading correction's weight (raised when sway is lost)
        self._numbers()

    @property
    def m(self) -> ControlModel:
        return self._m

    @m.setter
    def m(self, model: ControlModel) -> None:
        self._m = model
        self._numbers()

    @property
    def g(self) -> SMCGains:
        return self._g

    @g.setter
    def g(self, gains: SMCGains) -> None:
        self._g = gains
        self._numbers()

    def _numbers(self) -> None:
        """`numbers` (the layout of control_law's `g`), and the output's size."""
        m, g = self._m, self._g
        model = (m.m_u, m.Xu, m.Xuu, m.I_r, m.Nr, m.Nrr, m.B_minus_W, m.Zw, m.Zww, m.Yv, m.Yvv, m.Yuv, -m.Muw)
        speed = (g.v_max, -g.v_max, g.du_max, -g.du_max, g.k_s, g.K_u, g.phi_u, g.los_max, -g.los_max, g.lam_psi, g.K_psi, g.phi_psi)
        depth = (g.w_max, -g.w_max, g.K_w, g.phi_w, -g.K_y, g.lam_y, g.phi_y, g.k_theta, g.k_q, -g.k_phi, g.k_p)
        self.numbers = np.array([*model, *speed, *depth, self.k_los, self.pitch_max, 2.0], dtype=float)
        self.n_thrusters, self.n_fins = len(m.thrusters.limits), m.fins.n
        self.out = np.empty(self.n_thrusters + self.n_fins + len(INFO) + 5)

    def command(self, est: Estimate, sp: Setpoint) -> tuple[list[float], list[float], dict]:
        """(thrusts, fin angles, the law's figures: u_d, psi_d, w_d, v_d, tau = (Tu, Tw, Tr, M))."""
        state = np.array((*est.position, *est.euler, *est.nu, *est.v_ground), dtype=float)
        point = np.array((*sp.wp, sp.chord, sp.u_ref, sp.du_ref, sp.s_error, sp.cross, sp.psi_ref, sp.r_ref, sp.dr_ref, *sp.extra_velocity), dtype=float)
        m, out = self._m, self.out
        within = control_law(self.numbers, m.thrusters.table, m.fins.table, state, point, out)
        nt, nf = self.n_thrusters, self.n_fins
        values = out.tolist()
        thrust = values[:nt] if within else self.redistributed()
        u_d, psi_d, w_d, v_d, Tu, Tw, Tr, M_cmd = values[nt + nf : nt + nf + len(INFO)]
        return thrust, values[nt : nt + nf], {"u_d": u_d, "psi_d": psi_d, "w_d": w_d, "v_d": v_d, "tau": (Tu, Tw, Tr, M_cmd)}

    def redistributed(self) -> list[float]:
        """The thrusts of the wrench control_law left in `out` when a thruster saturated
        (ThrustAllocator's redistribution, in Python)."""
        return self._m.thrusters.allocate(self.out[len(self.out) - 5 :].tolist())

    def declare(self, thrusters: dict[int, float], fins: dict[int, float]) -> None:
        """Actuators that no longer follow commands (a fault declared): thrusters held at a
        force (0 N when dead), fins stuck at an angle, by their index; the allocation
        redistributes over the rest from the next command on."""
        m = self.m
        self.m = replace(  # the setter makes command's numbers anew
            m,
            thrusters=m.thrusters.degraded(thrusters) if thrusters else m.thrusters,
            fins=m.fins.degraded(fins) if fins else m.fins,
        )
        if self.m.thrusters.capability(2) < 0.75 * m.thrusters.capability(2):  # heave lost: dive and climb by pitch
            self.pitch_max = math.sin(DEPTH_PITCH_MAX)
        if self.m.thrusters.capability(1) < 0.75 * m.thrusters.capability(1):  # sway lost: the cross-track by heading
            self.k_los = LOS_GAIN_WITHOUT_SWAY
        self._numbers()

    def trim(self, Tu: float) -> list[float]:
        """Thrusts holding steady level flight: surge thrust Tu, heave against the net
        buoyancy, no moment."""
        return self.m.thrusters.allocate((Tu, 0.0, self.m.B_minus_W, 0.0, 0.0))


# control_law's numbers `g` (SlidingModeController.numbers), by index
M_U, XU, XUU, I_R, NR, NRR, B_MINUS_W, ZW, ZWW, YV, YVV, YUV, NEG_MUW = range(13)
V_MAX, NEG_V_MAX, DU_MAX, NEG_DU_MAX, K_S, K_U, PHI_U, LOS_MAX, NEG_LOS_MAX, LAM_PSI, K_PSI, PHI_PSI = range(13, 25)
W_MAX, NEG_W_MAX, K_W, PHI_W, NEG_K_Y, LAM_Y, PHI_Y, K_THETA, K_Q, NEG_K_PHI, K_P = range(25, 36)
K_LOS, PITCH_MAX, TWO = 36, 37, 38  # TWO: 2.0, the exponent of the squares (control/jit.py's `square`)
INFO = ("u_d", "psi_d", "w_d", "v_d", "Tu", "Tw", "Tr", "M")  # after the thrusts and fin angles in control_law's `out`
N_INFO = len(INFO)


@compiled
def _sat(s: float) -> float:
    """The unit saturation: 1 above 1, -1 below -1."""
    return 1.0 if s > 1.0 else (-1.0 if s < -1.0 else s)


@compiled
def _within(x: float, lo: float, hi: float) -> float:
    """max(lo, min(hi, x)) as builtins make them."""
    x = x if x < hi else hi
    return x if x > lo else lo


@compiled
def control_law(g, thrust_table, fin_table, est, sp, out) -> bool:
    """The module docstring's law for the estimate `est` (15: position, Euler angles, nu,
    ground velocity) and the setpoint `sp` (SP_*): into `out` the thrusts, the fin angles,
    INFO's figures and the wrench (X, Y, Z, M, N) asked of the thrusters; False when a
    thruster of the unsaturated allocation is past its limit (the thrusts then still to
    be redistributed from that wrench: SlidingModeController.redistributed)."""
    x, y, z, phi, theta, psi = est[0], est[1], est[2], est[3], est[4], est[5]
    u, v, w, p, q, r = est[6], est[7], est[8], est[9], est[10], est[11]
    # the velocity through the water a changed current asks for (module docstring)
    en, ee = sp[SP_EN], sp[SP_EE]
    cpsi, spsi = math.cos(psi), math.sin(psi)
    u_c = en * cpsi + ee * spsi
    v_d = _within(ee * cpsi - en * spsi, g[NEG_V_MAX], g[V_MAX])
    # surge: reference speed plus along-track timing correction
    u_d = sp[SP_U_REF] + u_c + _within(g[K_S] * sp[SP_S_ERROR], g[NEG_DU_MAX], g[DU_MAX])
    Tu = g[M_U] * sp[SP_DU_REF] - (g[XU] + g[XUU] * abs(u)) * u - g[K_U] * _sat((u - u_d) / g[PHI_U])
    # heading: the plan's heading plus the line-of-sight correction towards the WP
    dx, dy = sp[SP_WP] - x, sp[SP_WP + 1] - y
    los = (math.atan2(dy, dx) - sp[SP_CHORD] + math.pi) % TWO_PI - math.pi  # wrapped to [-pi, pi)
    psi_d = sp[SP_PSI_REF] + _within(g[K_LOS] * los, g[NEG_LOS_MAX], g[LOS_MAX])
    e_psi = (psi - psi_d + math.pi) % TWO_PI - math.pi
    r_ref = sp[SP_R_REF]
    s_r = (r - r_ref) + g[LAM_PSI] * e_psi
    Tr = g[I_R] * (sp[SP_DR_REF] - g[LAM_PSI] * (r - r_ref)) - (g[NR] + g[NRR] * abs(r)) * r - g[K_PSI] * _sat(s_r / g[PHI_PSI])
    # depth: vertical line of sight to the WP
    d_h = hypot(dx, dy)
    d_h = 0.3 if d_h < 0.3 else d_h
    w_d = _within(hypot(est[12], est[13]) * (sp[SP_WP + 2] - z) / d_h, g[NEG_W_MAX], g[W_MAX])
    Tw = g[B_MINUS_W] - (g[ZW] + g[ZWW] * abs(w)) * w - g[K_W] * _sat((w - w_d) / g[PHI_W])
    # sway: cross-track error with the lateral pair's common mode
    Ty = g[NEG_K_Y] * _sat((v - v_d + g[LAM_Y] * sp[SP_CROSS]) / g[PHI_Y])
    Ty_ff = -(g[YV] + g[YVV] * abs(v_d) + g[YUV] * u) * v_d  # the sway a changed current asks for: the lowest priority
    # pitch and roll hold; the pitch moment of w (Munk and lift) is fed forward
    pitch_max = g[PITCH_MAX]
    theta_d = -math.asin(_within(w_d / (0.2 if u < 0.2 else u), -pitch_max, pitch_max)) if pitch_max != 0.0 else 0.0
    M_cmd = g[NEG_MUW] * u * w - g[K_THETA] * (theta - theta_d) - g[K_Q] * q
    K_cmd = g[NEG_K_PHI] * phi - g[K_P] * p
    info = len(out) - 5 - N_INFO
    out[info], out[info + 1], out[info + 2], out[info + 3] = u_d, psi_d, w_d, v_d
    out[info + 4], out[info + 5], out[info + 6], out[info + 7] = Tu, Tw, Tr, M_cmd
    u2 = square(0.1 if u < 0.1 else u, g[TWO])
    return _allocate(thrust_table, fin_table, Tu, Ty, Tw, Tr, Ty_ff, K_cmd, M_cmd, u2, out)


@compiled
def _allocate(thrust_table, fin_table, Tu, Ty, Tw, Tr, Ty_ff, K_cmd, M_cmd, u2, out) -> bool:
    """The fins take what half their travel gives at u^2 = u2, the thrusters the rest
    (control_law's `out`); the sway feed-forward only within what the thrusters have left
    once every other row is served."""
    nt, nf = int(thrust_table[0]), int(fin_table[0])
    fins, rest = out[nt : nt + nf], np.empty(2)
    fin_angles(fin_table, np.array((K_cmd, M_cmd)), u2, fins, rest)
    wrench = out[len(out) - 5 :]
    if fin_table[2] != 0.0:  # stuck fins: their force and yaw moment fed forward to the thrusters
        hw = 4 + 2 * int(fin_table[1])
        wrench[0], wrench[1], wrench[2] = Tu - u2 * fin_table[hw], Ty - u2 * fin_table[hw + 1], Tw - u2 * fin_table[hw + 2]
        wrench[3], wrench[4] = rest[1], Tr - u2 * fin_table[hw + 3]
    else:
        wrench[0], wrench[1], wrench[2], wrench[3], wrench[4] = Tu, Ty, Tw, rest[1], Tr
    thrust = out[:nt]
    if Ty_ff != 0.0:
        fed = wrench.copy()
        fed[1] = wrench[1] + Ty_ff
        if thrusts_within(thrust_table, fed, thrust):
            return True
        lo, hi = room_within(thrust_table, wrench, 1)
    else:
        lo, hi = 0.0, 0.0
    wrench[1] += _within(Ty_ff, lo, hi)
    return thrusts_within(thrust_table, wrench, thrust)
