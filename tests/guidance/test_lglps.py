"""LGLPS benchmark (Sec. 3): the transcription, convergence, the optimal-control structure
of Sec. 3.1, the IDVD-vs-LGLPS comparison of Sec. 5.1."""

import math
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("casadi")  # the test extra installs it; without it these tests cannot run

from auvdock.guidance.idvd import IDVD
from auvdock.guidance.lglps import LGLPS, lgl_differentiation, lgl_nodes, lgl_weights
from auvdock.guidance.problem import Obstacle, wrap_angle
from auvdock.guidance.propagate import propagate
from auvdock.sim.dock import TOLERANCE

pytestmark = pytest.mark.slow  # IPOPT solves of both LGLPS formulations


@pytest.fixture(scope="module")
def solutions(offline, idvd_offline):
    """Each formulation at 15, 25, 50 nodes from IDVD's solution (the paper's Fig. 7), at 75
    from its own 50-node solution (36 IPOPT iterations instead of 107 for the 10-state form;
    the same optimum: J agrees with the IDVD-started solve to 5e-7 of itself, its tolerance). What is asserted of the
    75-node solve holds of any start: IPOPT's convergence, the BCs and bounds, and J."""
    out = {}
    for n in (15, 25, 50, 75):
        for ns in (7, 10):
            guess = out[(50, ns)] if n == 75 else idvd_offline.get(n) or IDVD(n).solve(offline)
            out[(n, ns)] = LGLPS(n, ns).solve(offline, guess)
    return out


def test_lgl_transcription_is_exact_on_polynomials():
    n = 12
    tau = lgl_nodes(n)
    w = lgl_weights(tau)
    D = lgl_differentiation(tau)
    assert tau[0] == -1.0 and tau[-1] == 1.0 and np.all(np.diff(tau) > 0)
    assert w.sum() == pytest.approx(2.0, abs=1e-13)
    p = np.polynomial.Polynomial(np.arange(1.0, n + 1.0))  # degree n - 1
    assert np.allclose(D @ p(tau), p.deriv()(tau), atol=1e-8 * np.abs(p.deriv()(tau)).max())
    q = np.polynomial.Polynomial(np.ones(2 * n - 2))  # degree 2n - 3: Eq. (35) is exact
    assert w @ q(tau) == pytest.approx(q.integ()(1.0) - q.integ()(-1.0), rel=1e-12)


@pytest.mark.parametrize("n", [15, 25, 50, 75])
@pytest.mark.parametrize("ns", [7, 10])
def test_ipopt_converges_and_bcs_hold(solutions, offline, n, ns):
    traj = solutions[(n, ns)]
    assert traj.status == "Solve_Succeeded"
    res = traj.bc_residuals(offline)
    assert res["state0"] < 1e-6 and res["statef"] < 1e-6 and res["arrival_time"] < 1e-9
    if ns == 10:
        assert res["controls0"] < 1e-6 and res["controlsf"] < 1e-6  # Eqs. (11)-(12)
    lim = offline.limits
    assert np.all(np.abs(traj.controls) <= lim.T_max + 1e-6)
    assert np.all(np.abs(traj.states[:, 6]) <= lim.r_max + 1e-6)


def test_cost_converges_with_n_and_10_state_costs_more(solutions):
    for ns in (7, 10):
        assert abs(solutions[(50, ns)].J - solutions[(75, ns)].J) / solutions[(75, ns)].J < 0.01
    for n in (15, 25, 50, 75):
        assert solutions[(n, 10)].J > solutions[(n, 7)].J  # Fig. 16: more constraints, higher J
    assert pytest.approx(0.206, abs=0.002) == solutions[(50, 7)].J


def test_7_state_singular_arc(solutions, offline):
    """Sec. 3.1, Eq. (23): along the middle T_r ~ 0 and r ~ 0 (a straight run); Eq. (18) and
    a constant Hamiltonian (17) there."""
    traj = solutions[(50, 7)]
    mid = (traj.t > 0.2 * offline.T) & (traj.t < 0.8 * offline.T)
    assert np.max(np.abs(traj.controls[mid, 2])) < 0.05 * offline.limits.Tr_max / 20  # < 0.05 N m
    assert np.max(np.abs(traj.states[mid, 6])) < math.radians(0.2)
    lams = [np.array(traj.extras["costates"][k])[mid] for k in ("lambda_x", "lambda_y", "lambda_z")]
    scale = max(np.max(np.abs(lam)) for lam in lams)
    for lam in lams:  # constant up to the LGL costate oscillation the paper notes (Fig. 5)
        assert np.std(lam) < 0.01 * scale
    H = np.array(traj.extras["hamiltonian"])[mid]
    assert np.std(H) < 1e-3 * abs(np.mean(H))


def test_10_state_bang_singular_bang_rates(solutions, offline):
    """Eq. (28): the control rates sit on their bound at departure and arrival, ~0 between."""
    traj = solutions[(50, 10)]
    v = np.array(traj.extras["rates"])
    vmax = offline.limits.dT_max
    assert np.all(np.abs(v[:4, 0]) > 0.98 * vmax)  # surge thrust ramps at the bound
    assert np.any(np.abs(v[-4:, 0]) > 0.98 * vmax)
    mid = (traj.t > 0.25 * offline.T) & (traj.t < 0.75 * offline.T)
    assert np.max(np.abs(v[mid])) < 0.1 * vmax


@pytest.mark.parametrize("n", [50, 75])
def test_10_state_open_loop_meets_eq_67(solutions, offline, n):
    _, err = propagate(solutions[(n, 10)], offline)
    assert err.within(TOLERANCE)


def test_idvd_close_to_the_benchmarks(solutions, offline, idvd_offline):
    """Sec. 5.1: the paper's IDVD was ~24% above its benchmark; ours within 5% / 3%."""
    assert idvd_offline[50].J <= 1.05 * solutions[(50, 7)].J
    rate = IDVD(50, rate_limit=True).solve(offline)
    assert rate.success, rate.status
    rates = np.abs(np.diff(rate.controls, axis=0) / np.diff(rate.t)[:, None])
    assert np.max(rates) <= 1.01 * offline.limits.dT_max
    assert rate.J <= 1.03 * solutions[(50, 10)].J


def test_cold_start_converges(offline):
    traj = LGLPS(25, 10).solve(offline, None)
    assert traj.status == "Solve_Succeeded"


def test_no_fly_zone_is_a_path_constraint(offline):
    mid = 0.5 * (np.array(offline.x0[:3]) + np.array(offline.xf[:3]))
    problem = replace(offline, obstacles=(Obstacle(tuple(mid), 6.0),))
    traj = LGLPS(40, 7, n_obstacles=1).solve(problem, IDVD(40).solve(problem))
    assert traj.status == "Solve_Succeeded"
    d = np.linalg.norm(traj.states[:, :3] - mid, axis=1)
    assert np.min(d) >= 6.0 + problem.vehicle_radius - 1e-6
    assert abs(wrap_angle(traj.states[-1, 3] - offline.xf[3])) < 1e-6
