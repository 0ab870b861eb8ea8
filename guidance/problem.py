"""The docking TPBVP of the paper's Sec. 2.2 and its performance index.

State x = [x, y, z, psi, u, w, r] (Eqs. 1-4), controls [T_u, T_w, T_r], fixed
arrival time T, constant current (c_x, c_y), bounds (13)-(14) and spherical
no-fly zones (15). Controls at both ends follow Eqs. (11)-(12): the given (or
steady-motion) initial controls and the zero-acceleration arrival controls.
J is Eq. (16). SI units and radians throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ProblemError

STATE_NAMES = ("x", "y", "z", "psi", "u", "w", "r")
CONTROL_NAMES = ("Tu", "Tw", "Tr")


@dataclass(frozen=True)
class ReducedModel:
    """Parameters of the guidance model, Eqs. (3)-(4) (models/reduced_model.toml holds Sec. 3.3's).

    | name | unit     | meaning                  |
    |------|----------|--------------------------|
    | m    | kg       | mass                     |
    | Iz   | kg m^2   | yaw inertia              |
    | Xu   | kg/s     | linear surge drag        |
    | Xuu  | kg/m     | quadratic surge drag     |
    | Zw   | kg/s     | linear heave drag        |
    | Zww  | kg/m     | quadratic heave drag     |
    | Nr   | kg m^2/s | linear yaw drag          |
    | Nrr  | kg m^2   | quadratic yaw drag       |
    """

    m: float
    Iz: float
    Xu: float
    Xuu: float
    Zw: float
    Zww: float
    Nr: float
    Nrr: float

    def drag(self, u, w, r):
        """The damping terms of Eqs. (3)-(4): (X_u + X_uu |u|) u, (Z_w + Z_ww |w|) w, (N_r + N_rr |r|) r."""
        return (
            (self.Xu + self.Xuu * np.abs(u)) * u,
            (self.Zw + self.Zww * np.abs(w)) * w,
            (self.Nr + self.Nrr * np.abs(r)) * r,
        )

    def drag_coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """`drag` as (l + q |nu|) nu for nu = (u, w, r): the linear and quadratic coefficients l, q."""
        return np.array([self.Xu, self.Zw, self.Nr]), np.array([self.Xuu, self.Zww, self.Nrr])

    def controls(self, u, w, r, du, dw, dr):
        """Eq. (40): thrusts that produce the accelerations (du, dw, dr)."""
        Du, Dw, Dr = self.drag(u, w, r)
        return self.m * du - Du, self.m * dw - Dw, self.Iz * dr - Dr

    def accelerations(self, u, w, r, Tu, Tw, Tr):
        """Eqs. (3)-(4) solved for (du, dw, dr)."""
        Du, Dw, Dr = self.drag(u, w, r)
        return (Du + Tu) / self.m, (Dw + Tw) / self.m, (Dr + Tr) / self.Iz


@dataclass(frozen=True)
class Limits:
    """Bounds (13)-(14); `dT_max` is the 10-state formulation's rate bound (25).
    Their defaults (Sec. 3.3) are the scenario loader's (auvdock/scenarios.py)."""

    Tu_max: float
    Tw_max: float
    Tr_max: float
    r_max: float
    z_max: float
    dT_max: float

    @property
    def T_max(self) -> np.ndarray:
        return np.array([self.Tu_max, self.Tw_max, self.Tr_max])


@dataclass(frozen=True)
class Obstacle:
    """A spherical no-fly zone, Eq. (15)."""

    center: tuple[float, float, float]
    radius: float


@dataclass(frozen=True)
class Problem:
    """The TPBVP (1)-(16). `x0`, `xf` are 7-state vectors; `T0` the initial controls.

    `T0 = None` means steady motion at x0 (zero acceleration). The final controls
    are always Eq. (12). `vehicle_radius` is the margin added to every no-fly zone.
    """

    x0: tuple[float, ...]
    xf: tuple[float, ...]
    T: float
    model: ReducedModel
    limits: Limits
    current: tuple[float, float] = (0.0, 0.0)
    obstacles: tuple[Obstacle, ...] = ()
    T0: tuple[float, float, float] | None = None
    vehicle_radius: float = 0.1

    def __post_init__(self):
        for key in ("x0", "xf"):
            v = np.asarray(getattr(self, key), dtype=float)
            if v.shape != (7,):
                raise ProblemError(key, f"needs 7 values {STATE_NAMES}, got {v.size}")
            if not np.all(np.isfinite(v)):
                raise ProblemError(key, "must be finite")
        if not (math.isfinite(self.T) and self.T > 0):
            raise ProblemError("T", f"must be a finite time > 0, got {self.T}")
        if self.xf[5] != 0.0 or self.xf[6] != 0.0:
            raise ProblemError("xf", "arrival w and r must be 0 (Eq. 6)")
        # Sec. 2.2 asks |c_x| < u and |c_y| < u (component-wise: the paper's own case has
        # u0 = 0.3 m/s below the current's magnitude 0.354 m/s). That is the scenario
        # file's assumption (auvdock/scenarios.py checks it on the file's current); a
        # problem re-posed with an estimated current that a gust has carried past u0 is
        # still well posed (IDVD solves it), so the problem itself asks only what posing
        # needs: a current slower than the vehicle's top speed through the water.
        c = math.hypot(*self.current)
        if not c < self.max_speed:
            raise ProblemError("current", f"speed {c:.3g} m/s is not below the vehicle's {self.max_speed:.3g} m/s through the water")
        for key, s in (("x0", self.x0), ("xf", self.xf)):
            if s[4] <= 0.0:
                raise ProblemError(f"{key}.u", f"surge speed u = {s[4]} m/s must be > 0")
            if not (0 < s[2] <= self.limits.z_max):
                raise ProblemError(f"{key}.z", f"depth z = {s[2]} m must lie in (0, z_max = {self.limits.z_max}]")
        for i, ob in enumerate(self.obstacles):
            if not ob.radius > 0:
                raise ProblemError(f"obstacles[{i}].radius", f"must be > 0, got {ob.radius}")
            for what, s in (("the start (x0)", self.x0), ("the dock (xf)", self.xf)):
                if math.dist(s[:3], ob.center) < ob.radius + self.vehicle_radius:
                    raise ProblemError(f"obstacles[{i}]", f"{what} lies inside this no-fly zone")
        if self.T0 is not None and len(self.T0) != 3:
            raise ProblemError("T0", "needs 3 values (Tu, Tw, Tr)")

    @property
    def max_speed(self) -> float:
        """The steady surge speed through the water at full thrust: Tu_max = -(Xu + Xuu u) u
        (Eq. 3 with u' = 0)."""
        a, b, T = -self.model.Xuu, -self.model.Xu, self.limits.Tu_max
        return T / b if a <= 0 else (-b + math.sqrt(b * b + 4.0 * a * T)) / (2.0 * a)

    # --- boundary controls, Eqs. (11)-(12)
    @property
    def controls0(self) -> np.ndarray:
        if self.T0 is not None:
            return np.asarray(self.T0, dtype=float)
        _, _, _, _, u, w, r = self.x0
        return np.array(self.model.controls(u, w, r, 0.0, 0.0, 0.0), dtype=float)

    @property
    def controlsf(self) -> np.ndarray:
        u = self.xf[4]
        return np.array(self.model.controls(u, 0.0, 0.0, 0.0, 0.0, 0.0), dtype=float)

    def with_start(self, x0, T0=None) -> Problem:
        """The same problem re-posed from a new initial state and controls (Eq. 69)."""
        from dataclasses import replace

        return replace(self, x0=tuple(float(v) for v in x0), T0=None if T0 is None else tuple(T0))


def wrap_angle(a):
    """Angle(s) wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(a), 2.0 * np.pi)


def performance_index(t, controls, problem: Problem) -> float:
    """Eq. (16), J = 1/(T Tu_max^2) * integral of |T|^2 dt, by the trapezoid rule over the nodes."""
    sq = np.sum(np.asarray(controls) ** 2, axis=-1)
    return float(np.trapezoid(sq, np.asarray(t)) / (problem.T * problem.limits.Tu_max**2))
