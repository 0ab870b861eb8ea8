"""LGLPS: the Legendre-Gauss-Lobatto pseudospectral benchmark of the paper's Sec. 3.2.

States and controls at N LGL nodes (Eq. 32: -1, the roots of L'_{N-1}, +1), the dynamics
(1)-(4) collocated with the differentiation matrix (Eqs. 33-34), the BCs on the first
and last nodes, J by the LGL quadrature (Eqs. 35-36). Two formulations:
- 7-state: states (1)-(4), controls T_u, T_w, T_r, bounds (13)-(14);
- 10-state: the controls become states (Eq. 24) driven by their rates v, |v| <= dT_max
  (Eq. 25), and the control BCs (11)-(12) hold.
No-fly zones (15), inflated by the vehicle radius, are path constraints at every node.
The NLP is solved by IPOPT through CasADi with exact sparse derivatives (the optional
extra `auvdock[lglps]`). Co-states come from the KKT multipliers of the collocation
constraints divided by the quadrature weights (the LGL costate mapping), with the
paper's sign convention (H of Eq. 17, maximised); the Hamiltonian (17) follows.

Decisions: "N nodes" means N collocation points (polynomial order N - 1), so the
comparison with IDVD is at equal node counts. The heading BC is the short way round,
psi_f' = psi_0 + wrap(psi_f - psi_0), as for IDVD. CasADi's warnings (written through
sys.stderr) are kept off the terminal; a Ctrl-C that CasADi catches inside IPOPT is
raised again as KeyboardInterrupt.
"""

from __future__ import annotations

import contextlib
import io
import time
from collections.abc import Callable

import numpy as np
from numpy.polynomial import legendre

from .errors import FieldError
from .idvd import IDVD
from .interpolate import pchip
from .planners import PlannerSpec, register
from .problem import Problem, wrap_angle
from .trajectory import Trajectory


class MissingExtra(ImportError):
    """CasADi is not installed."""


def _casadi():
    try:
        import casadi
    except ImportError:
        raise MissingExtra("LGLPS needs CasADi: pip install 'auvdock[lglps]'") from None
    return casadi


def lgl_nodes(n: int) -> np.ndarray:
    """Eq. (32): the n LGL nodes on [-1, 1] (order N = n - 1)."""
    order = n - 1
    inner = legendre.Legendre.basis(order).deriv().roots()
    return np.concatenate([[-1.0], np.sort(inner.real), [1.0]])


def lgl_weights(tau: np.ndarray) -> np.ndarray:
    """Eq. (36): w_k = 2 / (N (N + 1) L_N(tau_k)^2)."""
    order = tau.size - 1
    L = legendre.Legendre.basis(order)(tau)
    return 2.0 / (order * (order + 1) * L**2)


def lgl_differentiation(tau: np.ndarray) -> np.ndarray:
    """Eq. (34): the differentiation matrix of the Lagrange basis at the LGL nodes."""
    order = tau.size - 1
    L = legendre.Legendre.basis(order)(tau)
    D = np.zeros((tau.size, tau.size))
    for k in range(tau.size):
        for i in range(tau.size):
            if k != i:
                D[k, i] = L[k] / (L[i] * (tau[k] - tau[i]))
    D[0, 0] = -order * (order + 1) / 4.0
    D[-1, -1] = order * (order + 1) / 4.0
    return D


def _dynamics(ca, X, U, P, states: int):
    """Eqs. (1)-(4) at every node; in the 10-state form the controls are states whose derivatives are U."""
    cx, cy = P[1], P[2]
    m, Iz, Xu, Xuu, Zw, Zww, Nr, Nrr = (P[3 + i] for i in range(8))
    psi, u, w, r = X[:, 3], X[:, 4], X[:, 5], X[:, 6]
    T_ctrl = X[:, 7:10] if states == 10 else U
    Tu, Tw, Tr = T_ctrl[:, 0], T_ctrl[:, 1], T_ctrl[:, 2]
    f = ca.horzcat(
        u * ca.cos(psi) + cx,
        u * ca.sin(psi) + cy,
        w,
        r,
        ((Xu + Xuu * ca.fabs(u)) * u + Tu) / m,
        ((Zw + Zww * ca.fabs(w)) * w + Tw) / m,
        ((Nr + Nrr * ca.fabs(r)) * r + Tr) / Iz,
    )
    return ca.horzcat(f, U) if states == 10 else f


class LGLPS:
    """The LGLPS NLP at a fixed node count and formulation (7 or 10 states).

    Building the CasADi functions is the one-off set-up (the constructor, with the
    number of no-fly zones it must handle); `solve` is the timed part.
    """

    def __init__(self, nodes: int = 50, states: int = 7, n_obstacles: int = 0, max_iter: int = 3000, tol: float = 1e-8):
        if states not in (7, 10):
            raise ValueError(f"states must be 7 or 10, got {states}")
        if nodes < 4:
            raise ValueError(f"nodes must be >= 4, got {nodes}")
        ca = _casadi()
        self.nodes, self.nstates, self.n_obstacles = nodes, states, n_obstacles
        self.tau = lgl_nodes(nodes)
        self.w = lgl_weights(self.tau)
        self.D = lgl_differentiation(self.tau)
        n = nodes
        # variables scaled to O(1) (positions ~100 m, rates ~0.1): IPOPT then converges to its
        # tolerance where the unscaled 10-state NLP stalls on round-off at 75 nodes
        self.sx = np.array([100.0, 100.0, 10.0, 1.0, 1.0, 0.1, 0.1, 10.0, 10.0, 10.0][:states])
        self.su = np.full(3, 0.5 if states == 10 else 10.0)
        self.scale = np.concatenate([np.repeat(self.sx, n), np.repeat(self.su, n)])  # column-major flat
        Xs = ca.SX.sym("X", n, states)
        Us = ca.SX.sym("U", n, 3)
        X = ca.mtimes(Xs, ca.DM(np.diag(self.sx)))
        U = ca.mtimes(Us, ca.DM(np.diag(self.su)))
        # parameters: T, cx, cy, model (8), Tu_max, then obstacles (x, y, z, R) each
        P = ca.SX.sym("P", 12 + 4 * n_obstacles)
        T, Tu_max = P[0], P[11]
        f = _dynamics(ca, X, U, P, states)
        T_ctrl = X[:, 7:10] if states == 10 else U
        Tu, Tw, Tr = T_ctrl[:, 0], T_ctrl[:, 1], T_ctrl[:, 2]
        defect = ca.mtimes(ca.mtimes(ca.DM(self.D), X) - 0.5 * T * f, ca.DM(np.diag(1.0 / self.sx)))  # Eq. (33), scaled
        g = [ca.reshape(defect, -1, 1)]
        for j in range(n_obstacles):
            c = P[12 + 4 * j : 15 + 4 * j]
            R = P[15 + 4 * j]
            d2 = (X[:, 0] - c[0]) ** 2 + (X[:, 1] - c[1]) ** 2 + (X[:, 2] - c[2]) ** 2
            g.append(d2 - R**2)  # Eq. (15), >= 0
        sq = Tu**2 + Tw**2 + Tr**2
        J = 0.5 * T * ca.dot(ca.DM(self.w), sq) / (T * Tu_max**2)  # Eqs. (16), (35)
        x = ca.vertcat(ca.reshape(Xs, -1, 1), ca.reshape(Us, -1, 1))
        self.n_defect = n * states
        self.nlp = {"x": x, "p": P, "f": J, "g": ca.vertcat(*g)}
        self._lagrangian = ca.Function("ham", [Xs, Us, P], [sq / (T * Tu_max**2), f])
        opts = {
            "ipopt.print_level": 0,
            "print_time": False,
            "ipopt.max_iter": max_iter,
            "ipopt.tol": tol,
            "ipopt.sb": "yes",
        }
        self.solver = ca.nlpsol("lglps", "ipopt", self.nlp, opts)
        self.method = f"lglps{states}"

    # ------------------------------------------------------------------ problem data
    def _bounds(self, problem: Problem):
        n, ns = self.nodes, self.nstates
        lim = problem.limits
        inf = np.inf
        lbX = np.full((n, ns), -inf)
        ubX = np.full((n, ns), inf)
        lbX[:, 2], ubX[:, 2] = 0.0, lim.z_max  # (13)
        lbX[:, 6], ubX[:, 6] = -lim.r_max, lim.r_max
        Tmax = lim.T_max
        if ns == 10:
            lbX[:, 7:], ubX[:, 7:] = -Tmax, Tmax  # (14) on the control states
            lbU = np.full((n, 3), -lim.dT_max)  # (25)
            ubU = np.full((n, 3), lim.dT_max)
        else:
            lbU, ubU = np.tile(-Tmax, (n, 1)), np.tile(Tmax, (n, 1))
        x0, xf = np.array(problem.x0, dtype=float), np.array(problem.xf, dtype=float)
        xf[3] = x0[3] + wrap_angle(xf[3] - x0[3])
        lbX[0, :7] = ubX[0, :7] = x0  # Eq. (5)
        lbX[-1, :7] = ubX[-1, :7] = xf  # Eq. (6)
        if ns == 10:
            lbX[0, 7:] = ubX[0, 7:] = problem.controls0  # Eq. (11)
            lbX[-1, 7:] = ubX[-1, 7:] = problem.controlsf  # Eq. (12)
        flat = lambda A: A.reshape(-1, order="F")  # noqa: E731  (CasADi is column-major)
        return np.concatenate([flat(lbX), flat(lbU)]), np.concatenate([flat(ubX), flat(ubU)])

    def _params(self, problem: Problem) -> np.ndarray:
        if len(problem.obstacles) != self.n_obstacles:
            raise ValueError(f"this LGLPS was built for {self.n_obstacles} no-fly zones, the problem has {len(problem.obstacles)}")
        m = problem.model
        p = [problem.T, *problem.current, m.m, m.Iz, m.Xu, m.Xuu, m.Zw, m.Zww, m.Nr, m.Nrr, problem.limits.Tu_max]
        for ob in problem.obstacles:
            p += [*ob.center, ob.radius + problem.vehicle_radius]
        return np.array(p, dtype=float)

    def times(self, problem: Problem) -> np.ndarray:
        return 0.5 * problem.T * (self.tau + 1.0)

    def initial_guess(self, problem: Problem, guess: Trajectory | None) -> np.ndarray:
        """The IDVD solution at the LGL times (PCHIP), or straight-line interpolation of the BCs."""
        t = self.times(problem)
        if guess is not None:
            values = pchip(guess)(np.clip(t, guess.t[0], guess.t[-1]))
            X7, Uc = values[:, :7], values[:, 7:]
        else:
            a = (t / problem.T)[:, None]
            x0, xf = np.array(problem.x0), np.array(problem.xf)
            xf[3] = x0[3] + wrap_angle(xf[3] - x0[3])
            X7 = (1 - a) * x0 + a * xf
            Uc = (1 - a) * problem.controls0 + a * problem.controlsf
        if self.nstates == 10:
            X = np.hstack([X7, Uc])
            U = np.gradient(Uc, t, axis=0)
        else:
            X, U = X7, Uc
        return np.concatenate([X.reshape(-1, order="F"), U.reshape(-1, order="F")])

    # ------------------------------------------------------------------ solve
    def solve(self, problem: Problem, warm: Trajectory | None = None) -> Trajectory:
        """Solve the NLP; `warm` is the initial guess (the paper used IDVD's solution)."""
        n, ns = self.nodes, self.nstates
        lbx, ubx = self._bounds(problem)
        p = self._params(problem)
        lbg = np.concatenate([np.zeros(self.n_defect), np.zeros(n * self.n_obstacles)])
        ubg = np.concatenate([np.zeros(self.n_defect), np.full(n * self.n_obstacles, np.inf)])
        lbx, ubx = lbx / self.scale, ubx / self.scale
        x0 = np.clip(self.initial_guess(problem, warm) / self.scale, lbx, ubx)
        start = time.process_time()  # CPU time of every thread of the process (IPOPT may use several)
        with contextlib.redirect_stderr(io.StringIO()) as said:  # CasADi warns through sys.stderr
            sol = self.solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=p)
        cpu = time.process_time() - start
        status = self.solver.stats()["return_status"]
        if status == "NonIpopt_Exception_Thrown" and "KeyboardInterrupt" in said.getvalue():
            raise KeyboardInterrupt  # CasADi caught Ctrl-C inside IPOPT and ended the solve: pass it on
        xs = np.array(sol["x"]).ravel()
        x = xs * self.scale
        X = x[: n * ns].reshape((n, ns), order="F")
        U = x[n * ns :].reshape((n, 3), order="F")
        controls = X[:, 7:10] if ns == 10 else U
        lam = np.array(sol["lam_g"]).ravel()[: self.n_defect].reshape((n, ns), order="F") / self.sx
        costates = lam / self.w[:, None]  # LGL costate mapping, the paper's sign (H maximised)
        L, f = self._lagrangian(X / self.sx, U / self.su, p)
        ham = -np.array(L).ravel() + np.sum(costates * np.array(f), axis=1)  # Eq. (17) / (26)
        names = ["x", "y", "z", "psi", "u", "w", "r", "Tu", "Tw", "Tr"][:ns]
        return Trajectory(
            method=self.method,
            t=self.times(problem),
            states=X[:, :7].copy(),
            controls=controls.copy(),
            J=float(sol["f"]),
            cpu_time_s=cpu,
            success=status == "Solve_Succeeded",
            status=status,
            params=None,
            extras={
                "costates": {f"lambda_{k}": costates[:, i].tolist() for i, k in enumerate(names)},
                "hamiltonian": ham.tolist(),
                "rates": U.tolist() if ns == 10 else None,
                "iterations": int(self.solver.stats()["iter_count"]),
                **({"control_bcs": "the 7-state form does not impose the control BCs (11)-(12)"} if ns == 7 else {}),
            },
        )


class _Benchmark:
    """An LGLPS formulation as a registered planner: the initial guess is IDVD's solution
    (the paper's Fig. 7) unless built cold (a straight line)."""

    def __init__(self, nodes: int, states: int, problem: Problem | None, cold: bool):
        try:
            self.gen = LGLPS(nodes, states, n_obstacles=len(problem.obstacles) if problem else 0)
        except MissingExtra as err:
            raise FieldError("planner", "method", str(err)) from None
        self.name, self.nodes = self.gen.method, nodes
        self.guess = None if cold else IDVD(nodes)

    def solve(self, problem: Problem, warm: Trajectory | None = None) -> Trajectory:
        if warm is None and self.guess is not None:
            warm = self.guess.solve(problem)
        return self.gen.solve(problem, warm)


# min_nodes: the NLP has (states + 3) N variables, states N collocation defects and the
# end conditions fixed (14 for 7 states, 20 for 10), so 3N - 14 and 3N - 20 free ones.
# 7 states: at 5 nodes (1 free) IPOPT converges on the offline scenario but not the
# online one, and on 8 of 20 perturbed offline starts; at 6, on all. 10 states: at 7
# nodes (1 free) it reports the problem infeasible on every built-in; at 8, it converges.
# max_nodes 200: the dense differentiation matrix makes set-up and solve grow fast, at
# 200 nodes about 40 s (7 states) and 70 s (10) of CPU and 0.4-0.5 GB; at 400, 5 min, 1 GB.
LGLPS_MIN_NODES = {7: 6, 10: 8}
LGLPS_MAX_NODES = 200


def _builder(states: int) -> Callable[[int, Problem | None, bool], _Benchmark]:
    def build(nodes: int, problem: Problem | None, cold: bool) -> _Benchmark:
        return _Benchmark(nodes, states, problem, cold)

    return build


for _states in (7, 10):
    register(
        PlannerSpec(
            f"lglps{_states}",
            _builder(_states),
            LGLPS_MIN_NODES[_states],
            f"the {_states}-state LGL pseudospectral benchmark (Sec. 3; CasADi + IPOPT)",
            guess="idvd",
            max_nodes=LGLPS_MAX_NODES,
            flies=False,  # an offline benchmark: IPOPT solves of seconds, an optional extra
        )
    )
