"""A plan is always flown: any registered planner behind a fixed ladder of relaxations,
within one CPU-time budget.

A USBL fix can move the perceived DS by metres (7% of the range at the start, Eq. 68),
and the fixed-time problem (1)-(16) towards it can then have no feasible solution. The
ladder's stages, from the problem as posed to the most relaxed:

1. `none`: the problem as posed.
2. `final speed`: the arrival surge speed u_f raised to `FINAL_SPEED_FACTOR` x the DS's
   (0.5 m/s for the DS's 0.4). The paper let u_f vary in this scenario (Sec. 5.3: "the
   only way to be able to arrive at the DS in exactly 120 s with zero acceleration was
   to allow the final surge velocity to vary"); a perceived DS farther than planned
   needs the faster arrival. One value, not a search: every solve costs budget.
3. `wider bounds`: stage 2 with the control and yaw-rate bounds (13)-(14)
   `BOUND_FACTOR` = 10% wider (the paper flew a plan 1% over its T_u bound; the
   vehicle's actuators have this headroom: 25 N main thruster for T_u_max = 20 N).
4. `least violation`: no stage was feasible: the plan found (at any stage) that violates
   the problem as posed least, flagged as such (`success` False).

Order: from the problem as posed up the ladder, each solve warm-started from the last
feasible plan or else the least violating so far; once a stage is feasible only tighter
stages are tried after it, and the tightest feasible plan is returned. A warm start that came from a relaxed stage
(a re-plan while a relaxed plan is in force) starts the ladder at that stage: a plan
that needed it is most likely to need it again, and the warm start makes that solve
quick; the problem as posed is tried next with what is left of the budget.

Never relaxed: the arrival time T (the mission's; a late arrival is no docking), the
boundary positions and headings, and the no-fly zones with their hull margin (safety).
Feasible means the planner's own verdict and, checked here for any planner, the
controls and yaw rate within the stage's bounds to 1% (the tolerance of IDVD's
feasibility test) and the PCHIP path clear of every zone to 0.1 m (guidance/zones.py).

The budget (CPU seconds, time.process_time) covers the whole ladder. A planner whose
`solve` takes `deadline_s` (IDVD with a deadline returns its best iterate) is handed what
is left less `RESERVE` (5% of the budget, for the checks here); otherwise the budget is
checked between stages. Past the budget the ladder stops: the best plan so far is
returned, `extras["deadline_hit"]` True.
"""

from __future__ import annotations

import inspect
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from .planners import Planner
from .problem import Problem
from .trajectory import Trajectory
from .zones import CLEAR_TOLERANCE, clearances

FINAL_SPEED_FACTOR = 1.25
BOUND_FACTOR = 1.10
BOUND_TOLERANCE = 0.01  # relative, as IDVD's feasibility test (a squared violation of 1e-4)
RESERVE = 0.05  # of the budget, kept from the planner's deadline for the checks after it


@dataclass(frozen=True)
class Stage:
    name: str
    final_speed: float  # factor on the DS's arrival surge speed
    bounds: float  # factor on the control and yaw-rate bounds


LADDER = (
    Stage("none", 1.0, 1.0),
    Stage("final speed", FINAL_SPEED_FACTOR, 1.0),
    Stage("wider bounds", FINAL_SPEED_FACTOR, BOUND_FACTOR),
)
LEAST_VIOLATION = "least violation"


def relaxed(problem: Problem, stage: Stage) -> Problem:
    """The problem as the stage poses it."""
    if stage.final_speed == 1.0 and stage.bounds == 1.0:
        return problem
    xf = list(problem.xf)
    xf[4] *= stage.final_speed
    lim, f = problem.limits, stage.bounds
    limits = replace(lim, Tu_max=lim.Tu_max * f, Tw_max=lim.Tw_max * f, Tr_max=lim.Tr_max * f, r_max=lim.r_max * f)
    return replace(problem, xf=tuple(xf), limits=limits)


def violation(traj: Trajectory, problem: Problem) -> dict:
    """How far a plan is outside the problem: control and yaw-rate bound excess (relative,
    0 within), smallest zone clearance beyond the margin (m, < 0 inside), and `worst`,
    one figure to rank plans by (the largest relative excess; a zone intrusion counts
    relative to the margin)."""
    if not (np.all(np.isfinite(traj.states)) and np.all(np.isfinite(traj.controls))):
        return {"controls": math.inf, "yaw_rate": math.inf, "clearance_m": -math.inf, "worst": math.inf}
    lim = problem.limits
    controls = max(0.0, float(np.max(np.max(np.abs(traj.controls), axis=0) / lim.T_max)) - 1.0)
    rate = max(0.0, float(np.max(np.abs(traj.states[:, 6]))) / lim.r_max - 1.0)
    clear = float(np.min(clearances(traj, problem))) if problem.obstacles else math.inf
    intrusion = max(0.0, -clear) / problem.vehicle_radius
    return {"controls": controls, "yaw_rate": rate, "clearance_m": clear, "worst": max(controls, rate, intrusion)}


def feasible(traj: Trajectory, problem: Problem) -> bool:
    """The planner's verdict, checked: bounds to 1%, the PCHIP path clear of every zone."""
    if not traj.success:
        return False
    v = violation(traj, problem)
    return max(v["controls"], v["yaw_rate"]) <= BOUND_TOLERANCE and v["clearance_m"] >= -CLEAR_TOLERANCE


class RelaxedPlanner:
    """`planner` behind the ladder: `solve(problem, warm, budget_s)` always returns a plan.

    Its extras add `relaxation` (the stage's name or "least violation"), `final_speed`
    (m/s, the arrival speed planned), `bound_factor`, `violation` (against the problem as
    posed), `deadline_hit` and `stages` (name, status, CPU s of each solve)."""

    def __init__(self, planner: Planner):
        self.planner = planner
        self.name, self.nodes = getattr(planner, "name", "planner"), getattr(planner, "nodes", 0)
        self._solve_with: Callable[..., Trajectory] = planner.solve  # with deadline_s where the planner takes it
        self._deadline = "deadline_s" in inspect.signature(planner.solve).parameters

    def solve(self, problem: Problem, warm: Trajectory | None = None, budget_s: float | None = None) -> Trajectory:
        start = time.process_time()

        def left() -> float:
            return math.inf if budget_s is None else budget_s - (time.process_time() - start)

        first = warm.extras.get("stage", 0) if warm is not None else 0
        order = [first] + [i for i in range(len(LADDER)) if i != first]
        tried: list[tuple[int, Trajectory, dict, bool]] = []  # (stage, plan, violation of the problem as posed, feasible)
        stages, hit = [], False
        while order:
            if tried and left() <= 0.0:
                hit = True
                break
            i = order.pop(0)
            posed = relaxed(problem, LADDER[i])
            c0 = time.process_time()
            traj = self._solve(posed, _warm(tried, warm), left() - RESERVE * (budget_s or 0.0))
            stages.append([LADDER[i].name, traj.status, time.process_time() - c0])
            tried.append((i, traj, violation(traj, problem), feasible(traj, posed)))
            if tried[-1][3]:
                order = [j for j in order if j < i]  # only tighter stages after a feasible one
            hit = bool(traj.extras.get("deadline_hit", False)) or "deadline" in traj.status
            if hit:
                break
        ok = [t for t in tried if t[3]]
        i, traj, v, _ = min(ok, key=lambda t: t[0]) if ok else min(tried, key=lambda t: t[2]["worst"])
        name = LADDER[i].name if ok else LEAST_VIOLATION
        extras = {
            **traj.extras,
            "relaxation": name,
            "stage": i,
            "final_speed": problem.xf[4] * LADDER[i].final_speed,
            "bound_factor": LADDER[i].bounds,
            "violation": v,
            "deadline_hit": hit or left() <= 0.0,
            "stages": stages,
        }
        status = traj.status if name == "none" else f"{name}: {traj.status}"
        return replace(traj, success=bool(ok), status=status, cpu_time_s=time.process_time() - start, extras=extras)

    def _solve(self, problem: Problem, warm: Trajectory | None, left: float) -> Trajectory:
        if self._deadline and math.isfinite(left):
            return self._solve_with(problem, warm, deadline_s=left)
        return self.planner.solve(problem, warm)


def _warm(tried, warm: Trajectory | None) -> Trajectory | None:
    """The next stage's warm start: the last feasible plan, else the least violating so
    far, else the caller's."""
    feasible_ = [t for t in tried if t[3]]
    if feasible_:
        return feasible_[-1][1]
    return min(tried, key=lambda t: t[2]["worst"])[1] if tried else warm
