"""What a plan is worth now: one measure for every candidate, the plan in force included.

A plan is judged against the DS as it is known now (the latest DS estimate), not the DS it
was made for: a plan made a minute ago for a fix since corrected by 15 m is a plan that
misses by 15 m, however feasible it was then. The measure, in Eq. (67)'s units:

    score = |aim - DS estimate| / 0.6 m + |wrap(psi_aim - psi_DS)| / 9 deg + BOUND_WEIGHT * excess

(0.6 m and 9 deg: the dock's Eq. 67 tolerance, models/docking_station.toml, handed in.)

`aim` is where the plan ends (its last node's position and heading, as planned: the
terminal correction of sim/active_plan.py does not change a plan's score), and `excess`
the largest relative control or yaw-rate bound excess against the problem as posed
(guidance/relaxation.py's `Violation.bounds`, 0 within the bounds). One score unit is a
miss at Eq. (67)'s tolerance; `BOUND_WEIGHT` = 5 makes a plan 20% over a bound worth one
such miss: the vehicle's actuators have 25% headroom over the guidance's T_u bound
(25 N for 20 N) and the tracking controller absorbs a short excess, while a miss of the
tolerance is a failed docking. So a new plan that reaches the estimate 2% over a bound
(score 0.1) beats an old one that misses it by 2 m (3.3); an old plan that misses by 5 cm
(0.08) is kept against a new one 2% over (0.1).

Zones are not weighed: a plan that enters a zone's margin is not admissible at all
(guidance/relaxation.py) and has no score. Lower is better; ties go to the newer plan (it
starts from the state the vehicle is in).
"""

from __future__ import annotations

import math

import numpy as np

from .problem import wrap_angle

BOUND_WEIGHT = 5.0


def miss(aim_position, aim_heading: float, ds_position, ds_heading: float) -> tuple[float, float]:
    """The plan's terminal miss of the DS estimate: (m, deg)."""
    d = np.asarray(aim_position, dtype=float) - np.asarray(ds_position, dtype=float)
    return float(np.linalg.norm(d)), abs(math.degrees(wrap_angle(aim_heading - ds_heading)))


def score(aim_position, aim_heading: float, ds_position, ds_heading: float, bound_excess: float, tolerance) -> float:
    """The module docstring's measure (lower is better; inf for a plan with nothing finite).
    `tolerance` is Eq. (67)'s (anything with `position_m` and `heading_deg`: the dock's)."""
    rho, psi = miss(aim_position, aim_heading, ds_position, ds_heading)
    value = rho / tolerance.position_m + psi / tolerance.heading_deg + BOUND_WEIGHT * bound_excess
    return value if math.isfinite(value) else math.inf
