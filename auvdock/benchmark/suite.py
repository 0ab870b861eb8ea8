"""The benchmark's suite: a fixed, versioned list of named conditions, each a scenario plus
a campaign draw set (auvdock/campaign/draws.py), flown by every planner under the same seeds.

The version says what the suite holds: a condition is added (never changed in place) when
the simulator gains what it needs, and the version grows with it, so that scores of one
version compare with each other. Version 1 held the first eleven rows below (and
gusty-strong); version 2 adds online-harsh, usbl-failures and random-fault, the USBL and
fault draws that landed after it; version 3 holds the same rows, online-harsh's scenario
changed in place (its USBL re-interrogates while the DS estimate is too poor to dock on,
`[usbl] seek`), so that its scores of version 2 do not compare:

| condition | scenario | draws | what is hard about it |
|---|---|---|---|
| nominal | offline | seeds | nothing: the paper's offline case (Eq. 37), estimator noise only |
| paper-mc | offline | both, hydro 0.1 | the paper's Monte Carlo (Sec. 5.2): start and dock drawn, 10% hydrodynamics |
| currents | crosscurrent | currents | the current's mean speed (0.25 +- 0.1 m/s) and direction (+-20 deg) drawn |
| gusty | gusty | seeds | a Gauss-Markov current unknown to the guidance |
| gusty-strong | gusty-strong | seeds | the same at one-sigma 0.2 m/s |
| shear | shear | seeds | a current that changes with depth |
| online | online | seeds | the DS known only by USBL fixes, six no-fly zones (Sec. 5.3) |
| online-gusty | online-gusty | seeds | the online case in the gusty current |
| harsh-usbl | online, [usbl] below | seeds | range-bearing fixes 4x noisier in range, 5x in bearing, every 20 s |
| thruster-dead | offline, [[faults]] below | seeds | the fore lateral thruster dead from t = 30 s |
| fin-stuck | offline, [[faults]] below | seeds | the top rudder stuck at 5 deg from t = 20 s |
| hazards | offline | hazards | 1-4 uncharted hazards on or beside the route, found by the sonar |
| online-harsh | online-harsh | seeds | the built-in harsh USBL scenario (lost pings, outliers) |
| usbl-failures | online | usbl | each trial's ping-loss and outlier probabilities drawn |
| random-fault | offline | faults | one tunnel thruster dead or fin stuck, at a drawn time |

The two sizes: `quick` (10 seeds per condition by default) and `full` (200, the paper's
trials per set). Every condition runs with campaign seed 0: trial k flies seed k.

Decisions: harsh-usbl's numbers (2% of the slant range, 1 deg per bearing angle, a fix every
20 s) are those of a low-cost USBL in shallow water, against the 0.5% and 0.2 deg of a
survey-grade one (the [usbl] defaults); the faults are one of each kind the controller
handles (a thruster lost, a fin held), declared early enough to matter; the currents
condition flies crosscurrent, not offline: offline's current (0.25, 0.25) m/s already sits
near its start speed of 0.3 m/s, the paper's bound on each component (Sec. 2.2), so that
any draw stronger than the mean would be refused.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

from ..errors import FieldError

SUITE_VERSION = 3
SIZES = {"quick": 10, "full": 200}  # default seeds per condition
MAX_SEEDS = 10_000


@dataclass(frozen=True)
class Condition:
    """A named condition: a scenario, tables laid over its own, and a draw set."""

    name: str
    scenario: str  # a built-in scenario
    set: str  # a campaign draw set
    summary: str
    hydro: float | None = None  # the set's default when None
    tables: dict = field(default_factory=dict)  # tables that replace the scenario's (a [usbl], [[faults]])

    @property
    def changes_scenario(self) -> bool:
        return bool(self.tables)

    def scenario_tables(self, base: dict) -> dict:
        """The condition's scenario tables: `base` (the scenario's) with its own laid over."""
        return {**copy.deepcopy(base), **copy.deepcopy(self.tables)}


HARSH_USBL = {"period_s": 20.0, "error": "range_bearing", "range_sigma": 0.02, "bearing_sigma_deg": 1.0}

CONDITIONS: tuple[Condition, ...] = (
    Condition("nominal", "offline", "seeds", "the paper's offline case, estimator noise only"),
    Condition("paper-mc", "offline", "both", "the paper's Monte Carlo: start and dock drawn, 10% hydrodynamics", hydro=0.1),
    Condition("currents", "crosscurrent", "currents", "the current's mean speed and direction drawn"),
    Condition("gusty", "gusty", "seeds", "a Gauss-Markov current unknown to the guidance"),
    Condition("gusty-strong", "gusty-strong", "seeds", "a Gauss-Markov current of one-sigma 0.2 m/s, unknown to the guidance"),
    Condition("shear", "shear", "seeds", "a current that changes with depth"),
    Condition("online", "online", "seeds", "the DS known by USBL fixes, six no-fly zones"),
    Condition("online-gusty", "online-gusty", "seeds", "the online case in a gusty current"),
    Condition("harsh-usbl", "online", "seeds", "range-bearing USBL fixes, 2% range, 1 deg bearing, every 20 s", tables={"usbl": HARSH_USBL}),
    Condition(
        "thruster-dead",
        "offline",
        "seeds",
        "the fore lateral thruster dead from t = 30 s",
        tables={"faults": [{"actuator": "lat_fore", "kind": "dead", "t_s": 30.0}]},
    ),
    Condition(
        "fin-stuck",
        "offline",
        "seeds",
        "the top rudder stuck at 5 deg from t = 20 s",
        tables={"faults": [{"actuator": "fin_top", "kind": "stuck", "t_s": 20.0, "angle_deg": 5.0}]},
    ),
    Condition("hazards", "offline", "hazards", "1-4 uncharted hazards on or beside the route, found by the sonar"),
    Condition("online-harsh", "online-harsh", "seeds", "the harsh USBL scenario: lost pings and outliers"),
    Condition("usbl-failures", "online", "usbl", "each trial's USBL ping-loss and outlier probabilities drawn"),
    Condition("random-fault", "offline", "faults", "one tunnel thruster dead or fin stuck, at a drawn time"),
)


def condition_names() -> tuple[str, ...]:
    return tuple(c.name for c in CONDITIONS)


def select(names: list[str] | None) -> tuple[Condition, ...]:
    """The conditions named (every one when None), in the suite's order; FieldError
    `conditions` for a name the suite does not hold."""
    if names is None:
        return CONDITIONS
    unknown = [n for n in names if n not in condition_names()]
    if unknown:
        raise FieldError("benchmark", "conditions", f"unknown condition {unknown[0]!r} (suite version {SUITE_VERSION} holds: {', '.join(condition_names())})")
    return tuple(c for c in CONDITIONS if c.name in names)


def seeds_for(suite: str, seeds: int | None) -> int:
    """Seeds per condition: `seeds`, else the suite size's default."""
    if suite not in SIZES:
        raise FieldError("benchmark", "suite", f"must be one of {', '.join(SIZES)}, got {suite!r}")
    if seeds is None:
        return SIZES[suite]
    if isinstance(seeds, bool) or not isinstance(seeds, int) or not 1 <= seeds <= MAX_SEEDS:
        raise FieldError("benchmark", "seeds", f"must lie in [1, {MAX_SEEDS}], got {seeds}")
    return seeds
