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


def fly(model: UsblModel, rng, draws: int):
    """Per draw and fix: the filter's error and covariance; fixes as the sensor gives them
    (the DS relative to the transducer, plus the navigation's error at the ping)."""
    path = approach()
    errors, covs = np.zeros((draws, len(path), 3)), np.zeros((draws, len(path), 3, 3))
    for i in range(draws):
        usbl, f = Usbl(model, TRUE_DS, rng), DsFilter()
        for j, p in enumerate(path):
            nav_error = rng.normal(0.0, NAV_SIGMA, 3)
            z = p + nav_error + (usbl.fix(p) - p)
            ds, P = (z, np.zeros((3, 3))) if f.x is None else (f.x, f.P)
            f.update(z, model.covariance(ds, P, p + nav_error, NAV_SIGMA**2))
            errors[i, j], covs[i, j] = f.x - (TRUE_DS + 0.0), f.P
    return errors, covs


@pytest.mark.slow
@pytest.mark.parametrize("error, consistent_from", [("range_bearing", 0), ("per_axis", 7), ("scalar", 8)])
def test_nees_over_1000_draws_lies_within_the_chi_square_bounds(error, consistent_from):
    """The average NEES over N = 1000 draws at each fix, times N, is chi-square with 3N
    degrees of freedom for a consistent filter: inside its two-sided 99% interval (the
    navigation error is part of each fix: the truth is the world DS). The range-bearing
    model is linear enough at every fix. Eq. (68)'s errors of 7% at the first fix (131 m)
    make sigma(D) = k D^2 evaluated at the first fix's own range a heavy-tailed guess (a
    short fix claims too small a sigma): the filter is over-confident by at most 1.45x at
    the first fixes and consistent from the 8th (per axis; 66 m) and 9th (scalar; 55 m)."""
    draws = 1000
    model = UsblModel(error=error)
    e, P = fly(model, np.random.default_rng(20), draws)
    nees = np.einsum("dki,dkij,dkj->dk", e, np.linalg.inv(P), e).mean(axis=0)
    lo, hi = stats.chi2.ppf([0.005, 0.995], 3 * draws) / draws
    late = nees[consistent_from:]
    assert np.all((lo < late) & (late < hi)), (error, nees.round(3), lo, hi)
    assert np.all(nees < 1.45 * 3.0), nees.round(3)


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
            f.update(z, model.covariance(z if f.x is None else f.x, np.zeros((3, 3)) if f.P is None else f.P, p, NAV_SIGMA**2))
        x, P = f.x.copy(), f.P.copy()
        v = rng.normal(size=3)
        bad = TRUE_DS + 20.0 * v / np.linalg.norm(v)
        step = f.update(bad, model.covariance(f.x, f.P, p, NAV_SIGMA**2))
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
    f.update(liar, model.covariance(liar, np.zeros((3, 3)), p, NAV_SIGMA**2))
    outcomes = []
    for _ in range(4):
        z = usbl.fix(p)
        outcomes.append(f.update(z, model.covariance(f.x, f.P, p, NAV_SIGMA**2)).outcome)
    assert outcomes[:2] == ["rejected", "reset"] and outcomes[2:] == ["accepted", "accepted"]
    e = f.x - TRUE_DS
    assert float(e @ np.linalg.solve(f.P, e)) < stats.chi2.ppf(0.999, 3)


def test_predict_adds_the_navigation_drift_to_the_horizontal_axes_only():
    f = DsFilter()
    f.update(TRUE_DS, np.eye(3) * 0.04)
    f.predict(0.25)
    assert np.allclose(np.diag(f.P), [0.29, 0.29, 0.04])
    assert f.sigma == pytest.approx(math.sqrt(0.29))
