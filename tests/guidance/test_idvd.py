"""IDVD (Sec. 4) on the paper's offline scenario (Eq. 37) and a second scenario."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from auvdock.guidance.idvd import IDVD, _basis, boundary_matrix
from auvdock.guidance.problem import Obstacle, wrap_angle
from auvdock.guidance.propagate import propagate
from auvdock.scenarios import load_scenario
from auvdock.sim.dock import TOLERANCE


def check_bcs(traj, problem):
    s0, sf = traj.states[0], traj.states[-1]
    for got, want in ((s0, problem.x0), (sf, problem.xf)):
        d = np.subtract(got, want)
        d[3] = wrap_angle(d[3])
        assert np.max(np.abs(d)) < 1e-6, d  # Eqs. (5)-(6): x, y, z, psi, u, w, r
    assert np.max(np.abs(traj.controls[0] - problem.controls0)) < 1e-3  # Eq. (11)
    assert np.max(np.abs(traj.controls[-1] - problem.controlsf)) < 1e-3  # Eq. (12)
    assert abs(traj.t[-1] - traj.t[0] - problem.T) < 0.1


def check_bounds(traj, problem):
    lim = problem.limits
    assert np.all(np.abs(traj.controls) <= 1.01 * lim.T_max)  # (14), 1% tolerance
    assert np.all(np.abs(traj.states[:, 6]) <= 1.01 * lim.r_max)  # (13)
    assert np.all(traj.states[:, 2] > 0)
    assert np.all(np.diff(traj.t) > 0)


def test_boundary_matrix_matches_finite_differences_of_the_basis():
    """Eq. (55): the coefficients solved from random BCs reproduce them; derivatives by FD."""
    A = boundary_matrix()
    rng = np.random.default_rng(1)
    rhs = rng.normal(size=8)
    coef = np.linalg.solve(A, rhs)
    h = 2e-4
    for end, rows in ((0.0, (0, 2, 4, 6)), (1.0, (1, 3, 5, 7))):
        s = end + h * np.arange(-3, 4)
        y = _basis(s, 0) @ coef
        d1 = (y[4] - y[2]) / (2 * h)
        d2 = (y[4] - 2 * y[3] + y[2]) / h**2
        d3 = (y[5] - 2 * y[4] + 2 * y[2] - y[1]) / (2 * h**3)
        assert y[3] == pytest.approx(rhs[rows[0]], abs=1e-9)
        assert d1 == pytest.approx(rhs[rows[1]], rel=1e-5, abs=1e-5)
        assert d2 == pytest.approx(rhs[rows[2]], rel=1e-4, abs=1e-4)
        assert d3 == pytest.approx(rhs[rows[3]], rel=1e-3, abs=1e-3)
    # the erratum of Eq. (55): b2's third-derivative entries are -8 pi^3 (at 0), -8 pi^3 cos(2 pi) (at 1)
    assert A[6, 7] == pytest.approx(-8 * math.pi**3)
    assert A[7, 6] == pytest.approx(math.pi**3)


@pytest.mark.parametrize("n", [25, 50, 75])
def test_offline_boundary_conditions_and_bounds(idvd_offline, offline, n):
    traj = idvd_offline[n]
    assert traj.success, traj.status
    check_bcs(traj, offline)
    check_bounds(traj, offline)


def test_offline_cost_near_the_optimum(idvd_offline):
    """J of Eq. (16) at N = 50: the issue's 0.215 bound (the LGL 7-state optimum is ~0.206)."""
    assert idvd_offline[50].J <= 0.215
    assert idvd_offline[50].J > 0.19  # a J below the optimal benchmark would mean a broken J


def test_open_loop_propagation_meets_table_2_targets(idvd_offline, offline):
    for n, drho, dpsi in ((25, 0.6, 9.0), (50, 0.1, 0.5), (75, 0.1, 0.5)):
        _, err = propagate(idvd_offline[n], offline)
        assert err.drho_m <= drho and err.dpsi_deg <= dpsi, (n, err)


@pytest.mark.slow
def test_inverse_dynamics_agree_with_forward_integration(idvd_offline, offline):
    """Integrate Eqs. (1)-(4) in the virtual domain with IDVD's own controls (no interpolation).
    To rtol 1e-9 the integration's own error is 3e-8 m and 4e-9 (measured against 1e-10,
    which takes 4.8k evaluations of IDVD to this one's 3.1k), far inside what is asserted."""
    gen = IDVD(50)
    p = idvd_offline[50].params
    m = offline.model
    cx, cy = offline.current

    def f(s, x):
        pts = np.array([s, min(s + 1e-7, 1.0), max(s - 1e-7, 0.0)])
        ev = gen.evaluate(offline, p, s=pts)
        t = ev["t"][0]
        g = (t[1] - t[2]) / (pts[1] - pts[2])
        Tu, Tw, Tr = ev["controls"][0, 0]
        _, _, _, psi, u, w, r = x
        du, dw, dr = m.accelerations(u, w, r, Tu, Tw, Tr)
        return g * np.array([u * math.cos(psi) + cx, u * math.sin(psi) + cy, w, r, du, dw, dr])

    sol = solve_ivp(f, (0.0, 1.0), np.array(offline.x0), rtol=1e-9, atol=1e-9, dense_output=True)
    s = np.linspace(0, 1, 11)
    ev = gen.evaluate(offline, p, s=s)
    got = sol.sol(s).T
    want = ev["states"][0]
    assert np.max(np.linalg.norm(got[:, :3] - want[:, :3], axis=1)) < 1e-4
    assert np.max(np.abs(got[:, 3:] - want[:, 3:])) < 1e-6


def test_second_scenario_other_bcs_and_current():
    problem = load_scenario("crosscurrent").problem
    assert problem.current[1] < 0
    traj = IDVD(50).solve(problem)
    assert traj.success, traj.status
    check_bcs(traj, problem)
    check_bounds(traj, problem)
    _, err = propagate(traj, problem)
    assert err.within(TOLERANCE)


def test_warm_start_from_an_earlier_solution(idvd_offline, offline):
    """A USBL update moves the dock by a metre: the warm start converges faster to as good a J."""
    from dataclasses import replace

    traj = idvd_offline[50]
    xf = list(offline.xf)
    xf[0] += 1.0
    xf[1] -= 0.5
    moved = replace(offline, xf=tuple(xf))
    cold = IDVD(50).solve(moved)
    warm = IDVD(50).solve(moved, warm=traj)
    assert warm.success and cold.success
    check_bcs(warm, moved)
    assert warm.J <= cold.J * 1.005
    assert warm.extras["evaluations"] < cold.extras["evaluations"]


def test_replanning_from_a_state_along_the_path(idvd_offline, offline):
    """Eq. (69): the current state and controls become the new initial conditions (11)."""
    from dataclasses import replace

    traj = idvd_offline[50]
    k = 10
    replanned = replace(offline.with_start(traj.states[k], traj.controls[k]), T=offline.T - traj.t[k])
    new = IDVD(50).solve(replanned, warm=traj)
    assert new.success, new.status
    check_bcs(new, replanned)
    check_bounds(new, replanned)
    # the rest of the old plan is still a candidate, so the new J stays close to its remainder
    assert new.J * replanned.T <= 1.05 * traj.J * offline.T


def test_no_fly_zone_on_the_straight_line_is_avoided(offline):
    from dataclasses import replace

    mid = 0.5 * (np.array(offline.x0[:3]) + np.array(offline.xf[:3]))
    ob = Obstacle(tuple(mid), 6.0)
    problem = replace(offline, obstacles=(ob,))
    gen = IDVD(50)
    traj = gen.solve(problem)
    assert traj.success, traj.status
    check_bcs(traj, problem)
    dense = gen.evaluate(problem, traj.params, s=np.linspace(0, 1, 2001))["states"][0, :, :3]
    clearance = np.min(np.linalg.norm(dense - mid, axis=1)) - ob.radius - problem.vehicle_radius
    assert clearance > -0.05  # penalty method: at most a few cm inside the inflated sphere
    assert traj.J > IDVD(50).solve(offline).J  # the detour costs control effort


def test_speed_factor_meets_eq_57_and_maps_the_arc_to_time(idvd_offline, offline):
    """Eq. (57): lambda = 1 with zero slope at both ends; t(tau) integrates 1/lambda to T."""
    traj = idvd_offline[50]
    tau, lam = np.array(traj.extras["tau"]), np.array(traj.extras["speed_factor"])
    assert lam[0] == pytest.approx(1.0) and lam[-1] == pytest.approx(1.0)
    h = 1e-5  # slope at the ends from the generator itself, against the slope mid-arc
    sig = IDVD(50).evaluate(offline, traj.params, s=np.array([0.0, h, 0.5, 0.5 + h, 1.0 - h, 1.0]))["sigma"][0]
    ends, middle = max(abs(sig[1] - sig[0]), abs(sig[5] - sig[4])) / h, abs(sig[3] - sig[2]) / h
    assert ends < 1e-3 * max(middle, 1.0)
    t = np.concatenate([[0.0], np.cumsum(np.diff(tau) * 0.5 * (1 / lam[1:] + 1 / lam[:-1]))])
    assert t[-1] == pytest.approx(offline.T, rel=2e-3)
    assert np.all(lam > 0)


def _no_fly_zone_on_the_line(problem, radius=6.0):
    from dataclasses import replace

    mid = 0.5 * (np.array(problem.x0[:3]) + np.array(problem.xf[:3]))
    return replace(problem, obstacles=(Obstacle(tuple(mid), radius),))


def _overlapping_zones_on_the_line(problem):
    """Three zones on the straight line, the middle one overlapping both others (points of
    the path lie in two zones at once), and one far off it."""
    from dataclasses import replace

    a, b = np.array(problem.x0[:3]), np.array(problem.xf[:3])
    on = [Obstacle(tuple(a + f * (b - a)), r) for f, r in ((0.35, 5.0), (0.5, 6.0), (0.65, 4.0))]
    return replace(problem, obstacles=(*on, Obstacle((a[0], a[1] + 60.0, a[2]), 3.0)))


@pytest.mark.parametrize("case", ["plain", "no-fly zone", "overlapping zones", "rate bound"])
def test_jacobian_matches_central_differences(offline, case):
    """The residuals' exact Jacobian (forward-mode jets) against central differences at
    random parameter vectors; with the no-fly zone (one, and overlapping ones) and the rate
    bound penalties active."""
    gen = IDVD(30, rate_limit=case == "rate bound")
    zoned = {"no-fly zone": _no_fly_zone_on_the_line, "overlapping zones": _overlapping_zones_on_the_line}
    problem = zoned[case](offline) if case in zoned else offline
    rng = np.random.default_rng(7)
    h = 1e-6
    for _ in range(3):
        p = 0.3 * rng.normal(size=gen.n_params)
        p[0] += math.log(0.15)
        ev = gen.evaluate(problem, p, full=False, jac=True)
        if case != "plain":
            assert ev["penalty"] > 1e-3  # the penalty terms whose derivatives are checked are active
        J = ev["jacobian"]
        fd = np.stack(
            [
                (gen.evaluate(problem, p + h * e, full=False)["residuals"][0] - gen.evaluate(problem, p - h * e, full=False)["residuals"][0]) / (2 * h)
                for e in np.eye(p.size)
            ],
            axis=1,
        )
        assert J.shape == fd.shape == (ev["residuals"].shape[1], gen.n_params)
        scale = np.max(np.abs(fd), axis=0)  # each parameter's column on its own scale
        assert np.all(np.max(np.abs(J - fd), axis=0) <= 1e-5 * scale), np.max(np.abs(J - fd), axis=0) / scale


def test_zone_penalty_is_the_sum_of_squared_intrusions_at_the_dense_points(offline):
    """Eq. (15)'s penalty with zones that overlap: the clearance residuals' squares sum to
    the squared relative intrusion into every zone at every one of the 160 points where the
    zones are checked, computed here from the path at those points (the evaluation at
    given arc points, not the dense map the residuals use); their count is one per point
    whatever the number of zones."""
    from dataclasses import replace

    problem = _overlapping_zones_on_the_line(offline)
    gen = IDVD(50)
    rng = np.random.default_rng(3)
    for _ in range(3):
        p = 0.2 * rng.normal(size=gen.n_params)
        p[0] += math.log(0.15)
        ev = gen.evaluate(problem, p, full=False, weight=1.0)
        x = gen.evaluate(problem, p, s=np.linspace(0.0, 1.0, 160))["states"][0, :, :3]
        want = 0.0
        for ob in problem.obstacles:
            a = np.maximum(0.0, 1.0 - np.linalg.norm(x - ob.center, axis=1) / (ob.radius + problem.vehicle_radius))
            want += float(a @ a)
        assert want > 1e-2  # the path runs through the zones
        got = ev["residuals"][0, -160:]
        assert float(got @ got) == pytest.approx(want, rel=1e-9)
    few = gen.evaluate(replace(problem, obstacles=problem.obstacles[:1]), p, full=False)
    assert few["residuals"].shape == ev["residuals"].shape


def test_cpu_deadline_returns_the_best_iterate_so_far(offline):
    """A re-plan bounded in CPU time: past the deadline the solve stops, says so, and its
    trajectory still meets every BC (they hold by construction for any parameters)."""
    problem = _no_fly_zone_on_the_line(offline)
    gen = IDVD(50)
    cold = gen.solve(problem)
    assert cold.success and not cold.extras["deadline_hit"]
    now = gen.solve(problem, deadline_s=0.0)
    assert now.extras["deadline_hit"] and "deadline" in now.status
    assert now.extras["evaluations"] == 1  # the starting point only
    check_bcs(now, problem)
    soon = gen.solve(problem, deadline_s=2e-3)
    assert soon.extras["deadline_hit"] and "deadline" in soon.status
    assert soon.extras["evaluations"] < cold.extras["evaluations"]  # stopped early (how early is timing: benchmarks/)
    check_bcs(soon, problem)
