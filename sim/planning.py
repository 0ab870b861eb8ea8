"""The trajectory generators the simulator can call, behind one interface:
`make_planner(method, nodes) -> (solve(problem, warm=None) -> Trajectory, setup_s)`.
Set-up (one-off) time is measured apart from the solve."""

from __future__ import annotations

import time

from ..guidance.idvd import IDVD

METHODS = ("idvd",)


class PlannerError(ValueError):
    """An unknown method or a bad node count (bad input: exit status 2)."""


def make_planner(method: str, nodes: int):
    if nodes < 3:
        raise PlannerError(f"--nodes: must be >= 3, got {nodes}")
    start = time.perf_counter()
    if method == "idvd":
        solve = IDVD(nodes).solve
    else:
        raise PlannerError(f"--method: unknown method {method!r} (have: {', '.join(METHODS)})")
    return solve, time.perf_counter() - start
