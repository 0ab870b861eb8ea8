"""The paper's open-loop test (Sec. 5.2, Table 2): interpolate a trajectory's controls
(PCHIP), integrate the guidance model (1)-(4) from the initial state with fixed-step RK4
(0.01 s, i.e. M = 12 000 nodes over 120 s) and measure the arrival errors of Eq. (67)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .interpolate import pchip
from .problem import Problem, wrap_angle
from .trajectory import Trajectory


@dataclass(frozen=True)
class ArrivalError:
    """Eq. (67)'s errors: CG distance from the DS position and heading error at t_f. Whether
    they dock is the docking station's to say (sim.dock.Tolerance, on the scenario's Dock):
    `err.within(dock.tolerance)`."""

    drho_m: float
    dpsi_deg: float

    def within(self, tolerance) -> bool:
        """Within Eq. (67)'s `tolerance` (anything with position_m and heading_deg)."""
        return self.drho_m <= tolerance.position_m and self.dpsi_deg <= tolerance.heading_deg


def arrival_error(position, psi: float, problem: Problem) -> ArrivalError:
    """Eq. (67) for a final position (3,) and heading against the problem's final state."""
    drho = float(np.linalg.norm(np.asarray(position) - np.asarray(problem.xf[:3])))
    dpsi = abs(float(wrap_angle(psi - problem.xf[3])))
    return ArrivalError(drho, math.degrees(dpsi))


def rk4_open_loop(problem: Problem, controls_at, t0: float, t1: float, dt: float = 0.01) -> np.ndarray:
    """Integrate Eqs. (1)-(4) with RK4 from problem.x0; controls_at(times) -> (n, 3).

    Returns the state history (steps + 1, 7). The controls are sampled once, vectorised,
    at every RK4 stage time (steps, midpoints and ends).
    """
    steps = max(1, int(round((t1 - t0) / dt)))
    h = (t1 - t0) / steps
    U = np.asarray(controls_at(t0 + 0.5 * h * np.arange(2 * steps + 1)), dtype=float)
    m = problem.model
    cx, cy = problem.current
    Xu, Xuu, Zw, Zww, Nr, Nrr, mass, Iz = m.Xu, m.Xuu, m.Zw, m.Zww, m.Nr, m.Nrr, m.m, m.Iz
    cos, sin = math.cos, math.sin

    def f(s, c):
        _, _, _, psi, u, w, r = s
        return (
            u * cos(psi) + cx,
            u * sin(psi) + cy,
            w,
            r,
            ((Xu + Xuu * abs(u)) * u + c[0]) / mass,
            ((Zw + Zww * abs(w)) * w + c[1]) / mass,
            ((Nr + Nrr * abs(r)) * r + c[2]) / Iz,
        )

    out = np.empty((steps + 1, 7))
    s = tuple(float(v) for v in problem.x0)
    out[0] = s
    Ul = U.tolist()
    for k in range(steps):
        c0, c1, c2 = Ul[2 * k], Ul[2 * k + 1], Ul[2 * k + 2]
        k1 = f(s, c0)
        k2 = f(tuple(a + 0.5 * h * b for a, b in zip(s, k1, strict=True)), c1)
        k3 = f(tuple(a + 0.5 * h * b for a, b in zip(s, k2, strict=True)), c1)
        k4 = f(tuple(a + h * b for a, b in zip(s, k3, strict=True)), c2)
        s = tuple(a + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4, strict=True))
        out[k + 1] = s
    return out


def propagate(traj: Trajectory, problem: Problem, dt: float = 0.01) -> tuple[np.ndarray, ArrivalError]:
    """Table 2's test: the trajectory's PCHIP-interpolated controls, integrated open loop."""
    interp = pchip(traj)
    t0, t1 = float(traj.t[0]), float(traj.t[-1])
    history = rk4_open_loop(problem, lambda t: interp(np.clip(t, t0, t1))[:, 7:], t0, t1, dt)
    return history, arrival_error(history[-1, :3], history[-1, 3], problem)
