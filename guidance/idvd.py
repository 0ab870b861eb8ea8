"""IDVD: inverse dynamics in the virtual domain, the paper's real-time generator (Sec. 4).

The output vector [x, y, z] is Eq. (51) over the scaled virtual arc s = tau/tau_f in
[0, 1]: five monomials beyond the constant plus sin(pi s), sin(2 pi s). Its eight
coefficients per axis come from the boundary conditions up to the third derivative
(Eq. 55, solved with one factorisation made at set-up). The free parameters are tau_f,
the end jerks and the speed-factor coefficients; everything else follows by inverse
dynamics, Eqs. (38)-(48), with analytic chain-rule derivatives.

Decisions (DESIGN.md, IDVD, and the errata there):
- Eq. (43) defines lambda = dt/dtau but Eqs. (44) and (63) use lambda = dtau/dt; we use
  the latter. We parameterise its inverse, sigma(s) = dt/dtau = 1 + sum_k c_k phi_k(s)
  with phi_k = s^2 (1-s)^2 P_k(2s-1) (shifted Legendre): sigma and sigma' are 1 and 0 at
  both ends, so Eq. (57) holds, and the arrival time tau_f * integral(sigma) is linear
  in c, so c_0 is solved in closed form and the arrival time is exactly T. This replaces
  the paper's node-to-node speed law (62)-(63), the likely cause of its 24% gap.
- sigma'' != 0 at the ends, so the virtual jerks are the physical ones plus
  tau_f sigma'' times the end velocity (chain rule of Eq. 44 to third order).
- Of each end's physical jerk, the cross-track component is fixed by the yaw-rate
  control BC (T_r of Eqs. 11-12 sets r_dot, and r_dot = (v x j)/u^2 - 2 r u_dot/u);
  the along-track and vertical jerks are free: four jerk parameters in all.
- Eq. (46) inverts the ratio for psi; we use atan2(y_dot - c_y, x_dot - c_x) (Eq. 38).
- Eq. (55) rows 7-8 print -8 pi^2 for b2; the third derivative of sin(2 pi s) is
  -8 pi^3 cos(2 pi s). We build the matrix from the basis itself.
- The penalties of Eq. (66) are sums over the nodes of squared relative violations
  (smooth for the gradient-based optimiser) instead of max over the nodes; no-fly zones
  (15), inflated by the vehicle radius, are checked on a dense grid along the path.
  The heading penalty keeps the turn the short way round (psi_N = psi_0 + wrap(psi_f - psi_0)).
- J and the penalties are a sum of squares, so the optimiser is scipy's trust-region
  least-squares (Gauss-Newton type, bounded), with a batched (vectorised) forward-
  difference Jacobian about the residual just evaluated: an order of magnitude fewer
  evaluations than L-BFGS-B with a gradient, and the same J as central differences
  (0.20724 offline) in 16% less time.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numpy.polynomial import Legendre, Polynomial
from scipy.linalg import lu_factor, lu_solve
from scipy.optimize import least_squares

from .planners import PlannerSpec, register
from .problem import Problem, performance_index, wrap_angle
from .trajectory import Trajectory

_PENALTY_WEIGHT = 1.0e4
# With the rate bound the penalty landscape is flat and kinked; a continuation on the
# penalty weight (each stage warm-starting the next) finds markedly better minima.
_RATE_SCHEDULE = (1.0e1, 1.0e2, 1.0e3, 1.0e4)
_SIGMA_MIN = 0.25  # smallest allowed dt/dtau relative to its end value
_U_MIN = 0.05  # m/s: heading is undefined at zero speed through the water
_FD_STEP = 1.0e-7  # forward-difference step on the O(1) scaled parameters
_FEASIBLE = 1.0e-4  # sum of squared relative violations that counts as feasible


def _basis(s: np.ndarray, order: int) -> np.ndarray:
    """Eq. (51)'s eight basis functions (or their `order`-th derivative) at s, shape (len(s), 8)."""
    s = np.asarray(s, dtype=float)
    out = np.zeros((s.size, 8))
    for i in range(6):
        if i >= order:
            out[:, i] = math.perm(i, order) * s ** (i - order)
    for col, k in ((6, math.pi), (7, 2.0 * math.pi)):
        phase = k * s + order * math.pi / 2.0
        out[:, col] = k**order * np.sin(phase)
    return out


def boundary_matrix() -> np.ndarray:
    """The 8x8 matrix of Eq. (55): basis and its first three derivatives at s = 0 and s = 1."""
    ends = np.array([0.0, 1.0])
    return np.vstack([_basis(ends, k) for k in range(4)])


def _speed_basis(n_speed: int):
    """phi_k(s) = s^2 (1-s)^2 P_k(2s-1) as polynomials with their derivatives and integrals."""
    bump = 16.0 * Polynomial([0.0, 0.0, 1.0]) * Polynomial([1.0, -1.0]) ** 2  # peak 1 at s = 1/2
    phis = [bump * Legendre.basis(k).convert(kind=Polynomial)(Polynomial([-1.0, 2.0])) for k in range(n_speed)]
    return phis


class IDVD:
    """The IDVD generator at a fixed node count. Set-up is done once; `solve` is the timed part.

    Parameters (scaled, all O(1)): p[0] = log(tau_f / T); p[1:5] = virtual jerks along
    track and vertical at the start and the end, divided by the end-to-end distance;
    p[5:] = speed-factor coefficients c_1..c_{K-1}.
    `rate_limit=True` adds the 10-state formulation's bound |dT/dt| <= dT_max (Eq. 25) as a
    penalty on the node-to-node control rates, solved by continuation on the penalty weight.
    """

    def __init__(self, nodes: int = 50, n_speed: int = 3, dense: int = 160, rate_limit: bool = False):
        if nodes < 3:
            raise ValueError(f"nodes must be >= 3, got {nodes}")
        self.nodes = nodes
        self.name = "idvd-rate" if rate_limit else "idvd"
        self.n_speed = n_speed
        self.rate_limit = rate_limit
        self.n_params = 5 + n_speed - 1
        self._lu = lu_factor(boundary_matrix())
        self._Ainv = lu_solve(self._lu, np.eye(8))
        self._phis = phis = _speed_basis(n_speed)
        self._bc_problem, self._bc = None, None
        self._node_grid = self._grid(np.linspace(0.0, 1.0, nodes))  # Eqs. (60)-(61): even in the virtual arc
        self._Bdense = _basis(np.linspace(0.0, 1.0, dense), 0)  # (Nd, 8)
        self._phi2_ends = np.array([[p.deriv(2)(0.0), p.deriv(2)(1.0)] for p in phis])  # (K, 2)
        self._phi_int = np.array([p.integ()(1.0) for p in phis])  # (K,)
        self.bounds = [(math.log(0.02), math.log(3.0))] + [(-100.0, 100.0)] * 4 + [(-20.0, 20.0)] * (n_speed - 1)

    # ------------------------------------------------------------------ evaluation
    def _boundary(self, problem: Problem) -> dict:
        """The problem's boundary data in the physical domain, Eqs. (5)-(12), cached per problem."""
        if self._bc_problem is problem:
            return self._bc
        m = problem.model
        x0, xf = np.asarray(problem.x0, dtype=float), np.asarray(problem.xf, dtype=float)
        psi0, u0, w0, r0 = x0[3:]
        psif, uf = xf[3], xf[4]
        du0, dw0, dr0 = m.accelerations(u0, w0, r0, *problem.controls0)
        e0, n0 = np.array([math.cos(psi0), math.sin(psi0), 0.0]), np.array([-math.sin(psi0), math.cos(psi0), 0.0])
        ef = np.array([math.cos(psif), math.sin(psif), 0.0])
        ez = np.array([0.0, 0.0, 1.0])
        cur = np.array([*problem.current, 0.0])
        lim = problem.limits
        self._bc = {
            "x0": x0,
            "xf": xf,
            "psi0": psi0,
            "psi_target": psi0 + wrap_angle(psif - psi0),
            "dist": max(float(np.linalg.norm(xf[:3] - x0[:3])), 1.0),
            "e0": e0,
            "n0": n0,
            "ef": ef,
            "ez": ez,
            "v0": u0 * e0 + w0 * ez + cur,
            "vf": uf * ef + cur,
            "a0": du0 * e0 + u0 * r0 * n0 + dw0 * ez,
            "jn0": u0 * dr0 + 2.0 * du0 * r0,  # cross-track jerk fixed by the T_r BC
            "inv_bounds": 1.0 / np.array([lim.Tu_max, lim.Tw_max, lim.Tr_max, lim.r_max])[None, :, None],
        }
        self._bc_problem = problem
        return self._bc

    def _grid(self, s: np.ndarray) -> tuple:
        """Basis values at arc points s: Eq. (51)'s orders 0-3 stacked (4n, 8) and the speed basis (K, 4, n)."""
        s = np.asarray(s, dtype=float)
        B2d = np.vstack([_basis(s, k) for k in range(4)])
        phi = np.array([[p(s), p.deriv(1)(s), p.deriv(2)(s), p.integ()(s)] for p in self._phis])
        return s, B2d, phi

    def evaluate(
        self, problem: Problem, p: np.ndarray, s: np.ndarray | None = None, weight: float = _PENALTY_WEIGHT, full: bool = True
    ) -> dict:
        """States, controls, times, J and penalties for a batch of parameter vectors p (B, P).

        By default at the N nodes; `s` gives other points of the arc in [0, 1] (J and the
        penalties then use those points). `full=False` returns only the residuals and penalty.
        """
        p = np.atleast_2d(p)
        s, B2d, phi = self._node_grid if s is None else self._grid(s)
        bc = self._boundary(problem)
        m, T, (cx, cy), dist = problem.model, problem.T, problem.current, bc["dist"]
        x0, xf, psi0 = bc["x0"], bc["xf"], bc["psi0"]
        e0, n0, ef, ez, v0, vf, a0, jn0 = (bc[k] for k in ("e0", "n0", "ef", "ez", "v0", "vf", "a0", "jn0"))

        tf = T * np.exp(p[:, 0])
        c = np.zeros((p.shape[0], self.n_speed))
        c[:, 1:] = p[:, 5:]
        c[:, 0] = (T / tf - 1.0 - c[:, 1:] @ self._phi_int[1:]) / self._phi_int[0]
        sig, sig1, sig2, sig_int = (c @ phi.reshape(self.n_speed, -1)).reshape(-1, 4, s.size).transpose(1, 0, 2)
        sig = sig + 1.0
        t = tf[:, None] * (s + sig_int)
        sig2_0, sig2_f = (c @ self._phi2_ends).T

        tf1, tf2, tf3 = tf[:, None], tf[:, None] ** 2, tf[:, None] ** 3
        j0 = dist * (p[:, 1:2] * e0 + p[:, 2:3] * ez) + tf3 * jn0 * n0 + tf1 * sig2_0[:, None] * v0
        jf = dist * (p[:, 3:4] * ef + p[:, 4:5] * ez) + tf1 * sig2_f[:, None] * vf
        rhs = np.empty((p.shape[0], 8, 3))  # rows in Eq. (55)'s order
        rhs[:, 0], rhs[:, 1] = x0[:3], xf[:3]
        rhs[:, 2], rhs[:, 3], rhs[:, 4], rhs[:, 5] = tf1 * v0, tf1 * vf, tf2 * a0, 0.0
        rhs[:, 6], rhs[:, 7] = j0, jf
        coef = self._Ainv @ rhs
        X0, X1, X2, X3 = np.moveaxis((B2d @ coef).reshape(-1, 4, s.size, 3), 1, 0)

        # virtual -> physical derivatives (Eq. 44 to third order), g = dt/ds
        g = (tf1 * sig)[..., None]
        g1 = (tf1 * sig1)[..., None]
        g2 = (tf1 * sig2)[..., None]
        ig = 1.0 / g
        r1 = g1 * ig
        vel = X1 * ig
        acc = (X2 - X1 * r1) * ig * ig
        jerk = (X3 - 3.0 * X2 * r1 - X1 * g2 * ig + 3.0 * X1 * r1 * r1) * ig * ig * ig

        # inverse dynamics, Eqs. (38)-(40)
        vx, vy, w = vel[..., 0] - cx, vel[..., 1] - cy, vel[..., 2]
        u2 = vx**2 + vy**2
        u = np.sqrt(u2)
        psi = np.arctan2(vy, vx)  # unwrapped along the nodes, starting at the psi0 branch
        step = np.diff(psi, axis=1)
        step -= (2.0 * np.pi) * np.round(step / (2.0 * np.pi))
        psi[:, 1:] = psi[:, :1] + np.cumsum(step, axis=1)
        psi += 2.0 * np.pi * np.round((psi0 - psi[:, :1]) / (2.0 * np.pi))
        du = (vx * acc[..., 0] + vy * acc[..., 1]) / u
        r = (vx * acc[..., 1] - vy * acc[..., 0]) / u2
        dr = (vx * jerk[..., 1] - vy * jerk[..., 0]) / u2 - 2.0 * r * du / u
        dw = acc[..., 2]
        Tu, Tw, Tr = m.controls(u, w, r, du, dw, dr)

        # Eq. (65)-(66) as residuals: J = sum of squares of the control residuals
        # (trapezoid weights), and each penalty term is a squared residual.
        lim = problem.limits
        dt = np.diff(t, axis=1)
        wts = np.zeros_like(t)
        wts[:, :-1] += 0.5 * dt
        wts[:, 1:] += 0.5 * dt
        scale = np.sqrt(np.maximum(wts, 0.0) / (T * lim.Tu_max**2))
        rv = problem.vehicle_radius
        z = X0[..., 2]

        def over(v, bound):
            return np.maximum(0.0, np.abs(v) / bound - 1.0)

        bounded = np.abs(np.stack([Tu, Tw, Tr, r], axis=1)) * bc["inv_bounds"] - 1.0  # (13)-(14)
        pens = [
            np.maximum(0.0, bounded).reshape(p.shape[0], -1),
            np.maximum(0.0, _SIGMA_MIN - sig),
            np.maximum(0.0, 1.0 - u / _U_MIN),
            (psi[:, -1:] - bc["psi_target"]),
            np.maximum(0.0, 1.0 - z / rv),
        ]
        if math.isfinite(lim.z_max):
            pens.append(np.maximum(0.0, (z - (lim.z_max - rv)) / rv))
        if problem.obstacles:
            Xd = self._Bdense @ coef
            for ob in problem.obstacles:
                d = np.linalg.norm(Xd - np.asarray(ob.center), axis=-1)
                pens.append(np.maximum(0.0, 1.0 - d / (ob.radius + rv)))
        if self.rate_limit:
            pens += [over(np.diff(Tk, axis=1) / dt, lim.dT_max) for Tk in (Tu, Tw, Tr)]
        control_res = np.concatenate([scale * Tu, scale * Tw, scale * Tr], axis=1)
        penalty_res = np.concatenate(pens, axis=1)
        J = np.sum(control_res**2, axis=1)
        pen = np.sum(penalty_res**2, axis=1)
        residuals = np.concatenate([control_res, math.sqrt(weight) * penalty_res], axis=1)
        if not full:
            return {"residuals": residuals, "penalty": pen}
        states = np.stack([X0[..., 0], X0[..., 1], X0[..., 2], psi, u, w, r], axis=-1)
        controls = np.stack([Tu, Tw, Tr], axis=-1)
        return {
            "t": t,
            "states": states,
            "controls": controls,
            "J": J,
            "penalty": pen,
            "residuals": residuals,
            "sigma": sig,
            "tau_f": tf,
        }

    def residuals(self, problem: Problem, p: np.ndarray, weight: float = _PENALTY_WEIGHT) -> np.ndarray:
        """Residuals whose sum of squares is Eq. (65)'s control term plus Eq. (66)'s penalties.

        The time term of Eq. (65) is zero by construction (the arrival time is exactly T).
        """
        res = self.evaluate(problem, p, weight=weight, full=False)["residuals"]
        return np.where(np.isfinite(res), res, 1.0e6)

    def _optimise(self, problem: Problem, p0: np.ndarray, maxiter: int, tol: float, weight: float):
        """scipy's trust-region least squares; the Jacobian is a forward difference, all P
        perturbations in one batch, about the residual the optimiser has just evaluated."""
        lo, hi = np.array(self.bounds).T
        last = {}

        def fun(p):
            last["p"], last["f"] = p.copy(), self.residuals(problem, p, weight)[0]
            return last["f"]

        def jac(p):
            f0 = last["f"] if "p" in last and np.array_equal(last["p"], p) else self.residuals(problem, p, weight)[0]
            return ((self.residuals(problem, p + np.eye(p.size) * _FD_STEP, weight) - f0) / _FD_STEP).T

        return least_squares(
            fun,
            p0,
            jac=jac,
            bounds=(lo, hi),
            method="trf",
            x_scale="jac",
            max_nfev=maxiter,
            ftol=tol,
            xtol=tol,
            gtol=tol,
        )

    # ------------------------------------------------------------------ solve
    def starts(self, problem: Problem) -> list[np.ndarray]:
        """Cold starting points, tried in turn until one ends feasible: tau_f = 0.15 T (near
        the optima we meet: the virtual arc is short and the speed factor does the rest),
        0.5 T, and Eq. (59)'s tau_f = 1.5 x distance; jerks and speed coefficients zero."""
        dist = float(np.linalg.norm(np.subtract(problem.xf[:3], problem.x0[:3])))
        lo, hi = self.bounds[0]
        out = []
        for ratio in (0.15, 0.5, 1.5 * dist / problem.T):
            p = np.zeros(self.n_params)
            p[0] = min(max(math.log(ratio), lo), hi)
            out.append(p)
        return out

    def solve(self, problem: Problem, warm: Trajectory | None = None, maxiter: int = 200, tol: float = 3e-5) -> Trajectory:
        """Optimise the IDVD parameters; `warm` (an earlier IDVD solution) is tried first.

        Starting points are tried in turn until one ends feasible; the best is kept.
        """
        start = time.perf_counter()
        if warm is not None and warm.params is not None and warm.params.size == self.n_params:
            starts = [np.clip(warm.params, *np.array(self.bounds).T)] + self.starts(problem)
        else:
            starts = self.starts(problem)
        schedule = _RATE_SCHEDULE if self.rate_limit else (_PENALTY_WEIGHT,)
        best, nfev = None, 0
        for p0 in starts:
            for weight in schedule:
                res = self._optimise(problem, p0, maxiter, min(tol, 1e-6) if self.rate_limit else tol, weight)
                p0, nfev = res.x, nfev + res.nfev
            if best is None or res.cost < best.cost:
                best = res
            if self.evaluate(problem, best.x)["penalty"][0] < _FEASIBLE:
                break  # the next start is only a fallback for an infeasible first one
        ev = self.evaluate(problem, best.x)
        cpu = time.perf_counter() - start
        penalty = float(ev["penalty"][0])
        t, states, controls = ev["t"][0], ev["states"][0], ev["controls"][0]
        feasible = penalty < _FEASIBLE and np.all(np.isfinite(states))
        status = "feasible" if feasible else f"constraint violation (penalty {penalty:.3g})"
        return Trajectory(
            method=self.name,
            t=t,
            states=states,
            controls=controls,
            J=performance_index(t, controls, problem),
            cpu_time_s=cpu,
            success=bool(feasible),
            status=f"{status}; optimiser: {best.message}",
            params=best.x.copy(),
            extras={
                "tau_f": float(ev["tau_f"][0]),
                "evaluations": int(nfev),
                # the paper's Fig. 15: virtual arc and speed factor lambda = dtau/dt at the nodes
                "tau": (self._node_grid[0] * float(ev["tau_f"][0])).tolist(),
                "speed_factor": (1.0 / ev["sigma"][0]).tolist(),
            },
        )


register(PlannerSpec("idvd", lambda nodes, problem, cold: IDVD(nodes), 5, "IDVD, the paper's real-time generator (Sec. 4)"))
register(
    PlannerSpec(
        "idvd-rate",
        lambda nodes, problem, cold: IDVD(nodes, rate_limit=True),
        5,
        "IDVD with the 10-state formulation's control-rate bound |dT/dt| <= dT_max as a penalty",
    )
)
