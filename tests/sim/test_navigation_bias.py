"""What a navigation bias does to the arrival error (docs/architecture.md, frames): the
plan, the DS estimate and the controller live in the vehicle's navigation frame. With the
DS measured relative to the vehicle (USBL fixes added to the navigated position) a bias
of metres cancels; with the DS charted in world coordinates (offline) it goes straight
into the arrival error."""

import numpy as np
import pytest

from auvdock.scenarios import load_scenario
from auvdock.sim.noise import EstimatorNoise
from auvdock.sim.simulation import RunConfig, Simulation

BIASED = EstimatorNoise(position_bias=2.0)  # one-sigma 2 m per horizontal axis, drawn once per run


def fly(scenario, seed, noise=BIASED):
    sim = Simulation(scenario, RunConfig(seed=seed, noise=noise))
    result = sim.run()
    return result, float(np.linalg.norm(sim.estimator.bias_p[:2]))


@pytest.mark.slow
def test_a_navigation_bias_cancels_when_the_ds_is_measured_relative_to_the_vehicle():
    """Seed 1's bias is 1.78 m (its draw): offline the vehicle arrives that far from the
    DS, as it believes itself there (within 0.15 m of the bias); online, the fixes carry the
    same bias as the vehicle and it docks (Eq. 67) about as close as without a bias."""
    offline, bias = fly(load_scenario("offline"), 1)
    assert bias > 1.0
    assert offline.drho_m == pytest.approx(bias, abs=0.15) and not offline.docked
    online = load_scenario("online")
    result, bias_online = fly(online, 1)
    assert bias_online == pytest.approx(bias)
    assert result.docked and result.drho_m < 0.3, result.drho_m
    unbiased, _ = fly(online, 1, EstimatorNoise())
    assert abs(result.drho_m - unbiased.drho_m) < 0.2
