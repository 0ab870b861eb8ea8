"""A plan for every request: any registered planner behind a fixed ladder of relaxations,
within one budget of work.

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
boundary positions and headings, and the no-fly zones with their margin (safety). A plan
whose PCHIP path cuts more than `CLEAR_TOLERANCE` into a zone's margin is not
admissible at any rung, least violation included: the least-violation rung chooses only
among admissible plans, and when there is none the ladder returns the least violating
plan marked `admissible = False`, which the plan manager never flies (sim/plan_manager.py
keeps the plan in force or its safe fallback). `Violation.flyable` adds that the controls
and yaw rate exceed the problem's bounds by at most `FLYABLE_EXCESS` = 25%, the
actuators' headroom over the guidance's bounds (the main thruster's 25 N for Tu_max =
20 N): beyond it the vehicle cannot follow the plan and leaves its path; the plan manager
puts no other plan in place of one it has voided (found with hazard detours: a
least-violation plan asking 99 N of heave for a 10 N bound replaced a plan blocked by a
net, and the vehicle sank into the net it was to pass under). Feasible means admissible, the planner's
own verdict and, checked here for any planner, the controls and yaw rate within the
stage's bounds to 1% (the tolerance of IDVD's feasibility test).

Budgets. `max_evaluations` counts the planner's model evaluations over the whole ladder
(IDVD's residual-and-Jacobian evaluations, guidance/idvd.py): a count, not a time, so a
seeded run decides the same on every host. A planner whose `solve` takes
`max_evaluations` is handed what is left; any other planner is solved whole and counts
as its reported `evaluations` (1 if it reports none). `deadline_s` is an optional CPU-time
deadline (time.process_time) over the whole ladder, for hardware-in-the-loop use; with
it the outcome depends on the host, and the outcome says when the deadline decided.
Past either budget the ladder stops and returns the best plan so far.

The outcome of a solve is typed (`Outcome`, in `extras["outcome"]`): the rung, feasible,
admissible, which budget stopped it, the evaluations used and the violation against the
problem as posed.
"""

from __future__ import annotations

import inspect
import math
import time
from dataclasses import dataclass, replace

import numpy as np

from .planners import Planner
from .problem import Problem, wrap_angle
from .trajectory import Trajectory
from .zones import CLEAR_TOLERANCE, clearances

FINAL_SPEED_FACTOR = 1.25
BOUND_FACTOR = 1.10
BOUND_TOLERANCE = 0.01  # relative, as IDVD's feasibility test (a squared violation of 1e-4)
FLYABLE_EXCESS = 0.25  # relative bound excess past which a plan is not flown (module docstring)
RESERVE = 0.05  # of a CPU-time deadline, kept from the planner's for the checks after it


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


@dataclass(frozen=True)
class Violation:
    """How far a plan is outside the problem as posed: control and yaw-rate bound excess
    (relative, 0 within), and the smallest zone clearance beyond the margin (m, < 0
    inside, inf without zones)."""

    controls: float = 0.0
    yaw_rate: float = 0.0
    clearance_m: float = math.inf

    @property
    def bounds(self) -> float:
        """The largest relative bound excess: what ranks admissible plans."""
        return max(self.controls, self.yaw_rate)

    @property
    def clear(self) -> bool:
        """Clear of every zone's margin (to `CLEAR_TOLERANCE`): the plan may be flown."""
        return self.clearance_m >= -CLEAR_TOLERANCE

    @property
    def flyable(self) -> bool:
        """Clear, and within `FLYABLE_EXCESS` of the bounds: the plan may be flown."""
        return self.clear and self.bounds <= FLYABLE_EXCESS

    def as_dict(self) -> dict:
        return {"controls": self.controls, "yaw_rate": self.yaw_rate, "clearance_m": self.clearance_m}


NOT_FINITE = Violation(math.inf, math.inf, -math.inf)


@dataclass(frozen=True)
class Outcome:
    """What the ladder made of one request."""

    rung: str  # the stage's name, or LEAST_VIOLATION
    stage: int  # its index in LADDER (the stage the plan was solved at)
    feasible: bool
    admissible: bool  # clear of every zone's margin: a plan that may be flown
    budget_hit: bool  # the evaluation budget stopped the ladder
    deadline_hit: bool  # the optional CPU-time deadline stopped it (the outcome depends on the host)
    evaluations: int
    violation: Violation
    final_speed: float  # m/s, the arrival surge speed planned
    stages: tuple = ()  # (name, status, evaluations) of each solve

    @property
    def relaxed(self) -> bool:
        return self.rung != "none"


def violation(traj: Trajectory, problem: Problem, clearance_m: float | None = None) -> Violation:
    """How far a plan is outside `problem` (`Violation`); a plan with a non-finite state or
    control is outside everything. `clearance_m`: the path's clearance of the problem's
    zones when already known (a ladder's stages share zones and margin: the path is not
    resampled again)."""
    if not (np.all(np.isfinite(traj.states)) and np.all(np.isfinite(traj.controls)) and np.all(np.isfinite(traj.t))):
        return NOT_FINITE
    if np.any(np.diff(traj.t) <= 0.0):
        return NOT_FINITE  # node times out of order: no interpolant, nothing to fly
    lim = problem.limits
    controls = max(0.0, float(np.max(np.max(np.abs(traj.controls), axis=0) / lim.T_max)) - 1.0)
    rate = max(0.0, _yaw_rate(traj) / lim.r_max - 1.0)
    if clearance_m is None:
        clearance_m = float(np.min(clearances(traj, problem))) if problem.obstacles else math.inf
    return Violation(controls, rate, clearance_m)


def _yaw_rate(traj: Trajectory) -> float:
    """rad/s, the plan's largest yaw rate: at the nodes (its r) and from node to node (the
    heading's turn over the time between them). The second catches a cusp between nodes: a
    path that slows to a near stop and doubles back turns its heading (the direction of
    its velocity through the water, Eq. 38) by pi between two nodes while r at both is
    small; measured on a hazard re-plan from 0.17 m/s, a 3.1 rad turn in 0.84 s with
    |r| <= 0.26 rad/s at every node, and the vehicle 10-15 m off that plan to the end."""
    turn = np.abs(wrap_angle(np.diff(traj.states[:, 3]))) / np.diff(traj.t)
    return float(max(np.max(np.abs(traj.states[:, 6])), np.max(turn, initial=0.0)))


def feasible(traj: Trajectory, problem: Problem, clearance_m: float | None = None) -> bool:
    """The planner's verdict, checked: bounds to 1%, the PCHIP path clear of every zone
    (`clearance_m` as for `violation`)."""
    if not traj.success:
        return False
    v = violation(traj, problem, clearance_m)
    return v.bounds <= BOUND_TOLERANCE and v.clear


class RelaxedPlanner:
    """`planner` behind the ladder: `solve(problem, warm, max_evaluations, deadline_s)`
    always returns a plan, with its `Outcome` in extras["outcome"] (and the stage index in
    extras["stage"], for the next warm start). `start(problem, warm)` gives the same
    ladder as a `LadderRun` to advance a slice of work at a time (anytime re-planning)."""

    def __init__(self, planner: Planner):
        self.planner = planner
        self.name, self.nodes = getattr(planner, "name", "planner"), getattr(planner, "nodes", 0)
        params = inspect.signature(planner.solve).parameters
        self.counts, self.takes_deadline = "max_evaluations" in params, "deadline_s" in params
        self.resumes = "resume" in params  # a solve its budget cut short goes on from where it stopped (guidance/idvd.py)

    def start(self, problem: Problem, warm: Trajectory | None = None, deadline_s: float | None = None) -> LadderRun:
        return LadderRun(self, problem, warm, deadline_s)

    def solve(self, problem: Problem, warm: Trajectory | None = None, max_evaluations: int | None = None, deadline_s: float | None = None) -> Trajectory:
        run = self.start(problem, warm, deadline_s)
        run.advance(max_evaluations)
        return run.best()


class LadderRun:
    """The ladder for one problem, advanced a slice of evaluations at a time: `advance(n)`
    works until n evaluations are spent (a stage cut short goes on from where it stopped on
    the next call: the planner's own state when it takes `resume`, else its iterate as the
    warm start) or the ladder is finished; `best()` is the plan so far (the tightest
    feasible, else the least violating admissible, else the least violating). The total
    CPU time of all slices is held to `deadline_s` when given."""

    def __init__(self, ladder: RelaxedPlanner, problem: Problem, warm: Trajectory | None, deadline_s: float | None):
        self.ladder, self.problem, self.warm, self.deadline_s = ladder, problem, warm, deadline_s
        first = warm.extras.get("stage", 0) if warm is not None else 0
        self.order = [first] + [i for i in range(len(LADDER)) if i != first]
        self.tried: list[tuple[int, Trajectory, Violation, bool]] = []  # (stage, plan, violation of the problem as posed, feasible)
        self.stages: list[tuple[str, str, int]] = []
        self.cut: tuple[int, Trajectory] | None = None  # a stage stopped by the budget, resumed next
        self.evaluations, self.cpu_s, self.budget_hit, self.deadline_hit = 0, 0.0, False, False
        self._best: tuple[tuple, Trajectory] | None = None

    @property
    def finished(self) -> bool:
        return (not self.order and self.cut is None) or self.deadline_hit

    def advance(self, max_evaluations: int | None = None) -> None:
        c0, used = time.process_time(), 0
        self.budget_hit = False
        while not self.finished:
            left = None if max_evaluations is None else max_evaluations - used
            if left is not None and left <= 0:
                self.budget_hit = True
                break
            if self.deadline_s is not None and self.cpu_s + time.process_time() - c0 >= self.deadline_s:
                self.deadline_hit = True
                break
            i, warm = self.cut if self.cut is not None else (self.order.pop(0), _warm(self.tried, self.warm))
            resume = warm.extras.get("resume") if self.cut is not None and warm is not None and self.ladder.resumes else None
            posed = relaxed(self.problem, LADDER[i])
            traj = self._solve(posed, warm, left, self.cpu_s + time.process_time() - c0, resume)
            n = int(traj.extras.get("evaluations", 1))
            used += n
            self.stages.append((LADDER[i].name, traj.status, n))
            v = violation(traj, self.problem)  # posed differs from it only in bounds and final speed
            entry = (i, traj, v, feasible(traj, posed, v.clearance_m))
            if resume is not None:
                self.tried[-1] = entry  # the same solve, further on
            else:
                self.tried.append(entry)
            stopped = bool(traj.extras.get("budget_hit", False)) or bool(traj.extras.get("deadline_hit", False))
            resumable = self.ladder.resumes and "resume" in traj.extras
            self.cut = (i, traj) if stopped and (resumable or not entry[3]) else None
            if self.tried[-1][3]:
                self.order = [j for j in self.order if j < i]  # only tighter stages after a feasible one
        self.evaluations += used
        self.cpu_s += time.process_time() - c0

    def _solve(self, problem: Problem, warm: Trajectory | None, left: int | None, cpu_used: float, resume) -> Trajectory:
        kw: dict = {}
        if resume is not None:
            kw["resume"] = resume
        if self.ladder.counts and left is not None:
            kw["max_evaluations"] = left
        if self.ladder.takes_deadline and self.deadline_s is not None:
            kw["deadline_s"] = (self.deadline_s - cpu_used) * (1.0 - RESERVE)
        return self.ladder.planner.solve(problem, warm, **kw)

    def best(self) -> Trajectory:
        """The plan so far, with its `Outcome` (a run that has not solved anything yet has none)."""
        if not self.tried:
            raise RuntimeError("the ladder has not solved anything yet: advance() it first")
        if self._best is not None and self._best[0] == (len(self.tried), self.evaluations):
            return self._best[1]  # nothing new: the same object (sim/plan_manager.py tells adopted plans by identity)
        ok = [t for t in self.tried if t[3]]
        clear = [t for t in self.tried if t[2].clear]
        if ok:
            i, traj, v, _ = min(ok, key=lambda t: t[0])
            name = LADDER[i].name
        else:
            i, traj, v, _ = min(clear or self.tried, key=lambda t: (t[2].bounds, -t[2].clearance_m))
            name = LEAST_VIOLATION
        outcome = Outcome(
            rung=name,
            stage=i,
            feasible=bool(ok),
            admissible=v.clear,
            budget_hit=self.budget_hit,
            deadline_hit=self.deadline_hit,
            evaluations=self.evaluations,
            violation=v,
            final_speed=self.problem.xf[4] * LADDER[i].final_speed,
            stages=tuple(self.stages),
        )
        status = traj.status if name == "none" else f"{name}: {traj.status}"
        extras = {**traj.extras, "outcome": outcome, "stage": i}
        best = replace(traj, success=bool(ok), status=status, cpu_time_s=self.cpu_s, extras=extras)
        self._best = ((len(self.tried), self.evaluations), best)
        return best


def _warm(tried, warm: Trajectory | None) -> Trajectory | None:
    """The next stage's warm start: the last feasible plan, else the least violating so
    far, else the caller's."""
    feasible_ = [t for t in tried if t[3]]
    if feasible_:
        return feasible_[-1][1]
    return min(tried, key=lambda t: (not t[2].clear, t[2].bounds))[1] if tried else warm
