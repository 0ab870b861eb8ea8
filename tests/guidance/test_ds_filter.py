"""The DS filter against the truth and the chi-square distribution (no MuJoCo): its
normalised estimation error squared over 1000 draws, the gate against a 20 m outlier,
and the restart after a first fix that lied."""

import math

import numpy as np
import pytest
from scipy import stats

from auvdock.guidance.ds_filter import CHI2_3DOF_999, DsFilter
from auvdock.sim.usbl import Usbl, UsblModel

TRUE_DS = np.array([180.0, 70.0, 11.0])
START = np.array([50.0, 50.0, 5.0])
NAV_SIGMA = 0.03  # m, the navigation's one-sigma at each ping (per axis)


def approach(n_fixes: int = 12) -> np.ndarray:
    """Transducer positions every 10 s on a straight run from the start to 11 m short of the DS."""
    u = (TRUE_DS - START) / np.linalg.norm(TRUE_DS - START)
    end = TRUE_DS - 11.0 * u
    return START + np.linspace(0.0, 1.0, n_fixes)[:, None] * (end - START)


CHART_SIGMA = np.array([5.0, 5.0, 0.5])  # the chart's one-sigma per axis (sim/ds_tracker.py's default)


def cov_at(model: UsblModel, p, z):
    """The fix z's covariance function for the filter (as sim/ds_tracker.py builds it)."""
    return lambda ds, P: model.covariance(ds, P, p, NAV_SIGMA**2, fix=z)


def fly(model: UsblModel, rng, draws: int):
    """Per draw and fix: the filter's error, covariance and outcome; the filter starts from a
    chart drawn about the truth, fixes as the sensor gives them (the DS relative to the
    transducer, plus the navigation's error at the ping)."""
    path = approach()
    errors, covs = np.zeros((draws, len(path), 3)), np.zeros((draws, len(path), 3, 3))
    rejected = np.zeros((draws, len(path)), dtype=bool)
    for i in range(draws):
        usbl, f = Usbl(model, TRUE_DS, rng), DsFilter()
        f.start(TRUE_DS + rng.normal(0.0, 1.0, 3) * CHART_SIGMA, np.diag(CHART_SIGMA**2))
        for j, p in enumerate(path):
            nav_error = rng.normal(0.0, NAV_SIGMA, 3)
            z = p + nav_error + (usbl.fix(p) - p)
            rejected[i, j] = f.update(z, cov_at(model, p + nav_error, z)).outcome == "rejected"
            errors[i, j], covs[i, j] = f.x - TRUE_DS, f.P
    return errors, covs, rejected


@pytest.fixture(scope="module", params=["range_bearing", "per_axis", "scalar"])
def flights(request):
    """1000 draws of the approach per error model (shared by the NEES and the gate-rate tests)."""
    return request.param, fly(UsblModel(error=request.param), np.random.default_rng(20), 1000)


@pytest.mark.slow
def test_nees_over_1000_draws_lies_within_the_chi_square_bounds(flights):
    """The average NEES over N = 1000 draws at each fix, times N, is chi-square with 3N
    degrees of freedom for a consistent filter: inside its two-sided 99% interval at every
    fix (the navigation error is part of each fix: the truth is the world DS). Before the
    chart start and the scalar model's error along the fix's own ray, Eq. (68)'s first
    fixes gave an average NEES up to 4.4 (scalar) against these bounds of 2.7-3.3."""
    error, (e, P, _) = flights
    draws = e.shape[0]
    nees = np.einsum("dki,dkij,dkj->dk", e, np.linalg.inv(P), e).mean(axis=0)
    lo, hi = stats.chi2.ppf([0.005, 0.995], 3 * draws) / draws
    assert np.all((lo < nees) & (nees < hi)), (error, nees.round(3), lo, hi)


@pytest.mark.slow
def test_the_gate_refuses_good_fixes_at_its_nominal_rate(flights):
    """Every fix here is good (no outlier): the gate at the chi-square 99.9% quantile must
    refuse 0.1% of them, so over 12000 fixes the count lies inside the binomial's 99.9%
    interval (before: 0.4-0.6% of the good fixes of online-harsh were refused)."""
    error, (_, _, rejected) = flights
    n = rejected.size
    lo, hi = stats.binom.ppf([0.0005, 0.9995], n, 0.001)
    assert lo <= rejected.sum() <= hi, (error, int(rejected.sum()), lo, hi, rejected.sum(axis=0))


def test_the_gate_is_the_chi_square_quantile():
    assert stats.chi2.ppf(0.999, 3) == pytest.approx(CHI2_3DOF_999, abs=0.005)


@pytest.mark.parametrize("error, ranges", [("range_bearing", (10.0, 150.0)), ("scalar", (10.0, 60.0))])
def test_an_injected_20_m_outlier_never_moves_the_estimate(error, ranges):
    """A converged filter (three good fixes at the range) meets a fix 20 m from the truth in
    a random direction: rejected, the estimate and its covariance unchanged bit for bit.
    At these ranges 20 m is more than 5 sigma of the fix (0.75 m and 2.9 m at most)."""
    rng = np.random.default_rng(3)
    model = UsblModel(error=error)
    for _ in range(300):
        D = rng.uniform(*ranges)
        u = rng.normal(size=3)
        p = TRUE_DS - D * u / np.linalg.norm(u)
        usbl, f = Usbl(model, TRUE_DS, rng), DsFilter()
        for _ in range(3):
            z = usbl.fix(p)
            f.update(z, cov_at(model, p, z))
        x, P = f.x.copy(), f.P.copy()
        v = rng.normal(size=3)
        bad = TRUE_DS + 20.0 * v / np.linalg.norm(v)
        step = f.update(bad, cov_at(model, p, bad))
        assert step.outcome == "rejected" and step.moved == 0.0
        assert np.array_equal(f.x, x) and np.array_equal(f.P, P)


def test_a_first_fix_that_lied_is_dropped_after_two_good_fixes_agree():
    """The filter starts from a fix 30 m off; the next good fixes are all refused by the
    gate until two agree with each other, then it restarts from them, near the truth."""
    model = UsblModel(error="range_bearing")
    p = TRUE_DS - np.array([60.0, 0.0, 0.0])
    rng = np.random.default_rng(5)
    usbl, f = Usbl(model, TRUE_DS, rng), DsFilter()
    liar = TRUE_DS + np.array([0.0, 30.0, 0.0])
    f.update(liar, cov_at(model, p, liar))
    outcomes = []
    for _ in range(4):
        z = usbl.fix(p)
        outcomes.append(f.update(z, cov_at(model, p, z)).outcome)
    assert outcomes[:2] == ["rejected", "reset"] and outcomes[2:] == ["accepted", "accepted"]
    e = f.x - TRUE_DS
    assert float(e @ np.linalg.solve(f.P, e)) < stats.chi2.ppf(0.999, 3)


def test_predict_adds_the_navigation_drift_to_the_horizontal_axes_only():
    f = DsFilter()
    f.start(TRUE_DS, np.eye(3) * 0.04)
    f.predict(0.25)
    assert np.allclose(np.diag(f.P), [0.29, 0.29, 0.04])
    assert f.sigma == pytest.approx(math.sqrt(0.29))


def test_a_first_fix_far_short_cannot_lock_the_gate_out():
    """usbl-2x seed 50104's case, with no chart: Eq. (68) at twice its coefficient, the
    first fix 76 m short (delta = -0.39, 2.8 sigma at 131 m) starts the filter with a sigma
    evaluated at its own short range, and every good fix after it is refused by the gate.
    Two refused good fixes agree with each other under their covariance at their own mean,
    so the filter restarts from them by the third fix and is consistent afterwards (before,
    their agreement was judged at the wrong estimate's range and all 11 were refused)."""
    model = UsblModel(sigma_coeff=8.2e-6)
    path = approach()
    rng = np.random.default_rng(50104)
    for _ in range(50):
        usbl, f = Usbl(model, TRUE_DS, rng), DsFilter()
        liar = TRUE_DS * (1.0 - 76.0 / np.linalg.norm(TRUE_DS))
        f.update(liar, cov_at(model, path[0], liar))
        outcomes = []
        for p in path[1:]:
            z = usbl.fix(p)
            outcomes.append(f.update(z, cov_at(model, p, z)).outcome)
        assert "reset" in outcomes[:3], outcomes
        assert outcomes.count("rejected") <= 3, outcomes
        e = f.x - TRUE_DS
        assert float(e @ np.linalg.solve(f.P, e)) < CHI2_3DOF_999, (e, outcomes)


def test_a_near_fix_far_sharper_than_the_estimate_is_tentative_and_a_lie_is_dropped_by_the_next_two():
    """online-harsh seed 88's case in closed form. The estimate is 1.0 m off the truth along
    x, known to 0.67 m per axis; a lie 1.66 m off at 9 m claims 0.09 m. Against P + R its
    d2 is 0.66^2 / (0.67^2 + 0.09^2) = 0.95, inside any honest gate, and it is taken; by its
    own covariance alone it is 0.66^2 / 0.09^2 = 53.8 > 16.27, so the step is tentative.
    The estimate then sits at the lie, claimed to about 0.09 m: the two good fixes after it
    are refused (d2 about 1.66^2 / (2 x 0.09^2) = 170), agree with each other, and the
    filter restarts on them, at the truth. A good fix against an estimate as sharp as its
    claim (0.3 m off, known to 0.35 m; the fix 0.05 m off, known to 0.3 m: 0.25^2 / 0.3^2 =
    0.69) is not tentative."""

    def cov(ds, P):
        return np.eye(3) * 0.09**2

    f = DsFilter()
    f.start([1.0, 0.0, 0.0], np.eye(3) * 0.67**2)
    lie = f.update([1.66, 0.0, 0.0], cov)
    assert lie.outcome == "accepted" and lie.tentative
    assert lie.d2 == pytest.approx(0.66**2 / (0.67**2 + 0.09**2 + 1e-6), rel=1e-9)
    assert CHI2_3DOF_999 < 0.66**2 / 0.09**2
    assert f.x[0] == pytest.approx(1.66 - 0.66 * 0.0081 / (0.4489 + 0.0081), abs=1e-3)
    good = [np.array([0.02, -0.01, 0.0]), np.array([-0.03, 0.02, 0.01])]
    outcomes = [f.update(z, cov).outcome for z in good]
    assert outcomes == ["rejected", "reset"]
    assert np.linalg.norm(f.x) < 0.05

    sharp = DsFilter()
    sharp.start([0.3, 0.0, 0.0], np.eye(3) * 0.35**2)
    step = sharp.update([0.05, 0.0, 0.0], lambda ds, P: np.eye(3) * 0.3**2)
    assert step.outcome == "accepted" and not step.tentative
