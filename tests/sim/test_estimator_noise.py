"""The estimator's noise (sim/estimator.py): first-order Gauss-Markov with the stated
one-sigma and correlation time, a constant bias per run with the stated sigma, channels
independent. Measured over a long draw with the vehicle at rest (the truth constant), so
the estimate minus the truth is the noise alone."""

import math

import numpy as np
import pytest

from auvdock.sim.estimator import Estimator
from auvdock.sim.noise import EstimatorNoise
from auvdock.sim.world import World

DT = 0.02  # the control step
NOISE = EstimatorNoise(
    position=0.05, depth=0.02, attitude=math.radians(0.3), heading=math.radians(0.5), velocity=0.01, rate=math.radians(0.1),
    position_bias=0.04, heading_bias=math.radians(1.0), correlation_time=0.5,
)  # fmt: skip
SIGMA = np.array([NOISE.position] * 2 + [NOISE.depth] + [NOISE.attitude] * 2 + [NOISE.heading] + [NOISE.velocity] * 3 + [NOISE.rate] * 3 + [NOISE.velocity] * 3)
STEPS = 60_000  # 1200 s: 2400 correlation times


@pytest.fixture(scope="module")
def world():
    return World()


def flat(e) -> tuple[float, ...]:
    return (*e.position, *e.euler, *e.nu, *e.v_ground)


def errors(world, noise: EstimatorNoise, seed: int, steps: int = STEPS) -> tuple[np.ndarray, Estimator]:
    est = Estimator(world, noise, seed=seed, dt=DT)
    rows = []
    for _ in range(steps):
        truth, seen = est.estimate()
        rows.append(
            [
                a - b
                for a, b in zip(
                    (*seen.position, *seen.euler, *seen.nu, *seen.v_ground), (*truth.position, *truth.euler, *truth.nu, *truth.v_ground), strict=True
                )
            ]
        )
    return np.asarray(rows), est


@pytest.fixture(scope="module")
def draw(world):
    return errors(world, NOISE, seed=11)


def test_sigma_per_channel(draw):
    e, est = draw
    offset = e.mean(axis=0)
    # the noise about the run's constant bias has the stated one-sigma (about 1200 independent
    # samples a channel at this correlation time: the sample sigma within 6%)
    assert np.std(e - offset, axis=0) == pytest.approx(SIGMA, rel=0.06)
    # the bias is on the horizontal position and the heading only, and the mean error is it
    bias = np.zeros(15)
    bias[[0, 1, 5]] = est.bias_p[0], est.bias_p[1], est.bias_psi
    assert np.all(np.abs(offset - bias) < 4 * SIGMA / math.sqrt(STEPS * DT / (2 * NOISE.correlation_time)))


def test_correlation_time(draw):
    """The autocorrelation of a Gauss-Markov process falls as exp(-lag / tau): measured at
    lags of 0.1 to 1 s, pooled over the 15 channels, tau within 8% of 0.5 s."""
    e, _ = draw
    z = (e - e.mean(axis=0)) / e.std(axis=0)
    for lag_s in (0.1, 0.5, 1.0):
        k = round(lag_s / DT)
        rho = float(np.mean(z[k:] * z[:-k]))
        tau = -lag_s / math.log(rho)
        assert tau == pytest.approx(NOISE.correlation_time, rel=0.08), (lag_s, rho)


def test_channels_are_independent(draw):
    e, _ = draw
    c = np.corrcoef(e, rowvar=False)
    off = c[~np.eye(15, dtype=bool)]
    assert np.max(np.abs(off)) < 0.12  # 1200 independent samples: |r| of independent channels ~ 0.03


def test_white_noise_has_no_memory(world):
    e, _ = errors(world, EstimatorNoise(**{**NOISE.__dict__, "correlation_time": 0.0}), seed=3, steps=20_000)
    z = (e - e.mean(axis=0)) / e.std(axis=0)
    assert abs(float(np.mean(z[1:] * z[:-1]))) < 0.02  # 20 000 x 15 samples: sd of the estimate 0.002
    assert np.std(e, axis=0) == pytest.approx(SIGMA, rel=0.03)


def test_the_bias_is_drawn_with_its_sigma(world):
    """One constant bias per run: over 2000 seeds its sample sigma is the stated one (within 5%)."""
    runs = [Estimator(world, NOISE, seed=s, dt=DT) for s in range(2000)]
    xy = np.array([r.bias_p[:2] for r in runs]).ravel()
    psi = np.array([r.bias_psi for r in runs])
    assert np.std(xy) == pytest.approx(NOISE.position_bias, rel=0.05) and abs(np.mean(xy)) < 4 * NOISE.position_bias / math.sqrt(len(xy))
    assert np.std(psi) == pytest.approx(NOISE.heading_bias, rel=0.05)
    assert all(r.bias_p[2] == 0.0 for r in runs)  # depth from the pressure sensor: no bias


def test_no_noise_is_the_truth(world):
    e, _ = errors(world, EstimatorNoise.none(), seed=1, steps=10)
    assert not e.any()
