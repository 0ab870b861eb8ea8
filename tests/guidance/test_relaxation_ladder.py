"""The relaxation ladder (guidance/relaxation.py) on its own, with a stub planner whose
plans are known in advance: which stages it poses, in what order, with which warm
starts and budgets, and which plan and typed outcome it returns. No real solve."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from auvdock.guidance.problem import Limits, Obstacle, Problem, ReducedModel
from auvdock.guidance.relaxation import BOUND_FACTOR, FINAL_SPEED_FACTOR, LADDER, LEAST_VIOLATION, RelaxedPlanner, violation
from auvdock.guidance.trajectory import Trajectory

PROBLEM = Problem(
    x0=(0.0, 0.0, 5.0, 0.0, 0.3, 0.0, 0.0), xf=(40.0, 0.0, 5.0, 0.0, 0.4, 0.0, 0.0), T=120.0,
    model=ReducedModel(m=30.5, Iz=3.45, Xu=-1.0, Xuu=-3.0, Zw=-5.0, Zww=-100.0, Nr=-2.0, Nrr=-3.0),
    limits=Limits(Tu_max=20.0, Tw_max=20.0, Tr_max=20.0, r_max=math.radians(15.0), z_max=math.inf, dT_max=0.5),
)  # fmt: skip


def plan(peak_Tu: float, success: bool = True, evaluations: int = 3, y: float = 0.0, **extras) -> Trajectory:
    """A straight 40 m path (or one `y` m to the side) whose surge force peaks at `peak_Tu`."""
    t = np.linspace(0.0, 120.0, 11)
    states = np.zeros((11, 7))
    states[:, 0], states[:, 1], states[:, 2], states[:, 4] = np.linspace(0.0, 40.0, 11), y, 5.0, 0.35
    controls = np.zeros((11, 3))
    controls[5, 0] = peak_Tu
    return Trajectory("stub", t, states, controls, J=1.0, cpu_time_s=0.0, success=success, status="stub", extras={"evaluations": evaluations, **extras})


class Stub:
    """Answers each posed problem with `answer(problem)`, recording what it was asked."""

    name, nodes = "stub", 11

    def __init__(self, answer, counts: bool = False):
        self.answer, self.calls = answer, []
        if counts:
            self.solve = self._counted  # type: ignore[method-assign]

    def solve(self, problem, warm=None):
        self.calls.append((problem, warm, None))
        return self.answer(problem)

    def _counted(self, problem, warm=None, max_evaluations=None):
        self.calls.append((problem, warm, max_evaluations))
        return self.answer(problem, max_evaluations)


def test_feasible_as_posed_is_one_solve():
    stub = Stub(lambda p: plan(19.0))
    traj = RelaxedPlanner(stub).solve(PROBLEM)
    o = traj.extras["outcome"]
    assert len(stub.calls) == 1 and stub.calls[0][0] is PROBLEM
    assert (o.rung, o.feasible, o.admissible, o.relaxed, o.evaluations) == ("none", True, True, False, 3)
    assert traj.success and traj.status == "stub" and o.final_speed == pytest.approx(0.4)


def test_the_ladder_climbs_to_the_first_feasible_stage():
    """21 N against a 20 N bound is 5% over (more than the 1% tolerance): infeasible as posed and
    with the faster arrival, feasible once the bounds are 10% wider (22 N)."""
    stub = Stub(lambda p: plan(21.0))
    traj = RelaxedPlanner(stub).solve(PROBLEM)
    o = traj.extras["outcome"]
    posed = [c[0] for c in stub.calls]
    assert [p.xf[4] for p in posed] == pytest.approx([0.4, 0.4 * FINAL_SPEED_FACTOR, 0.4 * FINAL_SPEED_FACTOR])
    assert [p.limits.Tu_max for p in posed] == pytest.approx([20.0, 20.0, 20.0 * BOUND_FACTOR])
    assert (o.rung, o.stage, o.feasible, o.relaxed) == ("wider bounds", 2, True, True)
    assert o.violation.controls == pytest.approx(0.05) and o.evaluations == 9
    assert [s[0] for s in o.stages] == [s.name for s in LADDER]
    assert traj.status == "wider bounds: stub" and o.final_speed == pytest.approx(0.5)
    # each stage warm-started from the least violating plan so far (the first: none given)
    assert stub.calls[0][1] is None and stub.calls[1][1] is not None and stub.calls[2][1] is not None


def test_nothing_feasible_returns_the_least_violating_plan_flagged():
    """Every plan fails the planner's own test; the one 2% over is preferred to the 30% one."""
    answers = iter([plan(26.0, success=False), plan(20.4, success=False), plan(23.0, success=False)])
    stub = Stub(lambda p: next(answers))
    traj = RelaxedPlanner(stub).solve(PROBLEM)
    o = traj.extras["outcome"]
    assert (o.rung, o.feasible, o.admissible, traj.success) == (LEAST_VIOLATION, False, True, False)
    assert o.stage == 1 and o.violation.controls == pytest.approx(0.02)
    assert traj.status == "least violation: stub"


def test_a_plan_through_a_zone_is_never_admissible_at_any_rung():
    """Zone of 2 m on the path, the straight plan goes through it; one 10 m aside is clear."""
    zoned = dataclasses.replace(PROBLEM, obstacles=(Obstacle((20.0, 0.0, 5.0), 2.0),))
    answers = iter([plan(19.0), plan(25.0, y=10.0), plan(19.0)])  # feasible-looking but through the zone; clear but 25% over
    stub = Stub(lambda p: next(answers))
    traj = RelaxedPlanner(stub).solve(zoned)
    o = traj.extras["outcome"]
    assert (o.rung, o.feasible, o.admissible) == (LEAST_VIOLATION, False, True)  # the clear one, though over its bounds
    assert float(traj.states[0, 1]) == 10.0 and o.violation.controls == pytest.approx(0.25)
    stub = Stub(lambda p: plan(19.0))  # only plans through the zone
    o = RelaxedPlanner(stub).solve(zoned).extras["outcome"]
    assert not o.admissible and not o.feasible and o.violation.clearance_m < 0


def test_the_evaluation_budget_is_handed_down_and_stops_the_ladder():
    """A planner that counts: 5 evaluations in all, each solve wanting 3."""

    def answer(p, left):
        used = min(3, left)
        return plan(21.0, evaluations=used, budget_hit=used < 3)

    stub = Stub(answer, counts=True)
    traj = RelaxedPlanner(stub).solve(PROBLEM, max_evaluations=5)
    o = traj.extras["outcome"]
    assert [c[2] for c in stub.calls] == [5, 2]  # what was left, handed to each solve
    assert o.budget_hit and o.evaluations == 5 and o.rung == LEAST_VIOLATION


def test_a_warm_start_from_a_relaxed_stage_starts_there():
    """A re-plan while a `wider bounds` plan flies: that stage first, then only tighter ones."""
    warm = plan(21.0, stage=2)
    stub = Stub(lambda p: plan(19.0 if p.limits.Tu_max > 20.0 else 21.0))
    o = RelaxedPlanner(stub).solve(PROBLEM, warm).extras["outcome"]
    assert [c[0].limits.Tu_max for c in stub.calls] == pytest.approx([22.0, 20.0, 20.0])
    assert stub.calls[0][1] is warm and o.rung == "wider bounds"


def test_a_plan_far_beyond_its_bounds_is_not_flyable():
    """A clear plan asking 30 N of a 20 N bound (50% over, past the actuators' 25% headroom)
    is the least violation, admissible but not flyable (the plan manager never puts it in
    place of a voided plan); one 24 N (20% over) is both."""
    stub = Stub(lambda p: plan(30.0, success=False))
    o = RelaxedPlanner(stub).solve(PROBLEM).extras["outcome"]
    assert o.admissible and not o.violation.flyable and o.violation.controls == pytest.approx(0.5)
    answers = iter([plan(30.0, success=False), plan(24.0, success=False), plan(30.0, success=False)])
    stub = Stub(lambda p: next(answers))
    o = RelaxedPlanner(stub).solve(PROBLEM).extras["outcome"]
    assert (o.rung, o.admissible, o.violation.flyable) == (LEAST_VIOLATION, True, True) and o.violation.controls == pytest.approx(0.2)


def test_a_cusp_between_nodes_is_a_yaw_rate_violation():
    """A path that doubles back between two nodes turns its heading by pi there while r at
    every node is small: the heading's node-to-node turn counts as yaw rate. A smooth turn
    at the bound, r_max at every node and the heading following it, is within the bound."""
    smooth = plan(10.0)
    t = smooth.t
    states = smooth.states.copy()
    states[:, 6] = PROBLEM.limits.r_max
    states[:, 3] = PROBLEM.limits.r_max * t
    assert violation(dataclasses.replace(smooth, states=states), PROBLEM).yaw_rate == 0.0
    cusp = smooth.states.copy()
    cusp[1:, 3] = np.pi  # heading reversed from the second node on (12 s later), r zero everywhere
    rate = violation(dataclasses.replace(smooth, states=cusp), PROBLEM).yaw_rate
    assert rate == pytest.approx(np.pi / (t[1] - t[0]) / PROBLEM.limits.r_max - 1.0)
