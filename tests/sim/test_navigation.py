"""Dead reckoning without bottom lock (sim/navigation.py), no MuJoCo: the error's spread
against the random walk's closed form drift sqrt(s), no growth with lock, the error kept
after lock returns, lock lost by altitude and by configured outages."""

import math

import numpy as np
import pytest

from auvdock.sim.navigation import DeadReckoning, NavigationDrift


def dead_reckon(model, seabed, path, dt, seed):
    dr = DeadReckoning(model, seabed, np.random.default_rng(seed))
    errors = [list(dr.step(k * dt, p)) for k, p in enumerate(path)]
    return dr, np.array(errors)


def test_the_error_spreads_as_drift_times_the_root_of_the_distance_travelled():
    """200 s at 0.5 m/s (100 m) inside an outage, 0.4 s ticks (the walk's spread does not
    depend on the tick): over 400 seeds the error's
    one-sigma per axis is 0.05 sqrt(100) = 0.5 m (within 10%), its mean zero, and the
    variance the vehicle carries is exactly drift^2 times the distance (0.25 m^2)."""
    model = NavigationDrift(drift=0.05, outages=((0.0, 1000.0),))
    t = np.arange(0.0, 200.0 + 1e-9, 0.4)
    path = np.column_stack([0.5 * t, np.zeros_like(t), np.full_like(t, 5.0)])
    finals = []
    for seed in range(400):
        dr, e = dead_reckon(model, 30.0, path, 0.4, seed)
        finals.append(e[-1])
    finals = np.array(finals)
    assert dr.distance == pytest.approx(100.0, rel=1e-9) and dr.variance == pytest.approx(0.25, rel=1e-9)
    assert np.std(finals, axis=0) == pytest.approx([0.5, 0.5], rel=0.1)
    assert np.all(np.abs(finals.mean(axis=0)) < 4 * 0.5 / math.sqrt(400))


def test_no_growth_with_bottom_lock_and_the_error_kept_after_it_returns():
    """Lock lost only in [10, 20) s: the error is zero before, grows inside, and stays
    constant after (a DVL measures velocity, not position)."""
    model = NavigationDrift(outages=((10.0, 20.0),))
    t = np.arange(0.0, 30.0, 0.02)
    path = np.column_stack([t, t, np.full_like(t, 5.0)])
    _, e = dead_reckon(model, 30.0, path, 0.02, 3)
    assert np.all(e[t < 10.0] == 0.0)
    inside = e[(t >= 10.0) & (t < 20.0)]
    assert np.count_nonzero(np.diff(inside, axis=0)[:, 0]) > 400
    after = e[t >= 20.0]
    assert np.all(after == after[0]) and np.linalg.norm(after[0]) > 0.0


def test_bottom_lock_is_lost_above_the_dvls_altitude():
    model = NavigationDrift(dvl_max_altitude=20.0)
    assert model.active and model.locked(0.0, 19.9) and not model.locked(0.0, 20.1)
    assert not NavigationDrift().active  # the default: always locked, no dead reckoning
    high = np.array([[x, 0.0, 5.0] for x in np.arange(0.0, 50.0, 0.5)])  # 25 m above a 30 m seabed
    low = high + np.array([0.0, 0.0, 15.0])  # 10 m above it
    assert np.linalg.norm(dead_reckon(model, 30.0, high, 0.02, 1)[1][-1]) > 0.0
    assert np.all(dead_reckon(model, 30.0, low, 0.02, 1)[1] == 0.0)
