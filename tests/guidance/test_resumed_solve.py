"""A solve cut into slices by its evaluation budget goes on where it stopped (anytime
re-planning, sim/plan_manager.py): the solver (guidance/levmar.py), IDVD's search over its
starts and penalty weights (guidance/idvd.py) and the relaxation ladder
(guidance/relaxation.py) make the same steps whatever the slices, as one solve left to
run. Before this, each slice restarted the penalty continuation and the solver's damping
and secant term: in slices of 25 evaluations a re-plan through a 4 m gap never became
clear of the zones in its 1000 evaluations, where one solve cleared them in 192."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from auvdock.guidance import levmar
from auvdock.guidance.idvd import IDVD
from auvdock.guidance.relaxation import RelaxedPlanner
from auvdock.scenarios import load_scenario


def rosenbrock(x):
    """Rosenbrock's valley as residuals, with the transposed Jacobian."""
    f = np.array([10.0 * (x[1] - x[0] ** 2), 1.0 - x[0]])
    return f, np.array([[-20.0 * x[0], -1.0], [10.0, 0.0]])


def test_the_solver_resumed_makes_the_steps_of_one_solve():
    lo, hi = np.array([-2.0, -2.0]), np.array([2.0, 0.9])  # the upper bound on x[1] is active at the end
    whole = levmar.solve(rosenbrock, np.array([-1.2, 1.0]), lo, hi, max_nfev=200)
    res, used, calls = levmar.solve(rosenbrock, np.array([-1.2, 1.0]), lo, hi, max_nfev=3), 0, 0
    while res.message == levmar.BUDGET:
        used, calls = used + res.nfev, calls + 1
        res = levmar.solve(rosenbrock, res.x, lo, hi, max_nfev=res.state.nfev + 3, state=res.state)
    assert calls > 3  # it was cut several times
    assert np.array_equal(res.x, whole.x) and res.message == whole.message
    assert used + res.nfev == whole.nfev
    on_bound = minimize_scalar(lambda x0: float(np.sum(rosenbrock([x0, 0.9])[0] ** 2)), bounds=(0.0, 1.0), method="bounded", options={"xatol": 1e-10})
    assert res.x[1] == pytest.approx(0.9) and res.x[0] == pytest.approx(on_bound.x, abs=1e-5)  # the constrained minimum


@pytest.mark.parametrize("slice_", [7, 25])
def test_the_ladder_in_slices_returns_what_one_solve_returns(slice_):
    """A problem no stage can meet (the offline mission in 50 s) climbs the whole ladder:
    in slices of 7 or 25 evaluations it ends on the very plan of one solve, after as many
    evaluations."""
    hopeless = replace(load_scenario("offline").problem, T=50.0)
    ladder = RelaxedPlanner(IDVD(30))
    whole = ladder.solve(hopeless, max_evaluations=600)
    run = ladder.start(hopeless)
    while not run.finished and run.evaluations < 600:
        run.advance(min(slice_, 600 - run.evaluations))
    sliced = run.best()
    a, b = whole.extras["outcome"], sliced.extras["outcome"]
    assert len(b.stages) > len({s[0] for s in b.stages})  # stages were cut and resumed
    assert a.evaluations == b.evaluations > 100 and a.rung == b.rung
    assert np.array_equal(whole.params, sliced.params)
    assert a.violation == b.violation
