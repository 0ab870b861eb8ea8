"""The compiled tick (sim/tick.py) flies the numbers the objects' own methods give, bit for
bit, its rare paths included: the same run stepped once by the compiled tick and once by
the methods alone (`Simulation._compiled` off: the plan's setpoint, the controller's command,
the commander's apply, the log's append), through a dead thruster and a stuck fin (the
allocation saturates: the redistribution is Python's) and a vehicle moved 5 m off its path
(the traveling WP's sphere misses the path ahead: the tick falls back to the methods). That
both equal the code before the kernels is tests/sim/test_seeded_runs.py's to say."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np

from auvdock.scenarios import load_scenario
from auvdock.sim import simulation
from auvdock.sim.faults import Fault
from auvdock.sim.simulation import RunConfig, Simulation
from auvdock.sim.tick import MISSED, SATURATED

SHORT = str(Path(__file__).resolve().parents[1] / "data" / "short.toml")
FAULTS = (Fault("lat_fore", "dead", 2.0), Fault("fin_top", "stuck", 1.0, math.radians(5.0)))


def flown(compiled: bool, ticks: int, moved_at: int) -> Simulation:
    scenario = load_scenario(SHORT)
    sim = Simulation(replace(scenario, faults=FAULTS), RunConfig(seed=2, noise=scenario.estimator))
    sim._compiled = compiled
    for k in range(ticks):
        if k == moved_at:  # 5 m to starboard of the path, at once
            sim.world.data.qpos[1] += 5.0
            mujoco.mj_forward(sim.world.model, sim.world.data)
        assert sim.step()
    return sim


def test_the_compiled_tick_gives_the_methods_numbers_bit_for_bit(monkeypatch):
    seen: dict[int, int] = {}
    tick = simulation.tick

    def counted(*args):
        flag = tick(*args)
        seen[flag] = seen.get(flag, 0) + 1
        return flag

    monkeypatch.setattr(simulation, "tick", counted)
    fast = flown(True, 400, 300)
    assert seen.get(SATURATED, 0) > 0 and seen.get(MISSED, 0) > 0, seen  # both rare paths were taken
    slow = flown(False, 400, 300)
    assert sum(seen.values()) == 400  # the compiled run flew every tick through the kernel (the methods' none)
    a, b = fast.log(), slow.log()
    for name in ("t", "position", "quat", "euler", "nu", "wp", "reference", "command", "thrust", "fins", "water"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert fast.commander.saturated.tolist() == slow.commander.saturated.tolist()
    assert fast.plans.current.twp.state.tolist() == slow.plans.current.twp.state.tolist()
    assert fast.plans.current.state.tolist() == slow.plans.current.state.tolist()
