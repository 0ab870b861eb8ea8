"""The online guidance's stress suite: variants of the online scenario (Sec. 5.3) one step
outside the distribution it was tuned on, the ones a new user tries first.

Each variant is a change to the built-in `online` scenario and to the run's config, named
so that `python benchmarks/bench_online.py --variant NAME --seeds A:B` runs it. Seeds
0-29 were used to tune the guidance (sim/plan_manager.py, guidance/scoring.py); the
README reports seeds 50000-50199.

- `nominal`: the online scenario as built.
- `usbl-2x`: the USBL sigma coefficient doubled (8.2e-6 /m^2).
- `cross-current`: the same current speed across the route, (0.05, -0.28) m/s.
- `hydro-20`: 20% hydrodynamic error in the unfavourable direction (added mass and
  damping 1.2x, lift 0.8x).
- `offside-start`: the start 40 m to the side of the DS bearing, heading 90 deg off it.
- `moved-dock`: the DS 20 m away from its nominal place (bearing 60 deg) and its
  heading turned by 60 deg (105 deg).
- `narrow-gap`: two more zones of radius 2.5 m, 12 m before the DS, 4.5 m either side
  of its approach axis (a 4 m gap between their surfaces).
- `nav-5x`, `nav-10x`: every one-sigma and bias of the estimator five and ten times its
  default.
- `usbl-2x+cross-current`, `hydro-20+narrow-gap`, `nav-5x+usbl-2x`: combinations.
"""

from __future__ import annotations

import math
from dataclasses import fields, replace

from auvdock.guidance.problem import Obstacle
from auvdock.scenarios import load_scenario
from auvdock.sim.current import CurrentSpec
from auvdock.sim.dock import Dock
from auvdock.sim.estimator import EstimatorNoise
from auvdock.sim.simulation import RunConfig

UNFAVOURABLE = {"added_mass": 1.2, "linear_damping": 1.2, "quadratic_damping": 1.2, "body_lift": 0.8, "fin_lift": 0.8}
TUNING_SEEDS = range(0, 30)
REPORT_SEEDS = range(50000, 50200)


def _usbl_2x(scenario, config):
    return replace(scenario, usbl=replace(scenario.usbl, sigma_coeff=2 * scenario.usbl.sigma_coeff)), config


def _cross_current(scenario, config):
    """The water and the guidance's knowledge of it alike (a constant, known current)."""
    return replace(scenario, problem=replace(scenario.problem, current=(0.05, -0.28)), current=CurrentSpec(mean=(0.05, -0.28))), config


def _hydro_20(scenario, config):
    return scenario, replace(config, uncertainty=dict(UNFAVOURABLE))


def _offside_start(scenario, config):
    p = scenario.problem
    bearing = math.atan2(p.xf[1] - p.x0[1], p.xf[0] - p.x0[0])
    side = bearing - math.pi / 2  # to the left of the bearing, heading along -90 deg off it
    x0 = (p.x0[0] + 40 * math.cos(side), p.x0[1] + 40 * math.sin(side), p.x0[2], bearing - math.pi / 2, *p.x0[4:])
    return replace(scenario, problem=replace(p, x0=x0)), config


def _moved_dock(scenario, config):
    p = scenario.problem
    b = math.radians(60.0)
    xf = (p.xf[0] + 20 * math.cos(b), p.xf[1] + 20 * math.sin(b), p.xf[2], p.xf[3] + math.radians(60.0), *p.xf[4:])
    return replace(scenario, problem=replace(p, xf=xf), dock=Dock(xf[:3], xf[3])), config


def _narrow_gap(scenario, config):
    p = scenario.problem
    c, s = math.cos(p.xf[3]), math.sin(p.xf[3])
    before = (p.xf[0] - 12 * c, p.xf[1] - 12 * s)
    zones = tuple(Obstacle((before[0] - side * 4.5 * s, before[1] + side * 4.5 * c, p.xf[2]), 2.5) for side in (-1, 1))
    return replace(scenario, problem=replace(p, obstacles=p.obstacles + zones)), config


def _nav(factor: float):
    def change(scenario, config):
        base = config.noise
        scaled = {f.name: getattr(base, f.name) * (factor if f.name != "correlation_time" else 1.0) for f in fields(EstimatorNoise)}
        return scenario, replace(config, noise=EstimatorNoise(**scaled))

    return change


SINGLE = {
    "nominal": lambda scenario, config: (scenario, config),
    "usbl-2x": _usbl_2x,
    "cross-current": _cross_current,
    "hydro-20": _hydro_20,
    "offside-start": _offside_start,
    "moved-dock": _moved_dock,
    "narrow-gap": _narrow_gap,
    "nav-5x": _nav(5.0),
    "nav-10x": _nav(10.0),
}
COMBINED = ("usbl-2x+cross-current", "hydro-20+narrow-gap", "nav-5x+usbl-2x")
VARIANTS = (*SINGLE, *COMBINED)


def variant(name: str, seed: int):
    """The online scenario and the run config of variant `name` (parts joined by '+')."""
    scenario, config = load_scenario("online"), RunConfig(seed=seed)
    for part in name.split("+"):
        if part not in SINGLE:
            raise ValueError(f"no stress variant {part!r} (have: {', '.join(VARIANTS)})")
        scenario, config = SINGLE[part](scenario, config)
    return scenario, config
