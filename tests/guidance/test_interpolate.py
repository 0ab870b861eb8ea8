"""PCHIP (guidance/interpolate.py): bit for bit scipy's PchipInterpolator (an independent
implementation of the same formulas) on planned trajectories and on random data with
flat and turning stretches, and the closed forms: a line is reproduced, the nodes are
met, monotone data stay monotone, an extremum at a node is flat there."""

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from auvdock.guidance.idvd import IDVD
from auvdock.guidance.interpolate import Pchip, pchip, resample


def _random_cases(rng, count):
    for k in range(count):
        x = np.unique(rng.uniform(0.0, 100.0, int(rng.integers(2, 40))))
        y = rng.normal(size=(len(x), 10))
        if k % 3 == 0:
            y[rng.integers(0, len(x), 3)] = 0.0  # zero secants: flat nodes
        if k % 4 == 0:
            y = np.cumsum(np.abs(y), axis=0)  # monotone
        if len(x) >= 2:
            yield x, y


def test_the_same_numbers_as_scipy_bit_for_bit(offline):
    rng = np.random.default_rng(19)
    cases = [(tr.t, np.hstack([tr.states, tr.controls])) for tr in (IDVD(n).solve(offline) for n in (10, 25, 50))]
    for x, y in [*cases, *_random_cases(rng, 60)]:
        mine, theirs = Pchip(x, y), PchipInterpolator(x, y, axis=0, extrapolate=False)
        for t in (np.linspace(x[0], x[-1], 601), np.sort(rng.uniform(x[0] - 1.0, x[-1] + 1.0, 200)), x):
            assert np.array_equal(mine(t), theirs(t), equal_nan=True)


def test_closed_forms_line_nodes_monotone_and_flat_extremum():
    x = np.array([0.0, 0.5, 2.0, 2.5, 7.0])
    line = np.column_stack([1.5 - 0.3 * x, 2.0 * x])
    t = np.linspace(0.0, 7.0, 141)
    assert np.allclose(Pchip(x, line)(t), np.column_stack([1.5 - 0.3 * t, 2.0 * t]), atol=1e-12)
    y = np.column_stack([[0.0, 0.1, 3.0, 3.05, 9.0], [1.0, 2.0, 0.5, 0.4, 4.0]])
    p = Pchip(x, y)
    assert np.allclose(p(x), y, rtol=0.0, atol=1e-12)  # the nodes are met (the last one to rounding: it ends an interval)
    assert np.all(np.diff(p(t)[:, 0]) >= 0.0)  # monotone data: a monotone interpolant, no overshoot
    assert p(t)[:, 0].max() <= 9.0 and p(t)[:, 0].min() >= 0.0
    eps = 1e-6  # the second column turns at x = 0.5 (up, then down): flat there
    assert abs(p(np.array([0.5 + eps]))[0, 1] - p(np.array([0.5 - eps]))[0, 1]) < 1e-9
    assert np.isnan(p(np.array([-0.1, 7.1]))).all()


def test_bad_times_are_refused():
    with pytest.raises(ValueError, match="strictly increasing"):
        Pchip([0.0, 1.0, 1.0], np.zeros((3, 2)))
    with pytest.raises(ValueError, match="at least 2"):
        Pchip([0.0], np.zeros((1, 2)))


def test_resample_spans_the_trajectory(offline):
    tr = IDVD(25).solve(offline)
    r = resample(tr, 121)
    assert r.t[0] == tr.t[0] and r.t[-1] == tr.t[-1] and r.states.shape == (121, 7)
    assert np.allclose(pchip(tr)(tr.t), np.hstack([tr.states, tr.controls]), rtol=1e-12, atol=1e-9)
    assert np.allclose(r.states[[0, -1]], tr.states[[0, -1]], rtol=1e-12, atol=1e-9)
