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
from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dposv

_MU0 = 10.0  # the first damping, relative to the scaling D: a short first step
DEADLINE = "CPU time deadline reached"


@dataclass
class Result:
    x: np.ndarray
    f: np.ndarray  # the residuals at x
    cost: float  # 0.5 * f @ f
    nfev: int
    message: str
    deadline_hit: bool = False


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
) -> Result:
    """Minimise 0.5 |f(x)|^2 over lower <= x <= upper; `fun(x)` returns (f, J^T): the
    residuals (m,) and the transposed Jacobian (n, m).

    `deadline` is a time.process_time() value: past it the solver returns the best point so
    far (the last accepted one) with `deadline_hit` set. Residuals that are not finite count
    as a rejected step."""
    x = np.minimum(np.maximum(np.asarray(x0, dtype=float), lower), upper)
    f, Jt = fun(x)
    nfev, cost = 1, 0.5 * float(f @ f)
    if not math.isfinite(cost):
        return Result(x, f, cost, nfev, "residuals not finite at the starting point")
    A, g = Jt @ Jt.T, Jt @ f
    S = np.zeros_like(A)
    D = np.maximum(np.diag(A), 1e-12)
    mu, nu = _MU0, 2.0
    fresh = False  # the model has just been rebuilt at an accepted point
    while True:
        stop = _stop(g, cost, nfev, max_nfev, gtol, deadline)
        if stop:
            return Result(x, f, cost, nfev, stop, deadline_hit=stop == DEADLINE)
        h, predicted = _step(A + S, g, mu * D, x, lower, upper)
        if predicted <= 0.0:  # no descent on the model at this damping: damp more, no evaluation
            mu, nu, fresh = mu * nu, 2.0 * nu, False
            continue
        if math.sqrt(h @ h) <= xtol * (math.sqrt(x @ x) + xtol):
            return Result(x, f, cost, nfev, "step below xtol")
        if fresh and predicted <= ftol * cost:
            return Result(x, f, cost, nfev, "predicted relative decrease below ftol")
        f_new, Jt_new = fun(x + h)
        nfev += 1
        new_cost = 0.5 * float(f_new @ f_new)
        rho = (cost - new_cost) / predicted
        if not (math.isfinite(new_cost) and rho > 0):
            mu, nu, fresh = mu * nu, 2.0 * nu, False
            continue
        small = cost - new_cost <= ftol * cost
        g_new = Jt_new @ f_new
        S = _secant(S, h, g_new - g, g_new - Jt @ f_new)
        x, f, Jt, cost = x + h, f_new, Jt_new, new_cost
        A, g = Jt @ Jt.T, g_new
        D = np.maximum(D, np.diag(A))
        mu, nu, fresh = mu * max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3), 2.0, True
        if small:
            return Result(x, f, cost, nfev, "relative cost decrease below ftol")


def _stop(g: np.ndarray, cost: float, nfev: int, max_nfev: int, gtol: float, deadline: float | None) -> str:
    if np.max(np.abs(g)) <= gtol * math.sqrt(cost):
        return "gradient below gtol"
    if nfev >= max_nfev:
        return "evaluation budget used up"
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
