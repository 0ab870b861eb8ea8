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
    """(result, the bias's horizontal size, the miss in the navigation frame at T: the
    estimated CG's distance to the DS). The estimate is read after the step that reaches T,
    so Eq. (67)'s figures at T are those of the run without the reading."""
    seen: list[float] = []

    def at_T(sim):
        if not seen and sim.steps_done >= sim.n_phys:
            seen.append(float(np.linalg.norm(np.asarray(sim.estimator.estimate()[1].position) - np.asarray(scenario.problem.xf[:3]))))

    sim = Simulation(scenario, RunConfig(seed=seed, noise=noise), observers=[at_T])
    result = sim.run()
    return result, float(np.linalg.norm(sim.estimator.bias_p[:2])), seen[0]


@pytest.mark.slow
def test_a_navigation_bias_cancels_when_the_ds_is_measured_relative_to_the_vehicle():
    """Seed 3's bias is 6.54 m (its draw): offline the vehicle believes itself at the DS at
    T (its estimated miss within Eq. 67's 0.6 m: it starts 6.54 m off its plan in its own
    frame and converges), so it arrives the bias away from it, to within that miss and the
    estimator's other noise (0.05 m); online, the fixes carry the same bias as the vehicle
    and it docks (Eq. 67) about as close as without a bias (0.148 m and 0.147 m). Seed 1
    (1.78 m) was flown before: its online run holds twice and costs 3x the CPU of seed 3's."""
    offline, bias, believed = fly(load_scenario("offline"), 3)
    assert bias > 1.0 and believed < 0.6
    assert abs(offline.drho_m - bias) <= believed + 0.05 and not offline.docked
    online = load_scenario("online")
    result, bias_online, _ = fly(online, 3)
    assert bias_online == pytest.approx(bias)
    assert result.docked and result.drho_m < 0.3, result.drho_m
    unbiased, _, _ = fly(online, 3, EstimatorNoise())
    assert abs(result.drho_m - unbiased.drho_m) < 0.2
