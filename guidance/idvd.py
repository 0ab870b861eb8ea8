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

from . import jet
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


def _times_tf(a: np.ndarray, tf: float, power: int = 1) -> np.ndarray:
    """tf^power * a for a jet a, with tf = T exp(p[0]): d(tf^k a)/dp0 = k tf^k a + tf^k da/dp0."""
    out = a * tf**power
    if out.shape[0] > 1:
        out[1] += power * out[0]
    return out


def _unwrapped_heading(V: np.ndarray, psi0: float) -> np.ndarray:
    """Eq. (38)'s heading atan2(v_y, v_x) of the water-relative velocities V (n, 2), unwrapped
    along the nodes, on the branch of psi0 at the start."""
    psi = np.arctan2(V[:, 1], V[:, 0])
    step = np.diff(psi)
    step -= (2.0 * np.pi) * np.round(step / (2.0 * np.pi))
    psi[1:] = psi[0] + np.cumsum(step)
    return psi + 2.0 * np.pi * np.round((psi0 - psi[0]) / (2.0 * np.pi))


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
        self._Mdense = _basis(np.linspace(0.0, 1.0, dense), 0) @ self._Ainv  # (Nd, 8): BCs -> path
        self._phi2_ends = np.array([[p.deriv(2)(0.0), p.deriv(2)(1.0)] for p in phis])  # (K, 2)
        self._phi_int = np.array([p.integ()(1.0) for p in phis])  # (K,)
        self._dc = np.zeros((self.n_params, n_speed))  # dc/dp but for dc_0/dp_0 (it depends on tau_f)
        for k in range(1, n_speed):
            self._dc[4 + k, k], self._dc[4 + k, 0] = 1.0, -self._phi_int[k] / self._phi_int[0]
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
        dist = max(float(np.linalg.norm(xf[:3] - x0[:3])), 1.0)
        drhs = np.zeros((self.n_params, 8, 3))  # Eq. (55)'s right-hand side: d/dp of the jerk rows
        drhs[1, 6], drhs[2, 6], drhs[3, 7], drhs[4, 7] = dist * e0, dist * ez, dist * ef, dist * ez
        self._bc = {
            "x0": x0,
            "xf": xf,
            "psi0": psi0,
            "psi_target": psi0 + wrap_angle(psif - psi0),
            "v0": u0 * e0 + w0 * ez + cur,
            "vf": uf * ef + cur,
            "a0": du0 * e0 + u0 * r0 * n0 + dw0 * ez,
            "j_n0": (u0 * dr0 + 2.0 * du0 * r0) * n0,  # cross-track jerk fixed by the T_r BC
            "drhs": drhs,
            "inv_bounds": 1.0 / np.array([lim.Tu_max, lim.Tw_max, lim.Tr_max, lim.r_max])[:, None],
        }
        self._bc_problem = problem
        return self._bc

    def _grid(self, s: np.ndarray) -> tuple:
        """At arc points s: Eq. (51)'s orders 0-3 mapped from the BCs, (4n, 8) = basis @ A^-1 of
        Eq. (55), and the speed basis with its two derivatives and its integral, (K, 4n)."""
        s = np.asarray(s, dtype=float)
        M = np.vstack([_basis(s, k) for k in range(4)]) @ self._Ainv
        phi = np.array([np.concatenate([p(s), p.deriv(1)(s), p.deriv(2)(s), p.integ()(s)]) for p in self._phis])
        return s, M, phi

    def _speed(self, problem: Problem, p: np.ndarray, rows: int, phi: np.ndarray, s: np.ndarray):
        """tau_f, the speed-basis coefficients c (jet, (R, K)) with c_0 solved so that the
        arrival time is T, and g = dt/ds = tau_f sigma with its first two derivatives and
        t = tau_f (s + integral of sigma - 1): a jet (R, 4, n) of [g, g', g'', t]; and sigma."""
        T = problem.T
        tf = T * math.exp(p[0])
        c = np.zeros((rows, self.n_speed))
        c[0, 1:] = p[5:]
        c[0, 0] = (T / tf - 1.0 - c[0, 1:] @ self._phi_int[1:]) / self._phi_int[0]
        if rows > 1:
            c[1:] = self._dc
            c[1, 0] = -T / tf / self._phi_int[0]
        S = (c @ phi).reshape(rows, 4, s.size)
        S[0, 0] += 1.0
        sigma = S[:, 0].copy()
        S[0, 3] += s
        return tf, c, _times_tf(S, tf), sigma

    def _path(self, bc: dict, p: np.ndarray, tf: float, c: np.ndarray, M: np.ndarray) -> np.ndarray:
        """Eq. (55)'s right-hand side (jet (R, 8, 3)) from the BCs, the end jerks and tau_f, and
        the output vector with its first three derivatives in s at the grid, (R, 4, n, 3)."""
        rows = c.shape[0]
        rhs = np.zeros((rows, 8, 3))
        if rows > 1:
            rhs[1:] = bc["drhs"]
            rhs[1, 2], rhs[1, 3], rhs[1, 4], rhs[1, 6] = tf * bc["v0"], tf * bc["vf"], 2.0 * tf**2 * bc["a0"], 3.0 * tf**3 * bc["j_n0"]
        rhs[0, 0], rhs[0, 1] = bc["x0"][:3], bc["xf"][:3]
        rhs[0, 2], rhs[0, 3], rhs[0, 4] = tf * bc["v0"], tf * bc["vf"], tf**2 * bc["a0"]
        rhs[0, 6] = p[1] * bc["drhs"][1, 6] + p[2] * bc["drhs"][2, 6] + tf**3 * bc["j_n0"]
        rhs[0, 7] = p[3] * bc["drhs"][3, 7] + p[4] * bc["drhs"][4, 7]
        # the virtual jerks carry tau_f sigma'' times the end velocity (chain rule of Eq. 44)
        ends = _times_tf(c @ self._phi2_ends, tf)
        rhs[:, 6] += ends[:, :1] * bc["v0"]
        rhs[:, 7] += ends[:, 1:] * bc["vf"]
        return rhs

    def evaluate(
        self, problem: Problem, p: np.ndarray, s: np.ndarray | None = None, weight: float = _PENALTY_WEIGHT,
        full: bool = True, jac: bool = False,
    ) -> dict:
        """States, controls, times, J and penalties for the parameter vector p.

        By default at the N nodes; `s` gives other points of the arc in [0, 1] (J and the
        penalties then use those points). Every array is a jet (guidance/jet.py): row 0 is
        the value and, with `jac=True`, row 1 + j its derivative with respect to p[j];
        "jacobian" is then the residuals' (m, P). `full=False` returns only the residuals
        and the penalty (and the Jacobian).
        """
        p = np.asarray(p, dtype=float).ravel()
        rows = 1 + p.size if jac else 1
        s, M, phi = self._node_grid if s is None else self._grid(s)
        bc = self._boundary(problem)
        tf, c, G, sigma = self._speed(problem, p, rows, phi, s)
        rhs = self._path(bc, p, tf, c, M)
        X = (M @ rhs).reshape(rows, 4, s.size, 3)
        t = G[:, 3]
        states, controls = self._inverse_dynamics(problem, bc, X, G)
        residuals, J, pen = self._residuals(problem, bc, t, sigma, states, controls, rhs, weight)
        out = {"residuals": residuals, "penalty": pen}
        if jac:
            out["jacobian"] = residuals[1:].T
        if full:
            out.update(t=t, states=states, controls=controls, J=J, sigma=sigma, tau_f=tf)
        return out

    def _inverse_dynamics(self, problem: Problem, bc: dict, X: np.ndarray, G: np.ndarray):
        """Virtual -> physical derivatives (Eq. 44 to third order, g = dt/ds), then Eqs. (38)-(40).

        Returns jets of the states (R, n, 7) and the controls (R, n, 3)."""
        ig = jet.inv(G[:, 0])[..., None]
        r1 = jet.mul(G[:, 1, :, None], ig)
        X1, X2, X3 = X[:, 1], X[:, 2], X[:, 3]
        vel = jet.mul(X1, ig)
        ig2 = jet.mul(ig, ig)
        W = X2 - jet.mul(X1, r1)
        acc = jet.mul(W, ig2)
        h = slice(0, 2)
        jerk = jet.mul(X3[..., h] - 3.0 * jet.mul(W[..., h], r1) - jet.mul(X1[..., h], jet.mul(G[:, 2, :, None], ig)), jet.mul(ig2, ig))
        V = vel[..., h].copy()  # the water-relative horizontal velocity
        V[0] -= problem.current
        w, dw = vel[..., 2], acc[..., 2]
        u2 = jet.dot(V, V)
        iu2 = jet.inv(u2)
        u = jet.sqrt(u2)
        iu = jet.mul(u, iu2)
        du = jet.mul(jet.dot(V, acc[..., h]), iu)
        r = jet.mul(jet.cross2(V, acc[..., h]), iu2)
        dr = jet.mul(jet.cross2(V, jerk), iu2) - 2.0 * jet.mul(jet.mul(r, du), iu)
        psi = np.empty_like(u)
        psi[0] = _unwrapped_heading(V[0], bc["psi0"])
        psi[1:] = (V[:1, :, 0] * V[1:, :, 1] - V[:1, :, 1] * V[1:, :, 0]) * iu2[:1]
        m = problem.model
        drag = [jet.chain(v, d, k) for v, d, k in zip((u, w, r), m.drag(u[:1], w[:1], r[:1]), m.drag_slopes(u[:1], w[:1], r[:1]))]
        controls = np.stack([m.m * du - drag[0], m.m * dw - drag[1], m.Iz * dr - drag[2]], axis=-1)
        states = np.stack([X[:, 0, :, 0], X[:, 0, :, 1], X[:, 0, :, 2], psi, u, w, r], axis=-1)
        return states, controls

    def _residuals(self, problem, bc, t, sigma, states, controls, rhs, weight):
        """Eq. (65)-(66) as residuals: J = the sum of squares of the control residuals
        (trapezoid weights), and each penalty term is a squared residual. Jets (R, m)."""
        lim, rv = problem.limits, problem.vehicle_radius
        dt = np.diff(t, axis=1)
        wts = np.zeros_like(t)
        wts[:, :-1] += 0.5 * dt
        wts[:, 1:] += 0.5 * dt
        scale = jet.sqrt(jet.relu(wts) / (problem.T * lim.Tu_max**2))
        Tk = np.moveaxis(controls, -1, 1)  # (R, 3, n)
        z, u, r = states[..., 2], states[..., 4], states[..., 6]
        bounded = np.concatenate([Tk, r[:, None]], axis=1)  # (13)-(14)
        pens = [
            jet.relu(jet.affine(jet.absolute(bounded), bc["inv_bounds"], -1.0)).reshape(t.shape[0], -1),
            jet.relu(jet.affine(sigma, -1.0, _SIGMA_MIN)),
            jet.relu(jet.affine(u, -1.0 / _U_MIN, 1.0)),
            jet.affine(states[:, -1:, 3], 1.0, -bc["psi_target"]),
            jet.relu(jet.affine(z, -1.0 / rv, 1.0)),
        ]
        if math.isfinite(lim.z_max):
            pens.append(jet.relu(jet.affine(z, 1.0 / rv, 1.0 - lim.z_max / rv)))
        if problem.obstacles:
            Xd = self._Mdense @ rhs
            for ob in problem.obstacles:
                d = jet.sqrt(jet.dot(*(2 * [jet.affine(Xd, 1.0, -np.asarray(ob.center))])))
                pens.append(jet.relu(jet.affine(d, -1.0 / (ob.radius + rv), 1.0)))
        if self.rate_limit:
            rate = jet.mul(np.diff(Tk, axis=-1), jet.inv(dt)[:, None])
            pens.append(jet.relu(jet.affine(jet.absolute(rate), 1.0 / lim.dT_max, -1.0)).reshape(t.shape[0], -1))
        control_res = jet.mul(Tk, scale[:, None]).reshape(t.shape[0], -1)
        penalty_res = np.concatenate(pens, axis=1)
        J, pen = float(control_res[0] @ control_res[0]), float(penalty_res[0] @ penalty_res[0])
        return np.concatenate([control_res, math.sqrt(weight) * penalty_res], axis=1), J, pen

    def _optimise(self, problem: Problem, p0: np.ndarray, maxiter: int, tol: float, weight: float):
        """scipy's trust-region least squares with the exact Jacobian, computed with the
        residuals in one pass (jets) and handed on when the optimiser asks for it."""
        lo, hi = np.array(self.bounds).T
        last = {}

        def fun(p):
            ev = self.evaluate(problem, p, weight=weight, full=False, jac=True)
            f, J = ev["residuals"][0], ev["jacobian"]
            bad = ~np.isfinite(f)
            if bad.any():
                f, J = np.where(bad, 1.0e6, f), np.where(bad[:, None] | ~np.isfinite(J), 0.0, J)
            last["p"], last["J"] = p.copy(), J
            return f

        def jac(p):
            if not np.array_equal(last.get("p"), p):
                fun(p)
            return last["J"]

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
        start = time.process_time()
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
            if self.evaluate(problem, best.x)["penalty"] < _FEASIBLE:
                break  # the next start is only a fallback for an infeasible first one
        ev = self.evaluate(problem, best.x)
        cpu = time.process_time() - start
        penalty = float(ev["penalty"])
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
                "tau_f": float(ev["tau_f"]),
                "evaluations": int(nfev),
                # the paper's Fig. 15: virtual arc and speed factor lambda = dtau/dt at the nodes
                "tau": (self._node_grid[0] * float(ev["tau_f"])).tolist(),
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
