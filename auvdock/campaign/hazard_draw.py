"""The `hazards` set of trials: one to four uncharted hazards (sim/hazards.py) of random
shape and size on or beside the nominal route, and the forward-looking sonar that finds
them (the scenario's `[sonar]`, or the default one when it has none).

Draw of trial k (numpy.random.default_rng([seed, 5, k]), after the coefficient factors):
the number of hazards, uniform in 1..4; for each, its shape (uniform over sphere, box,
capsule, sheet), its place and its size:
- place: a point of the straight segment from the start to the DS, at a fraction
  U(0.15, 0.8) of the way (15 to 80 m along the offline route: never over the start,
  never in the last 20 m before the DS, where the vehicle lines up with the funnel), moved
  across it horizontally by U(-6, 6) m and in depth by U(-2, 2) m: on the route or beside
  it;
- size, by what each shape stands for: a mine (sphere, radius U(0.5, 1.5) m), a wreck or
  debris (box, U(3, 10) x U(2, 4) x U(2, 4) m, any heading), a pipe or mooring (capsule,
  length U(4, 12) m, radius U(0.1, 0.5) m, lying at any heading or standing upright), a
  net or kelp line (sheet, U(6, 16) m long, U(4, 10) m tall, across the route within
  +-30 deg).
The heave thrust the guidance may plan with is capped at `TW_MAX` = 10 N (`[limits]
Tw_max`, kept if the scenario's is lower), as in the online scenario. Decision, measured on
the tuning trials (campaign seed 1000): a detour under a net or over a pipe is a vertical
manoeuvre, and the reduced model's heave mass (30.5 kg, Sec. 3.3) is less than half the
6-DOF vehicle's with its added mass (66 kg); with the offline scenario's 20 N the plans
asked for heave accelerations the vehicle follows only at half the rate, and 3 of 20 trials
missed Eq. (67) by a depth lag at T (0.6-1.4 m) and one met the net 3 m above its planned
depth; at 10 N those four docked or held clear.

A draw that the scenario loader refuses (a hazard over the start or the funnel) is bad
input: the campaign says so before any trial runs, and names the route's length when it
is under `ROUTE_M` = 30 m. The draw is made for an approach of about 100 m (the built-in
scenarios' are 65 to 132 m): a hazard reaches up to 6.5 m from its centre, placed 15% of
the way from the start and 20% from the DS at the nearest. Measured (`trial_list` of
seeds 0, 1000 and 4000, 200 trials each, tests/data/short.toml with the DS moved to x = L):
on a 12 m route 98 of 600 draws are refused, 25 m 6, 30 m and more none. Decision: the
draw is not scaled to a short route (a wreck or a net does not shrink with the approach,
and the offline draws stay as they are); the refusal says why. The depth is clipped to the water
column, so that the loader's depth rule (a centre between the surface and the seabed)
always holds: every hazard's centre stays `CLEARANCE` = 1 m below the surface and 1 m
above the seabed (`[seabed] depth`; mid-water in a column shallower than 2 m). Decision: a
hazard drawn deeper rests near the seabed rather than being refused, which made `--set
hazards` unusable in shallow water or towards a DS standing near the seabed; the offline
scenario's draws (hazard centres 3.8 to 10.9 m deep over its 30 m seabed) are unchanged.
"""

from __future__ import annotations

import math

import numpy as np

from .draws import Campaign, DrawSet, register

SHAPES = ("sphere", "box", "capsule", "sheet")
TW_MAX = 10.0  # N, the heave thrust a hazards trial plans with (module docstring)
CLEARANCE = 1.0  # m, a hazard centre's least distance from the surface and the seabed
ROUTE_M = 30.0  # m, the shortest route no measured draw was refused on (module docstring)


def _in_water(z: float, seabed: float) -> float:
    """Depth `z` clipped to the water column (module docstring)."""
    top, bottom = CLEARANCE, seabed - CLEARANCE
    return min(max(top, z), bottom) if top <= bottom else seabed / 2


def _size(rng: np.random.Generator, shape: str, route_yaw: float) -> dict:
    if shape == "sphere":
        return {"radius": rng.uniform(0.5, 1.5)}
    if shape == "box":
        return {"length": rng.uniform(3.0, 10.0), "width": rng.uniform(2.0, 4.0), "height": rng.uniform(2.0, 4.0), "yaw_deg": rng.uniform(0.0, 180.0)}
    if shape == "capsule":
        upright = bool(rng.random() < 0.5)
        return {"length": rng.uniform(4.0, 12.0), "radius": rng.uniform(0.1, 0.5), "yaw_deg": rng.uniform(0.0, 180.0), "pitch_deg": 90.0 if upright else 0.0}
    across = math.degrees(route_yaw) + 90.0 + rng.uniform(-30.0, 30.0)
    return {"length": rng.uniform(6.0, 16.0), "height": rng.uniform(4.0, 10.0), "yaw_deg": across}


def draw_hazards(rng: np.random.Generator, tables: dict, c: Campaign) -> dict:
    """The trial's tables with 1-4 hazards and a sonar (the module docstring)."""
    start = np.array([tables["start"][k] for k in ("x", "y", "z")], dtype=float)
    dock = np.array([tables["dock"][k] for k in ("x", "y", "z")], dtype=float)
    route = dock - start
    yaw = math.atan2(route[1], route[0])
    across = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    seabed = float(tables.get("seabed", {}).get("depth", math.inf))
    hazards = []
    for _ in range(int(rng.integers(1, 5))):
        shape = SHAPES[int(rng.integers(len(SHAPES)))]
        p = start + rng.uniform(0.15, 0.8) * route + rng.uniform(-6.0, 6.0) * across
        p[2] = _in_water(p[2] + rng.uniform(-2.0, 2.0), seabed)
        hazards.append({"shape": shape, "x": float(p[0]), "y": float(p[1]), "z": float(p[2]), **{k: float(v) for k, v in _size(rng, shape, yaw).items()}})
    limits = {**tables.get("limits", {})}
    limits["Tw_max"] = min(float(limits.get("Tw_max", TW_MAX)), TW_MAX)
    return {**tables, "limits": limits, "sonar": dict(tables.get("sonar", {})), "hazards": [*tables.get("hazards", []), *hazards]}


def _refused(tables: dict) -> str:
    """What the refusal of a draw adds: the route's length when it is short."""
    length = math.dist(*([float(tables[end][k]) for k in ("x", "y", "z")] for end in ("start", "dock")))
    if length >= ROUTE_M:
        return ""
    made = "the hazards draw is made for a route of about 100 m (hazards up to 13 m long, 15-80% of the way along)"
    return f"{made}: this one is {length:.3g} m, under the {ROUTE_M:g} m from which no measured draw was refused"


register(
    DrawSet(
        "hazards",
        5,
        "1-4 uncharted hazards of random shape and size on or beside the route, found by the sonar",
        draw_hazards,
        "[[hazards]], [sonar]",
        refused=_refused,
    )
)
