"""A small bounded Levenberg-Marquardt solver for problems of a few parameters.

IDVD's optimisation (Sec. 4.3) has seven or so parameters and a few hundred residuals whose
Jacobian comes with them in one pass; at that size scipy's `least_squares` spends more time
in its own bookkeeping (SVDs, active-set tests, about 0.2 ms an iteration) than IDVD spends
in its model. The method: each step solves (J^T J + S + mu D) h = -J^T f, with D the largest
diagonal of J^T J met so far (Moré's scaling, scipy's x_scale="jac"), mu the damping set by
the gain ratio (Nielsen's rule), and S a secant estimate of the second-order term
sum_i f_i Hess(f_i) (Dennis, Gay and Welsch's update, as in NL2SOL). IDVD's residuals are
not small at the optimum (J ~ 0.2), so Gauss-Newton alone (S = 0) crawls along its flat
valleys: S cuts the evaluations on the offline case from ~160 to ~13 for the same J. A
step leaving the box is cut back onto it; a step that does not descend on the model is
damped further without an evaluation. The solver stops on a relative decrease of the cost
below `ftol` (as scipy's ftol), or such a decrease predicted by the model just rebuilt at
an accepted point (saving the evaluation that would confirm it), a step below `xtol`
relative to the parameters, a vanishing gradient, the evaluation budget, or a CPU time
deadline (time.process_time).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from scipy.linalg.lapack import dposv

_MU0 = 10.0  # the first damping, relative to the scaling D: a short first step
DEADLINE = "CPU time deadline reached"
BUDGET = "evaluation budget used up"


@dataclass
class State:
    """Where the solver is: its point with the residuals and transposed Jacobian there, the
    model (A = J^T J, g = J^T f, the secant term S, the scaling D), the damping (mu, nu)
    and the evaluations so far. A solve stopped by its evaluation budget returns it, and a
    solve given it goes on exactly as the one that was stopped would have (`solve`)."""

    x: np.ndarray
    f: np.ndarray
    Jt: np.ndarray
    cost: float
    A: np.ndarray
    g: np.ndarray
    S: np.ndarray
    D: np.ndarray
    mu: float = _MU0
    nu: float = 2.0
    fresh: bool = False  # the model has just been rebuilt at an accepted point
    nfev: int = 1
    ev: dict | None = None  # the caller's evaluation at x, kept for a resumption


@dataclass
class Result:
    x: np.ndarray
    f: np.ndarray  # the residuals at x
    cost: float  # 0.5 * f @ f
    nfev: int  # evaluations made by this call
    message: str
    deadline_hit: bool = False
    state: State | None = None  # where it stopped (resumable when the budget stopped it)


def solve(
    fun: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    x0: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    max_nfev: int = 200,
    ftol: float = 1e-8,
    xtol: float = 1e-8,
    gtol: float = 1e-10,
    deadline: float | None = None,
    state: State | None = None,
) -> Result:
    """Minimise 0.5 |f(x)|^2 over lower <= x <= upper; `fun(x)` returns (f, J^T): the
    residuals (m,) and the transposed Jacobian (n, m).

    `state` resumes a solve its budget stopped (x0 is then ignored); `max_nfev` counts
    the evaluations of the whole solve, the stopped call's included, so a solve stopped
    and resumed any number of times makes the same steps as one left to run. `deadline`
    is a time.process_time() value: past it the solver returns the best point so far (the
    last accepted one) with `deadline_hit` set. Residuals that are not finite count as a
    rejected step."""
    s = replace(state) if state is not None else _initial(fun, np.minimum(np.maximum(np.asarray(x0, dtype=float), lower), upper))
    entry = 0 if state is None else state.nfev

    def result(message: str) -> Result:
        return Result(s.x, s.f, s.cost, s.nfev - entry, message, deadline_hit=message == DEADLINE, state=s)

    if not math.isfinite(s.cost):
        return result("residuals not finite at the starting point")
    while True:
        stop = _stop(s.g, s.cost, s.nfev, max_nfev, gtol, deadline)
        if stop:
            return result(stop)
        h, predicted = _step(s.A + s.S, s.g, s.mu * s.D, s.x, lower, upper)
        if predicted <= 0.0:  # no descent on the model at this damping: damp more, no evaluation
            s.mu, s.nu, s.fresh = s.mu * s.nu, 2.0 * s.nu, False
            continue
        if math.sqrt(h @ h) <= xtol * (math.sqrt(s.x @ s.x) + xtol):
            return result("step below xtol")
        if s.fresh and predicted <= ftol * s.cost:
            return result("predicted relative decrease below ftol")
        f_new, Jt_new = fun(s.x + h)
        s.nfev += 1
        new_cost = 0.5 * float(f_new @ f_new)
        rho = (s.cost - new_cost) / predicted
        if not (math.isfinite(new_cost) and rho > 0):
            s.mu, s.nu, s.fresh = s.mu * s.nu, 2.0 * s.nu, False
            continue
        small = s.cost - new_cost <= ftol * s.cost
        g_new = Jt_new @ f_new
        s.S = _secant(s.S, h, g_new - s.g, g_new - s.Jt @ f_new)
        s.x, s.f, s.Jt, s.cost = s.x + h, f_new, Jt_new, new_cost
        s.A, s.g = s.Jt @ s.Jt.T, g_new
        s.D = np.maximum(s.D, np.diag(s.A))
        s.mu, s.nu, s.fresh = s.mu * max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3), 2.0, True
        if small:
            return result("relative cost decrease below ftol")


def _initial(fun, x: np.ndarray) -> State:
    """The solver's state at its starting point (one evaluation)."""
    f, Jt = fun(x)
    A = Jt @ Jt.T
    return State(x, f, Jt, 0.5 * float(f @ f), A, Jt @ f, np.zeros_like(A), np.maximum(np.diag(A), 1e-12))


def _stop(g: np.ndarray, cost: float, nfev: int, max_nfev: int, gtol: float, deadline: float | None) -> str:
    if np.max(np.abs(g)) <= gtol * math.sqrt(cost):
        return "gradient below gtol"
    if nfev >= max_nfev:
        return BUDGET
    if deadline is not None and time.process_time() > deadline:
        return DEADLINE
    return ""


def _step(B: np.ndarray, g: np.ndarray, damping: np.ndarray, x: np.ndarray, lower: np.ndarray, upper: np.ndarray):
    """The damped step, and the reduction the model B predicts for it (0 when the damped
    matrix is not positive definite). Parameters held at a bound by the gradient stay
    there (the step is solved for the others); a step crossing a bound is cut back onto it."""
    free = ~(((x <= lower) & (g > 0.0)) | ((x >= upper) & (g < 0.0)))
    h = np.zeros_like(x)
    if free.all():
        _, step, info = dposv(B + np.diag(damping), -g, overwrite_a=1, overwrite_b=1)
    else:
        Bf = B[np.ix_(free, free)]
        _, step, info = dposv(Bf + np.diag(damping[free]), -g[free], overwrite_a=1, overwrite_b=1)
    if info != 0:
        return h, 0.0
    h[free] = step
    h = np.minimum(np.maximum(x + h, lower), upper) - x
    return h, -(g @ h + 0.5 * h @ B @ h)


def _secant(S: np.ndarray, s: np.ndarray, y: np.ndarray, y_sharp: np.ndarray) -> np.ndarray:
    """Dennis, Gay and Welsch's update of the second-order term, sized first: s the step,
    y the change of the gradient, y_sharp = (J_new - J)^T f_new."""
    ys = y @ s
    if ys <= 0.0:
        return S
    Ss = S @ s
    sSs = s @ Ss
    if sSs != 0.0:
        size = min(1.0, abs(s @ y_sharp) / abs(sSs))
        S, Ss = S * size, Ss * size
    v = (y_sharp - Ss) / ys
    vy = v[:, None] * y
    return S + vy + vy.T - (v @ s / ys) * (y[:, None] * y)
