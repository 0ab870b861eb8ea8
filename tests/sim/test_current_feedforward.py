"""The controller's feed-forward of the ground velocity a plan's speeds do not give
(control/smc.py), in the loop: online-gusty seed 145 (one of the seeds the feed-forward was
tuned on), where the current turns by about 0.1 m/s after the last re-plan (none is made in
the final 10 s). With the feed-forward the vehicle arrives within Eq. (67); without it the
timing and sway loops take the change up only through their errors and the vehicle is
more than 0.6 m off the DS at T (measured: 0.97 m, 0.45 m short and 0.87 m abeam; the sway
loop's 6 N is below the sway drag of the 0.1 m/s the gust asks for)."""

from __future__ import annotations

import pytest

from auvdock.control.smc import ControlModel, SlidingModeController
from auvdock.scenarios import load_scenario
from auvdock.sim.simulation import RunConfig, build_world, run

pytestmark = pytest.mark.slow


def test_the_feed_forward_takes_a_late_gust_that_the_loops_alone_do_not():
    scenario, config = load_scenario("online-gusty"), RunConfig(seed=145, terminal=False)
    fed, _ = run(scenario, config)
    assert fed.docked and fed.drho_m < 0.4 and fed.dpsi_deg < 9.0

    class WithoutFeedForward(SlidingModeController):  # a controller of its own class flies by its own command
        def command(self, est, sp):
            sp.extra_velocity = (0.0, 0.0)
            return super().command(est, sp)

    world = build_world(scenario, config)
    bare, _ = run(scenario, config, world=world, controller=WithoutFeedForward(ControlModel.from_vehicle(world.params.nominal()), config.gains))
    assert not bare.docked and bare.drho_m > 0.6
