"""The current estimator (sim/current_estimator.py): its measurement recovers the current
from a navigation solution built with MuJoCo's own rotation, its filter answers a step as
1 - exp(-t / tau), and in the loop with the default navigation noise its error stays
within the noise and lag its docstring predicts."""

import math

import mujoco
import numpy as np
import pytest

from auvdock.control.smc import Estimate
from auvdock.sim.current import CurrentSpec
from auvdock.sim.current_estimator import CurrentEstimator, CurrentEstimatorSettings, CurrentKnowledge
from auvdock.sim.estimator import Estimator
from auvdock.sim.noise import EstimatorNoise
from auvdock.sim.world import World, euler_to_quat

RG = (0.0, 0.0, 0.0196)


def solution(c, euler, nu):
    """The navigation solution of a vehicle moving through water of velocity c: v_ground of
    the CG = c + R (v_r + omega x r_g), R from MuJoCo's quaternion-to-matrix."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, euler_to_quat(*euler))
    v_cg = np.asarray(nu[:3]) + np.cross(nu[3:6], RG)
    return Estimate((0.0, 0.0, 5.0), tuple(euler), tuple(nu), tuple(np.asarray(c) + R.reshape(3, 3) @ v_cg))


def test_measurement_recovers_the_current_at_any_attitude():
    rng = np.random.default_rng(4)
    est = CurrentEstimator(RG, 0.02)
    for _ in range(50):
        c = (*rng.normal(0.0, 0.3, 2), 0.0)
        got = est.measure(solution(c, rng.uniform(-0.5, 0.5, 3) * (1, 1, 6), rng.normal(0.0, 0.4, 6)))
        assert got == pytest.approx(c[:2], abs=1e-12)


def test_filter_answers_a_step_as_a_first_order_lag():
    tau, dt = 2.0, 0.02
    est = CurrentEstimator(RG, dt, CurrentEstimatorSettings(time_constant=tau))
    nu = (0.4, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert est.update(solution((0.1, 0.2, 0.0), (0, 0, 0.3), nu)) == pytest.approx((0.1, 0.2))  # the first measurement
    for k in range(1, 301):
        c = est.update(solution((0.3, 0.2, 0.0), (0, 0, 0.3), nu))
        t = k * dt
        assert c[0] == pytest.approx(0.3 - 0.2 * math.exp(-t / tau), abs=1e-12)


def test_replan_is_due_past_the_threshold_and_the_interval():
    k = CurrentKnowledge(False, RG, 0.02, CurrentEstimatorSettings(time_constant=1e-9, replan_threshold=0.05, min_interval=5.0))
    nu = (0.4, 0.0, 0.0, 0.0, 0.0, 0.0)
    k.update((0.0, 0.0), solution((0.25, 0.25, 0.0), (0, 0, 0), nu))
    k.plan_made(0.0)
    k.update((0.0, 0.0), solution((0.25, 0.29, 0.0), (0, 0, 0), nu))
    assert not k.moved(10.0)  # 0.04 m/s: within the threshold
    k.update((0.0, 0.0), solution((0.25, 0.31, 0.0), (0, 0, 0), nu))
    assert not k.moved(4.0) and k.moved(10.0)  # 0.06 m/s, once 5 s have passed
    known = CurrentKnowledge(True, RG, 0.02)
    assert known.update((0.3, 0.1), solution((0.25, 0.25, 0.0), (0, 0, 0), nu)) == (0.3, 0.1)  # the truth, when known


def test_in_the_loop_the_error_is_the_predicted_noise_and_lag():
    """The vehicle flying straight at 0.45 m/s through a Gauss-Markov current (sigma 0.1 m/s,
    T = 60 s) with the default navigation noise, 120 s: the error's RMS within the
    docstring's noise (7 mm/s per axis through the filter's share) and lag (sigma
    sqrt(2 tau / (T + tau)), 0.018 m/s) together, over 3 seeds."""
    tau, sigma, T = 1.0, 0.1, 60.0
    noise = math.sqrt(2.0) * 0.007 * math.sqrt(1.0 / (1.0 + tau))  # both axes, tau_c = 1 s
    predicted = math.hypot(noise, sigma * math.sqrt(2.0 * tau / (T + tau)))
    errors = []
    for seed in (1, 2, 3):
        world = World(current=CurrentSpec("gauss_markov", (0.25, 0.25), sigma=sigma, time_constant=T).field(seed, 130.0))
        world.set_state((0.0, 0.0, 8.0), (0.0, 0.0, 0.5), (0.45, 0, 0, 0, 0, 0))
        world.data.ctrl[:] = [6.7, 0, 0, 0.3, 0.3, 0, 0, 0, 0]
        nav = Estimator(world, EstimatorNoise(), seed, 0.02)
        est = CurrentEstimator(world.params.rg, 0.02, CurrentEstimatorSettings(time_constant=tau))
        with world.physics():
            for k in range(6000):
                truth, noisy = nav.estimate()
                c = est.update(noisy)
                if k >= 500:  # after the first 10 s
                    errors.append(math.dist(c, nav.true_current[:2]))
                world.step(2)
    rms = math.sqrt(np.mean(np.square(errors)))
    assert 0.6 * predicted < rms < 1.4 * predicted


@pytest.mark.slow
def test_gusty_replans_on_its_own_estimate_without_usbl():
    """`gusty` (no USBL): the first plan and every re-plan are posed with the estimate, never
    the truth; the estimate moving past the threshold asks for re-plans ("current"), and
    the vehicle docks. One run (seed 0, not a tuning seed)."""
    from auvdock.scenarios import load_scenario
    from auvdock.sim.simulation import RunConfig, Simulation

    sim = Simulation(load_scenario("gusty"), RunConfig(seed=0))
    posed = []
    revise = sim.plans.revise

    def spy(cause, stale=False, **changes):
        posed.append((sim.k, changes["current"], sim.estimator.true_current[:2]))
        revise(cause, stale, **changes)

    sim.plans.revise = spy
    result = sim.run()
    assert result.docked and 3 <= result.replans_by_cause.get("current", 0) <= len(posed)  # none in the final seconds
    assert result.current_error_rms_mps <= 0.03 and not result.current_known
    for _, seen, truth in posed:
        assert seen != truth and math.dist(seen, truth) < 0.06  # the estimate, close to the truth
