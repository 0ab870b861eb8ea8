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

from .allocation import FinAllocator, ThrustAllocator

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


@dataclass(slots=True)
class Estimate:
    """What the controller sees: CG position (3, NED), Euler angles (3), body velocity
    relative to the water (6: u v w p q r) and ground velocity (3, NED), as Python floats
    (scalar math on them is several times faster than on numpy's)."""

    position: tuple[float, ...]
    euler: tuple[float, ...]
    nu: tuple[float, ...]
    v_ground: tuple[float, ...]


@dataclass(slots=True)
class Setpoint:
    """The reference for one control step (from the plan and the traveling WP)."""

    wp: tuple[float, float, float]  # traveling WP
    chord: float  # course of the path from the vehicle's place on it to the WP (rad)
    u_ref: float  # reference surge speed at time t
    du_ref: float
    s_error: float  # s_ref(t) - s_vehicle along the path (m)
    cross: float  # cross-track error along the body y axis (m)
    psi_ref: float  # the plan's heading, rate and rate derivative at the vehicle's place
    r_ref: float
    dr_ref: float
    extra_velocity: tuple[float, float] = (0.0, 0.0)  # m/s (north, east): ground velocity the plan's speeds do not give


class SlidingModeController:
    """One call per control step: estimate + setpoint -> thruster forces (N) and fin angles (rad).

    `command` reads the model's and the gains' numbers from tuples made when either is set
    (`m`, `g`, and `declare`, which replaces the model): the same numbers, without some
    forty attribute reads a control step. Its clamps and saturations are written out as
    the comparisons that builtins.min/max and the unit saturation sat(s) make (min(a, b)
    is `b if b < a else a`, max(a, b) `b if b > a else a`, sat(s) `1.0 if s > 1.0 else
    (-1.0 if s < -1.0 else s)`), so every value is the same bit for bit, signed
    zeros and NaN alike. Kept as they were, for the same reason: squares are `x**2` (libm's
    pow, which differs from `x*x` in about 0.08% of arguments) and `math.hypot` is CPython's
    (libm's and numba's differ from it in about 0.6%)."""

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
        m, g = self._m, self._g
        self._k = (
            (m.m_u, m.Xu, m.Xuu, m.I_r, m.Nr, m.Nrr, m.B_minus_W, m.Zw, m.Zww, m.Yv, m.Yvv, m.Yuv, -m.Muw),
            (g.v_max, -g.v_max, g.du_max, -g.du_max, g.k_s, g.K_u, g.phi_u, g.los_max, -g.los_max, g.lam_psi, g.K_psi, g.phi_psi),
            (g.w_max, -g.w_max, g.K_w, g.phi_w, -g.K_y, g.lam_y, g.phi_y, g.k_theta, g.k_q, -g.k_phi, g.k_p),
        )

    def command(self, est: Estimate, sp: Setpoint) -> tuple[list[float], list[float], dict]:
        (
            (m_u, Xu, Xuu, I_r, Nr, Nrr, B_minus_W, Zw, Zww, Yv, Yvv, Yuv, neg_Muw),
            (v_max, neg_v_max, du_max, neg_du_max, k_s, K_u, phi_u, los_max, neg_los_max, lam_psi, K_psi, phi_psi),
            (w_max, neg_w_max, K_w, phi_w, neg_K_y, lam_y, phi_y, k_theta, k_q, neg_k_phi, k_p),
        ) = self._k
        x, y, z = est.position
        phi, theta, psi = est.euler
        u, v, w, p, q, r = est.nu
        wx, wy, wz = sp.wp
        # the velocity through the water a changed current asks for (module docstring)
        en, ee = sp.extra_velocity
        cpsi, spsi = math.cos(psi), math.sin(psi)
        u_c = en * cpsi + ee * spsi
        v_d = ee * cpsi - en * spsi  # max(-v_max, min(v_max, .))
        v_d = v_d if v_d < v_max else v_max
        v_d = v_d if v_d > neg_v_max else neg_v_max
        # surge: reference speed plus along-track timing correction
        timing = k_s * sp.s_error
        timing = timing if timing < du_max else du_max
        timing = timing if timing > neg_du_max else neg_du_max
        u_d = sp.u_ref + u_c + timing
        s = (u - u_d) / phi_u
        Tu = m_u * sp.du_ref - (Xu + Xuu * abs(u)) * u - K_u * (1.0 if s > 1.0 else (-1.0 if s < -1.0 else s))
        # heading: the plan's heading plus the line-of-sight correction towards the WP
        dx, dy = wx - x, wy - y
        los = (math.atan2(dy, dx) - sp.chord + math.pi) % TWO_PI - math.pi  # wrapped to [-pi, pi)
        c = self.k_los * los
        c = c if c < los_max else los_max
        psi_d = sp.psi_ref + (c if c > neg_los_max else neg_los_max)
        e_psi = (psi - psi_d + math.pi) % TWO_PI - math.pi
        s_r = (r - sp.r_ref) + lam_psi * e_psi
        s = s_r / phi_psi
        Tr = I_r * (sp.dr_ref - lam_psi * (r - sp.r_ref)) - (Nr + Nrr * abs(r)) * r - K_psi * (1.0 if s > 1.0 else (-1.0 if s < -1.0 else s))
        # depth: vertical line of sight to the WP
        d_h = math.hypot(dx, dy)
        d_h = 0.3 if d_h < 0.3 else d_h
        vgx, vgy, _ = est.v_ground
        w_d = math.hypot(vgx, vgy) * (wz - z) / d_h
        w_d = w_d if w_d < w_max else w_max
        w_d = w_d if w_d > neg_w_max else neg_w_max
        s = (w - w_d) / phi_w
        Tw = B_minus_W - (Zw + Zww * abs(w)) * w - K_w * (1.0 if s > 1.0 else (-1.0 if s < -1.0 else s))
        # sway: cross-track error with the lateral pair's common mode
        s = (v - v_d + lam_y * sp.cross) / phi_y
        Ty = neg_K_y * (1.0 if s > 1.0 else (-1.0 if s < -1.0 else s))
        Ty_ff = -(Yv + Yvv * abs(v_d) + Yuv * u) * v_d  # the sway a changed current asks for: the lowest priority
        # pitch and roll hold; the pitch moment of w (Munk and lift) is fed forward
        theta_d = self._depth_pitch(w_d, u) if self.pitch_max else 0.0
        M_cmd = neg_Muw * u * w - k_theta * (theta - theta_d) - k_q * q
        K_cmd = neg_k_phi * phi - k_p * p
        thrust, fins = self._allocate(Tu, Ty, Tw, Tr, Ty_ff, K_cmd, M_cmd, (0.1 if u < 0.1 else u) ** 2)
        info = {"u_d": u_d, "psi_d": psi_d, "w_d": w_d, "v_d": v_d, "tau": (Tu, Tw, Tr, M_cmd)}
        return thrust, fins, info

    def _allocate(self, Tu, Ty, Tw, Tr, Ty_ff, K_cmd, M_cmd, u2) -> tuple[list[float], list[float]]:
        """(thrusts, fin angles): the fins take what half their travel gives at u^2 = u2,
        the thrusters the rest."""
        m = self._m
        fins, (_, M_rest) = m.fins.allocate((K_cmd, M_cmd), u2)
        if m.fins.held:  # stuck fins: their force and yaw moment fed forward to the thrusters
            hx, hy, hz, hn = m.fins.held_wrench
            wrench = [Tu - u2 * hx, Ty - u2 * hy, Tw - u2 * hz, M_rest, Tr - u2 * hn]
        else:
            wrench = [Tu, Ty, Tw, M_rest, Tr]
        thrust = m.thrusters.unsaturated([wrench[0], wrench[1] + Ty_ff, *wrench[2:]]) if Ty_ff else None
        if thrust is None:  # the feed-forward only within what the thrusters have left once every other row is served
            lo, hi = m.thrusters.room(wrench, 1) if Ty_ff else (0.0, 0.0)
            wrench[1] += max(lo, min(hi, Ty_ff))
            thrust = m.thrusters.allocate(wrench)
        return thrust, fins

    def _depth_pitch(self, w_d: float, u: float) -> float:
        """The pitch reference that changes depth by pitching (a vertical thruster lost)."""
        return -math.asin(max(-self.pitch_max, min(self.pitch_max, w_d / max(u, 0.2))))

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

    def trim(self, Tu: float) -> list[float]:
        """Thrusts holding steady level flight: surge thrust Tu, heave against the net
        buoyancy, no moment."""
        return self.m.thrusters.allocate((Tu, 0.0, self.m.B_minus_W, 0.0, 0.0))
