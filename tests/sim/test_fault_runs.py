"""A dead lateral thruster in the offline scenario at t = 30 s (the issue's case), flown
whole: the plan re-made within the reduced limits (Tr and the yaw-rate bound, sim/faults.py)
and the cross-track handed to the heading (control/smc.py) dock per Eq. (67), and the
fault is declared in the result. Seed 1000: not among the seeds the two were tuned on."""

from dataclasses import replace

import pytest

from auvdock.scenarios import load_scenario
from auvdock.sim.faults import Fault
from auvdock.sim.simulation import RunConfig, run


@pytest.mark.slow
@pytest.mark.parametrize("thruster", ["lat_fore", "lat_aft"])
def test_a_dead_lateral_thruster_at_30_s_still_docks(thruster):
    base = load_scenario("offline")
    scenario = replace(base, faults=(Fault(thruster, "dead", 30.0),))
    result, _ = run(scenario, RunConfig(seed=1000, noise=scenario.estimator, terminal=False))
    assert [f["actuator"] for f in result.faults] == [thruster] and result.faults[0]["declared_t_s"] == pytest.approx(30.0)
    limits = result.faults[0]["limits_left"]
    assert limits["Tr_max"] < 0.55 * base.problem.limits.Tr_max  # one thruster's lever arm of two
    assert result.docked and result.dpsi_deg < 9.0 and result.drho_m < 0.6, (result.drho_m, result.dpsi_deg)
