"""The trajectory generators the simulator can call, behind one interface:
`make_planner(method, nodes, problem) -> (solve(problem, warm=None) -> Trajectory, setup_s)`.

Set-up (building the CasADi functions, IDVD's basis and the factorisation of Eq. 55) is
one-off and measured apart; each Trajectory's cpu_time_s is its solve alone.
Methods: idvd; idvd-rate (IDVD with the 10-state control-rate bound as a penalty);
lglps7 and lglps10 (the LGLPS benchmark, initial guess from IDVD as in the paper's
Fig. 7, or a straight-line cold start with `cold=True`).
"""

from __future__ import annotations

import time

from ..guidance.idvd import IDVD

METHODS = ("idvd", "idvd-rate", "lglps7", "lglps10")


class PlannerError(ValueError):
    """An unknown method, a bad node count or a missing optional extra (exit status 2)."""


def make_planner(method: str, nodes: int, problem=None, cold: bool = False):
    if nodes < 3:
        raise PlannerError(f"--nodes: must be >= 3, got {nodes}")
    start = time.perf_counter()
    if method in ("idvd", "idvd-rate"):
        solve = IDVD(nodes, rate_limit=method == "idvd-rate").solve
    elif method in ("lglps7", "lglps10"):
        from ..guidance.lglps import LGLPS, MissingExtra

        if nodes < 4:
            raise PlannerError(f"--nodes: LGLPS needs >= 4, got {nodes}")
        try:
            gen = LGLPS(nodes, int(method[5:]), n_obstacles=len(problem.obstacles) if problem else 0)
        except MissingExtra as err:
            raise PlannerError(str(err)) from None
        guess = None if cold else IDVD(nodes)

        def solve(problem, warm=None):
            if warm is None and guess is not None:
                warm = guess.solve(problem)
            return gen.solve(problem, warm)

    else:
        raise PlannerError(f"--method: unknown method {method!r} (have: {', '.join(METHODS)})")
    return solve, time.perf_counter() - start
