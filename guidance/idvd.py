"""IDVD: inverse dynamics in the virtual domain, the paper's real-time generator (Sec. 4).

The output vector [x, y, z] is Eq. (51) over the scaled virtual arc s = tau/tau_f in
[0, 1]: five monomials beyond the constant plus sin(pi s), sin(2 pi s). Its eight
coefficients per axis come from the boundary conditions up to the third derivative
(Eq. 55, solved with one factorisation made at set-up). The free parameters are tau_f,
the end jerks and the speed-factor coefficients; everything else follows by inverse
dynamics, Eqs. (38)-(48), with analytic chain-rule derivatives.

Evaluation: Eq. (55)'s right-hand side is linear in a handful of features of the
parameters (1, tau_f^k, the jerks, tau_f c_k, c_k), and the basis is fixed, so the path,
its s-derivatives, dt/ds and t at the nodes are one matrix product with a matrix built
once per problem. The inverse dynamics work on the horizontal velocity as a complex number
(see `_inverse_dynamics`). Every quantity carries its derivatives with respect to the
parameters (forward mode, guidance/jet.py), so the residuals come with their exact
Jacobian in one pass, at about 1.5 times the cost of the residuals alone.

Cost with many no-fly zones (sonar zones found in flight, sim/lookout.py: 2-12 on a
hazards run, 30 and more where a net is seen closely). Eq. (15) is checked on 160 points
along the path; one residual per zone and point made 160 Z residuals (1800-5000 with a
sonar's zones, nearly all zero), which every evaluation formed and every solver step
multiplied (J^T J, J^T f), so an evaluation with 30 zones cost twice a zone-free one and
the re-plan budget, a count of evaluations (sim/plan_manager.py), stood for ever more CPU.
Decision: one residual per point, the root of the sum over the zones of the squared
intrusions (`_clearances`): the penalty, its gradient and the feasibility test are those
of one residual per zone and point, the Gauss-Newton model differs only at points inside
two zones at once, and the residual count no longer grows with the zones; the distances
of every zone and point are formed at once, coordinates outermost (loops along the 160
points). Zone-free problems do not reach this code: their numbers are unchanged bit for
bit. Measured (`python benchmarks/bench_hazards.py --evaluations`: one evaluation with
its Jacobian at N = 50, CPU, least of 15 rounds; this code and the one before run
alternately, load 6.5 on the 2-core host): with 0, 4, 8, 15, 30, 60 zones 0.15, 0.21,
0.21, 0.23, 0.26, 0.32 ms (before: 0.15, 0.21-0.23, 0.22-0.27, 0.30, 0.39-0.42, 0.61);
a solve's CPU per evaluation, the solver's steps included, 0.43-0.57 ms with 4-60 zones
(before 0.49-1.40 ms).

The re-plan budget stays a count of evaluations (weighed against a budget in work units
that scale with each evaluation's cost, evaluations x residuals, say): with the residual
count fixed, an evaluation with 30 zones costs 1.2 times one with 4-8 (it was 1.6-1.9 times;
six zones are the count's calibration point, sim/plan_manager.py), so the count is an
honest proxy of CPU again up to a few tens of zones; units would also have moved the budget
of every zoned re-plan (online's six charted zones) for that difference. Zones are not
pruned before a problem is posed: a zone far from the path now costs its distances alone
(about 2 us an evaluation), and a pruned problem would need the plan checked again against
the zones left out; the sonar's zones are merged where they are made (sim/hazard_map.py).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Legendre, Polynomial
from scipy.linalg import lu_factor, lu_solve

from . import jet, levmar
from .planners import PlannerSpec, register
from .problem import STATE_NAMES, Problem, performance_index, wrap_angle
from .trajectory import Trajectory

_PENALTY_WEIGHT = 1.0e4
_SCHEDULE = (0.1, _PENALTY_WEIGHT)  # the penalty weight's continuation (module docstring)
# With the rate bound the penalty landscape is flat and kinked; a finer continuation
# (each stage warm-starting the next) finds markedly better minima.
_RATE_SCHEDULE = (1.0e-1, 1.0e0, 1.0e1, 1.0e2, 1.0e3, 1.0e4)
_SIGMA_MIN = 0.25  # smallest allowed dt/dtau relative to its end value
_U_MIN = 0.05  # m/s: heading is undefined at zero speed through the water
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


def _heading(V: np.ndarray, psi0: float) -> np.ndarray:
    """Eq. (38)'s heading atan2(v_y, v_x), a jet, from the jet of the water-relative velocities
    V = v_x + i v_y: unwrapped along the nodes (each step the turn from one node to the next,
    in (-pi, pi]) on the branch of psi0 at the start; its tangents are Im(dV / V)."""
    psi = np.empty(V.shape)
    psi[1:] = (V[1:] / V[:1]).imag
    psi[0, 0] = np.angle(V[0, 0])
    psi[0, 0] += 2.0 * np.pi * round((psi0 - psi[0, 0]) / (2.0 * np.pi))
    np.cumsum(_turns(V[0]), out=psi[0, 1:])
    psi[0, 1:] += psi[0, 0]
    return psi


def _turns(V: np.ndarray) -> np.ndarray:
    """The heading change from each node to the next, in (-pi, pi], of velocities V = v_x + i v_y."""
    return np.angle(V[1:] * V[:-1].conj())


@dataclass
class _Search:
    """Where an IDVD solve is (IDVD.solve): the starting points, the one being worked on and
    the index of its penalty weight, where its last finished weight ended, the solver's
    state in a weight a budget cut short, and the best finished start and the latest
    result of the one in progress, each as (rank, levmar result, evaluation)."""

    starts: list
    start: int = 0
    weight: int = 0
    point: np.ndarray | None = None
    lm: levmar.State | None = None
    best: tuple | None = None
    latest: tuple | None = None
    finished: bool = False

    def advance(self, res: levmar.Result, ev: dict, cut: bool, last_weight: bool) -> None:
        """After one weight's optimisation: resumed if `cut`, else the next weight, or the
        start ranked when it was its last; the starts after a feasible one are not tried."""
        rank = (not ev["penalty"] < _FEASIBLE, ev["J"] + _PENALTY_WEIGHT * ev["penalty"])
        self.latest = (rank, res, ev)
        if cut:
            self.lm = res.state
            return
        self.lm, self.point = None, res.x
        if not last_weight:
            self.weight += 1
            return
        if self.best is None or rank < self.best[0]:
            self.best = self.latest
        self.start, self.weight, self.point, self.latest = self.start + 1, 0, None, None
        self.finished = not rank[0] or self.start == len(self.starts)

    def result(self) -> tuple:
        """The best so far: of the finished starts and the one in progress."""
        options = [c for c in (self.best, self.latest) if c is not None]
        return min(options, key=lambda c: c[0])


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
        self._Ainv = lu_solve(lu_factor(boundary_matrix()), np.eye(8))
        self._phis = _speed_basis(n_speed)
        self._phi_int = np.array([p.integ()(1.0) for p in self._phis])  # (K,)
        self._features_constant = np.zeros((1 + self.n_params, 8 + 2 * n_speed))
        self._features_constant[2:6, 4:8] = np.eye(4)  # d(jerk parameters)/dp
        for k in range(1, n_speed):  # dc/dp_{4+k}: c_k itself and c_0 through the arrival time
            self._features_constant[5 + k, 8 + n_speed + k] = 1.0
            self._features_constant[5 + k, 8 + n_speed] = -self._phi_int[k] / self._phi_int[0]
        self._phi2_ends = np.array([[p.deriv(2)(0.0), p.deriv(2)(1.0)] for p in self._phis])  # (K, 2)
        self._s = np.linspace(0.0, 1.0, nodes)  # Eqs. (60)-(61): even in the virtual arc
        self._grid_nodes = self._grid(self._s)
        self._path_dense = _basis(np.linspace(0.0, 1.0, dense), 0) @ self._Ainv  # where the no-fly zones are checked
        self._cache: tuple = (None, None, None)  # (problem, boundary data, node map)
        self.bounds = [(math.log(0.02), math.log(3.0))] + [(-100.0, 100.0)] * 4 + [(-20.0, 20.0)] * (n_speed - 1)

    # ------------------------------------------------------------------ evaluation
    # Everything up to the inverse dynamics is linear in the features
    #   F = [1, tau_f, tau_f^2, tau_f^3, p_1..p_4, tau_f c_0..tau_f c_{K-1}, c_0..c_{K-1}],
    # so the path, its s-derivatives, dt/ds and t at the nodes are one matrix product F @ W.
    def _features(self, problem: Problem, p: np.ndarray, rows: int) -> tuple[float, np.ndarray]:
        """tau_f and the feature jet F (R, 8 + 2K); c_0 is solved so that the arrival time is T."""
        K, T, integral = self.n_speed, problem.T, self._phi_int
        tf = T * math.exp(p[0])
        F = self._features_constant[:rows].copy()  # the derivatives that do not depend on p
        c = F[:, 8 + K :]
        c[0, 1:] = p[5:]
        c[0, 0] = (T / tf - 1.0 - p[5:] @ integral[1:]) / integral[0]
        F[0, :8] = 1.0, tf, tf * tf, tf**3, p[1], p[2], p[3], p[4]
        if rows > 1:
            c[1, 0] = -T / tf / integral[0]
            F[1, 1:4] = tf, 2.0 * tf * tf, 3.0 * tf**3
        F[:, 8 : 8 + K] = tf * c
        if rows > 1:
            F[1, 8 : 8 + K] += tf * c[0]
        return tf, F

    def _boundary(self, problem: Problem) -> dict:
        """The problem's boundary data, Eqs. (5)-(12), and Eq. (55)'s right-hand side as a linear
        map of the features, B (8 + 2K, 8, 3) (rows in Eq. 55's order)."""
        m, K = problem.model, self.n_speed
        x0, xf = np.asarray(problem.x0, dtype=float), np.asarray(problem.xf, dtype=float)
        psi0, u0, w0, r0 = x0[3:]
        psif, uf = xf[3], xf[4]
        du0, dw0, dr0 = m.accelerations(u0, w0, r0, *problem.controls0)
        e0, n0 = np.array([math.cos(psi0), math.sin(psi0), 0.0]), np.array([-math.sin(psi0), math.cos(psi0), 0.0])
        ef, ez = np.array([math.cos(psif), math.sin(psif), 0.0]), np.array([0.0, 0.0, 1.0])
        cur = np.array([*problem.current, 0.0])
        dist = max(float(np.linalg.norm(xf[:3] - x0[:3])), 1.0)
        v0, vf = u0 * e0 + w0 * ez + cur, uf * ef + cur
        B = np.zeros((8 + 2 * K, 8, 3))
        B[0, 0], B[0, 1] = x0[:3], xf[:3]  # positions
        B[1, 2], B[1, 3] = v0, vf  # velocities in s: tau_f v (sigma = 1 at the ends, Eq. 57)
        B[2, 4] = du0 * e0 + u0 * r0 * n0 + dw0 * ez  # tau_f^2 a0; a_f = 0 (Eq. 12)
        B[3, 6] = (u0 * dr0 + 2.0 * du0 * r0) * n0  # tau_f^3 times the cross-track jerk fixed by T_r
        B[4, 6], B[5, 6], B[6, 7], B[7, 7] = dist * e0, dist * ez, dist * ef, dist * ez  # free jerks
        for k, (start, end) in enumerate(self._phi2_ends):  # the virtual jerks carry tau_f sigma'' v (Eq. 44)
            B[8 + k, 6], B[8 + k, 7] = start * v0, end * vf
        lim, rv = problem.limits, problem.vehicle_radius
        scale = [1 / lim.Tu_max, 1 / lim.Tw_max, 1 / lim.Tr_max, 1 / lim.r_max, -1.0, -1.0 / _U_MIN, -1.0 / rv, 1.0 / rv]
        offset = [-1.0, -1.0, -1.0, -1.0, _SIGMA_MIN, 1.0, 1.0, 1.0 - lim.z_max / rv]
        keep = 8 if math.isfinite(lim.z_max) else 7
        return {
            "B": B,
            "drag": (*(c[:, None] for c in m.drag_coefficients()), np.array([m.m, m.m, m.Iz])[:, None]),
            "psi0": psi0,
            "psi_target": psi0 + wrap_angle(psif - psi0),
            "scale": np.array(scale[:keep])[:, None],  # (13)-(14), sigma >= SIGMA_MIN, u >= U_MIN, z in (0, z_max)
            "offset": np.array(offset[:keep])[:, None],
        }

    def _grid(self, s: np.ndarray) -> tuple:
        """What the map F -> W needs of the arc points s and no problem: Eq. (51)'s orders 0-3
        from the BCs (basis @ A^-1 of Eq. 55), (4 n, 8), and the columns of g, g', g'', t,
        sigma and the trapezoid weights of t, (8 + 2K, 6 n)."""
        n, nf, K = s.size, 8 + 2 * self.n_speed, self.n_speed
        path = np.vstack([_basis(s, k) for k in range(4)]) @ self._Ainv
        phi = np.array([[p(s), p.deriv(1)(s), p.deriv(2)(s), p.integ()(s)] for p in self._phis])  # (K, 4, n)
        speed = np.zeros((nf, 6, n))  # g = tau_f sigma, g', g'', t, sigma, weights
        speed[1, 0], speed[1, 3], speed[8 : 8 + K, :4] = 1.0, s, phi
        speed[0, 4], speed[8 + K :, 4] = 1.0, phi[:, 0]
        dt = np.diff(speed[:, 3], axis=-1)
        speed[:, 5, :-1] += 0.5 * dt
        speed[:, 5, 1:] += 0.5 * dt
        return path, speed

    def _map(self, problem: Problem, bc: dict, grid: tuple) -> np.ndarray:
        """W (8 + 2K, 17 n): F @ W holds, at the grid's arc points, x + iy, V, V', V'' (complex,
        real and imaginary parts interleaved), z, z', z'', g, g', g'', t, sigma and the
        trapezoid weights of t; V = (x' - c_x g) + i (y' - c_y g) and g = dt/ds = tau_f sigma."""
        path, speed = grid
        nf, n = speed.shape[0], speed.shape[2]
        X = (path @ bc["B"]).reshape(nf, 4, n, 3)
        H = X[..., 0] + 1j * X[..., 1]
        H[:, 1:] -= complex(*problem.current) * speed[:, :3]
        return np.concatenate([H.reshape(nf, -1).view(float), X[:, :3, :, 2].reshape(nf, -1), speed.reshape(nf, -1)], axis=1)

    def _prepared(self, problem: Problem) -> tuple[dict, np.ndarray]:
        """The boundary data and the node map of `problem`, built once per problem."""
        if self._cache[0] is not problem:
            bc = self._boundary(problem)
            self._cache = (problem, bc, self._map(problem, bc, self._grid_nodes))
        return self._cache[1], self._cache[2]

    def evaluate(
        self,
        problem: Problem,
        p: np.ndarray,
        s: np.ndarray | None = None,
        weight: float = _PENALTY_WEIGHT,
        full: bool = True,
        jac: bool = False,
    ) -> dict:
        """States, controls, times, J and penalties for the parameter vector p.

        By default at the N nodes; `s` gives other points of the arc in [0, 1] (J and the
        penalties then use those points). Every array is a jet (guidance/jet.py): row 0 is
        the value and, with `jac=True`, row 1 + j its derivative with respect to p[j];
        "jacobian" is then the residuals' (m, P). `full=False` leaves out the states and
        controls (the heading is formed for them alone).
        """
        p = np.asarray(p, dtype=float).ravel()
        bc, W = self._prepared(problem)
        if s is not None:
            s = np.asarray(s, dtype=float)
            W = self._map(problem, bc, self._grid(s))
        n = self.nodes if s is None else s.size
        tf, F = self._features(problem, p, 1 + p.size if jac else 1)
        rows = F.shape[0]
        Y = F @ W
        H = Y[:, : 8 * n].view(complex).reshape(rows, 4, n)  # x + iy, V, V', V''
        Y = Y[:, 8 * n :].reshape(rows, 9, n)  # z, z', z'', g, g', g'', t, sigma, weights
        q = self._inverse_dynamics(bc, H, Y[:, 0:3], Y[:, 3:6])
        q["x"], q["y"], q["sigma"] = H[:, 0].real, H[:, 0].imag, Y[:, 7]
        residuals, J, pen = self._residuals(problem, bc, Y[:, 6], Y[:, 8], q, F, weight)
        out = {"residuals": residuals, "penalty": pen, "J": J, "t": Y[:, 6], "sigma": q["sigma"], "tau_f": tf, "_q": q}
        if jac:
            out["jacobian"] = residuals[1:].T
        if full:
            out.update(self._states_and_controls(bc, q))
        return out

    @staticmethod
    def _states_and_controls(bc: dict, q: dict) -> dict:
        """The state jets (R, n, 7) and the control jets (R, n, 3) of an evaluation."""
        q = dict(q, psi=_heading(q["V"], bc["psi0"]))
        return {"states": np.stack([q[k] for k in STATE_NAMES], axis=-1), "controls": q["T"].transpose(0, 2, 1)}

    def _inverse_dynamics(self, bc: dict, H: np.ndarray, Z: np.ndarray, G: np.ndarray) -> dict:
        """Eqs. (38)-(48): states and controls (jets) from the path's s-derivatives and g = dt/ds.

        The horizontal water-relative velocity in s-units is the complex number
        V = (x' - c_x g) + i (y' - c_y g) = g u exp(i psi) (H[:, 1]); its logarithmic derivatives
        give the speed and turn rates in s: V'/V = (g u)'/(g u) + i psi' and
        Im(V''/V) = psi'' + 2 Re(V'/V) psi'. With the chain rule of Eq. (44) (d/dt = d/ds / g):
        (u, w, r) = (|V|, z', psi') / g and (du, dw, dr)/dt = ((|V| Re(V'/V), z'', psi'') - g' (u, w, r)) / g^2,
        Eqs. (38)-(40) without forming the Cartesian accelerations and jerks.
        """
        g, g1 = G[:, 0:1], G[:, 1:2]
        ig = jet.inv(g)
        V = H[:, 1]
        iV = jet.inv(V)
        q = jet.mul(H[:, 2:4], iV[:, None])  # V'/V, V''/V
        gu = jet.chain((V * iV[:1]).real, np.abs(V[0]), np.abs(V[0]))  # |V|: d|V| = |V| Re(dV / V)
        first, second = np.empty((2, *V.shape[:1], 3, V.shape[1]))  # (g u, z', psi') and their s-derivatives
        first[:, 0], first[:, 1], first[:, 2] = gu, Z[:, 1], q[:, 0].imag
        second[:, 0], second[:, 1] = jet.mul(gu, q[:, 0].real), Z[:, 2]
        second[:, 2] = q[:, 1].imag - 2.0 * jet.mul(q[:, 0].real, q[:, 0].imag)
        uwr = jet.mul(first, ig)
        acc = jet.mul(second - jet.mul(uwr, g1), jet.mul(ig, ig))
        lin, quad, inertia = bc["drag"]
        speed = np.abs(uwr[:1])
        drag = jet.chain(uwr, (lin + quad * speed) * uwr[:1], lin + 2.0 * quad * speed)  # Eqs. (3)-(4)
        T = inertia * acc - drag  # Eq. (40)
        return {"V": V, "z": Z[:, 0], "u": uwr[:, 0], "w": uwr[:, 1], "r": uwr[:, 2], "T": T, "Tu": T[:, 0], "Tw": T[:, 1], "Tr": T[:, 2]}

    def _residuals(self, problem: Problem, bc: dict, t: np.ndarray, wts: np.ndarray, q: dict, F: np.ndarray, weight: float):
        """Eqs. (65)-(66) as residuals (jets (R, m)): J = the sum of squares of the control
        residuals (trapezoid weights `wts` of the times t), each penalty term a squared residual."""
        lim, rows, T = problem.limits, t.shape[0], q["T"]
        scale = jet.sqrt(jet.relu(wts) * (1.0 / (problem.T * lim.Tu_max**2)))
        control_res = jet.mul(T, scale[:, None]).reshape(rows, -1)
        bounded = np.empty((rows, bc["scale"].shape[0], t.shape[1]))
        bounded[:, :3], bounded[:, 3] = jet.absolute(T), jet.absolute(q["r"])
        bounded[:, 4], bounded[:, 5], bounded[:, 6:] = q["sigma"], q["u"], q["z"][:, None]
        pens = [
            jet.relu(jet.affine(bounded, bc["scale"], bc["offset"])).reshape(rows, -1),
            self._heading_miss(bc, q["V"]),
        ]
        if problem.obstacles:
            pens.append(self._clearances(problem, bc, F))
        if self.rate_limit:
            rate = jet.mul(T[..., 1:] - T[..., :-1], jet.inv(t[:, 1:] - t[:, :-1])[:, None])
            pens.append(jet.relu(jet.affine(jet.absolute(rate), 1.0 / lim.dT_max, -1.0)).reshape(rows, -1))
        penalty_res = np.concatenate(pens, axis=1)
        J, pen = float(control_res[0] @ control_res[0]), float(penalty_res[0] @ penalty_res[0])
        return np.concatenate([control_res, math.sqrt(weight) * penalty_res], axis=1), J, pen

    @staticmethod
    def _heading_miss(bc: dict, V: np.ndarray) -> np.ndarray:
        """The heading BC the short way round, psi_N - (psi_0 + wrap(psi_f - psi_0)), a jet (R, 1).

        The path leaves along psi_0 and arrives along psi_f by construction (the end velocities
        of Eq. 55), so the miss is a whole number of turns (rounded to it) and its derivatives
        are zero; the total turn is the sum of the node-to-node turns."""
        out = np.zeros((V.shape[0], 1))
        miss = bc["psi0"] + float(_turns(V[0]).sum()) - bc["psi_target"]
        out[0] = 2.0 * math.pi * round(miss / (2.0 * math.pi))
        return out

    def _clearances(self, problem: Problem, bc: dict, F: np.ndarray) -> np.ndarray:
        """Eq. (15) on a dense grid along the path: at each grid point the intrusions into
        every no-fly zone inflated by the vehicle radius, a_z = max(0, 1 - |x - c_z| / R_z),
        as one residual sqrt(sum_z a_z^2), jets (R, dense points). Its square is the sum of
        the squared intrusions, so the penalty, its gradient and the feasibility test are
        those of one residual per zone and point; only where zones overlap does the
        Gauss-Newton model differ (rank one at the point instead of one per zone). Why one
        per point: the residual count stays 160 whatever the zone count (a sonar's 10-30
        zones made it 1800-5000, most of them zero, and every evaluation and solver step
        paid for them: module docstring). Only the intruding points need derivatives."""
        if "dense" not in bc:  # coordinates before points, so that the loops below run along the points
            nf = F.shape[1]
            bc["dense"] = (self._path_dense @ bc["B"]).reshape(nf, -1, 3).transpose(0, 2, 1).reshape(nf, -1)  # (8 + 2K, 3 Nd)
            bc["zones"] = np.array([ob.center for ob in problem.obstacles], dtype=float)[:, :, None]  # (Z, 3, 1)
            bc["reach"] = 1.0 / np.array([[ob.radius + problem.vehicle_radius] for ob in problem.obstacles])  # (Z, 1): 1 / R
        X = (F @ bc["dense"]).reshape(F.shape[0], 3, -1)  # (R, 3, Nd)
        d = X[0] - bc["zones"]  # (Z, 3, Nd)
        dist = np.sqrt(np.einsum("zkn,zkn->zn", d, d))
        a = np.maximum(1.0 - dist * bc["reach"], 0.0)  # (Z, Nd)
        out = np.empty((F.shape[0], X.shape[2]))
        out[0] = np.sqrt(np.einsum("zn,zn->n", a, a))
        if not out[0].any():
            out[1:] = 0.0
            return out
        # d sqrt(sum a^2) = sum_z a_z da_z / sqrt(sum a^2), da_z = -(d_z . dx) / (|d_z| R_z) where a_z > 0
        scale = np.divide(bc["reach"], dist * out[0], out=np.zeros_like(dist), where=a > 0.0)
        pull = np.einsum("zn,zkn->kn", a * scale, d)
        out[1:] = -np.einsum("rkn,kn->rn", X[1:], pull)
        return out

    def _optimise(self, problem: Problem, p0: np.ndarray, maxiter: int, tol: float, weight: float, deadline: float | None, resume: levmar.State | None):
        """Least squares on the residuals with their exact Jacobian (guidance/levmar.py), or
        the rest of one its budget stopped (`resume`); returns the solver's result and the
        evaluation at its point (kept from the solve, not redone)."""
        seen = {} if resume is None else {resume.x.tobytes(): resume.ev}

        def fun(p):
            ev = seen[p.tobytes()] = self.evaluate(problem, p, weight=weight, full=False, jac=True)
            return ev["residuals"][0], ev["residuals"][1:]

        lo, hi = np.array(self.bounds).T
        res = levmar.solve(fun, p0, lo, hi, max_nfev=maxiter, ftol=tol, xtol=tol, gtol=tol, deadline=deadline, state=resume)
        ev = seen[res.x.tobytes()]
        assert res.state is not None
        res.state.ev = ev  # the evaluation at the point, for a resumption
        return res, ev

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

    def solve(
        self,
        problem: Problem,
        warm: Trajectory | None = None,
        maxiter: int = 200,
        tol: float = 3e-5,
        deadline_s: float | None = None,
        max_evaluations: int | None = None,
        resume: _Search | None = None,
    ) -> Trajectory:
        """Optimise the IDVD parameters; `warm` (an earlier IDVD solution) is tried first.

        Starting points are tried in turn until one ends feasible; the best is kept (feasible
        first, then the lowest cost). Two budgets bound a solve, and past either the best
        iterate so far is returned with extras["budget_hit"] True (it can still be feasible):
        `max_evaluations`, the residual-and-Jacobian evaluations of this call (every start
        and penalty weight; a count, so the outcome is the same on every host), and
        `deadline_s`, its CPU time (time.process_time; an option for hardware-in-the-loop
        use: the outcome then depends on the host, and extras["deadline_hit"] says when it
        decided). extras["evaluations"] is the count used. A solve its evaluation budget
        stopped leaves where it was in extras["resume"]; given back as `resume` (with the
        same problem), the solve goes on from there: the start, the penalty weight, and the
        solver's own state (damping, secant term), so a solve cut into slices of any size
        makes the same steps as one left to run (sim/plan_manager.py's anytime re-plans).
        """
        start = time.process_time()
        deadline = None if deadline_s is None else start + deadline_s
        search = resume if resume is not None else _Search(self._starts_with(problem, warm))
        schedule = _RATE_SCHEDULE if self.rate_limit else _SCHEDULE
        tol = min(tol, 1e-6) if self.rate_limit else tol
        left = math.inf if max_evaluations is None else max(int(max_evaluations), 1)
        nfev, stopped, deadline_hit = 0, False, False
        while not stopped and not search.finished:
            lm = search.lm
            p0 = search.point if search.point is not None else search.starts[search.start]
            cap = int(min(maxiter, (0 if lm is None else lm.nfev) + left - nfev))  # the weight's total, its earlier slices included
            res, ev = self._optimise(problem, p0, cap, tol, schedule[search.weight], deadline, lm)
            nfev += res.nfev
            deadline_hit = res.deadline_hit
            stopped = deadline_hit or nfev >= left
            cut = res.message == levmar.BUDGET and res.state is not None and res.state.nfev < maxiter
            # the last weight, or no penalty term is active: a stiffer weight has the same minimum here
            last_weight = search.weight + 1 == len(schedule) or not np.any(res.f[3 * self.nodes :])
            search.advance(res, ev, cut, last_weight or deadline_hit)
        best = search.result()
        traj = self._trajectory(problem, best[1], best[2], nfev, time.process_time() - start)
        traj.extras["budget_hit"] = stopped
        if stopped and not deadline_hit and not search.finished:
            traj.extras["resume"] = search
        return traj

    def _starts_with(self, problem: Problem, warm: Trajectory | None) -> list[np.ndarray]:
        """The starting points: `warm`'s parameters first (an IDVD solution), then the cold ones."""
        starts = self.starts(problem)
        if warm is not None and warm.params is not None and warm.params.size == self.n_params:
            starts.insert(0, np.clip(warm.params, *np.array(self.bounds).T))
        return starts

    def _trajectory(self, problem: Problem, res: levmar.Result, ev: dict, nfev: int, cpu: float) -> Trajectory:
        penalty = ev["penalty"]
        values = self._states_and_controls(self._prepared(problem)[0], {k: v[:1] for k, v in ev["_q"].items()})
        t, states, controls = ev["t"][0], values["states"][0], values["controls"][0]
        feasible = penalty < _FEASIBLE and bool(np.all(np.isfinite(states)))
        status = "feasible" if feasible else f"constraint violation (penalty {penalty:.3g})"
        return Trajectory(
            method=self.name,
            t=t,
            states=states,
            controls=controls,
            J=performance_index(t, controls, problem),
            cpu_time_s=cpu,
            success=feasible,
            status=f"{status}; optimiser: {res.message}",
            params=res.x.copy(),
            extras={
                "tau_f": float(ev["tau_f"]),
                "evaluations": int(nfev),
                "deadline_hit": res.deadline_hit,
                # the paper's Fig. 15: virtual arc and speed factor lambda = dtau/dt at the nodes
                "tau": (self._s * float(ev["tau_f"])).tolist(),
                "speed_factor": (1.0 / ev["sigma"][0]).tolist(),
            },
        )


# min_nodes 5: the speed factor's positivity is penalised at the nodes only, and with few
# nodes the node times can fall out of order (PCHIP refuses them): at 3 nodes on the
# offline and online scenarios; at 4 on 7 of 90 starts perturbed about the three built-in
# scenarios (+-20 m, +-0.5 rad); at 5 on none of the 90 (89 feasible).
register(PlannerSpec("idvd", lambda nodes, problem, cold: IDVD(nodes), 5, "IDVD, the paper's real-time generator (Sec. 4)"))
register(
    PlannerSpec(
        "idvd-rate",
        lambda nodes, problem, cold: IDVD(nodes, rate_limit=True),
        5,
        "IDVD with the 10-state formulation's control-rate bound |dT/dt| <= dT_max as a penalty",
    )
)
