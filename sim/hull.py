"""The vehicle's real size where clearance matters: the planner's no-fly-zone margin.

The planner plans the CG and knows the heading only at its nodes, so it cannot place
the hull; it keeps the CG clear of every zone by `planner_margin(vehicle, allowance)`:
the radius of the sphere about the CG that holds the whole vehicle in any attitude
(`bounding_radius` about the body origin, plus |r_G|, the CG's offset from it), plus a
tracking allowance, how far the closed loop may stray from the plan (scenario key
`[vehicle] tracking_allowance`, default `TRACKING_ALLOWANCE` = 0.3 m; README, "Online
scenario", gives the deviations measured). The run's clearance figure is the vehicle's
own geometry against each zone, measured by MuJoCo (sim/monitor.py).

`bounding_radius` reads the vehicle's MJCF as text, not through MuJoCo: the scenario
loader needs the margin to pose the problem, and `auvdock plan` must not import MuJoCo.
It is a bound: the largest, over the geoms of body "auv" (hull and fins), of the geom's
distance from the body origin plus the radius of the sphere about the geom's frame that
holds it (sphere r, capsule r + h, cylinder sqrt(r^2 + h^2), ellipsoid and box as the
largest semi-axis and the half-diagonal, mesh the farthest vertex). For the REMUS-100
it is the nose tip, 0.67 m; tests check it against MuJoCo's distances.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from functools import cache
from pathlib import Path

from .vehicle import VehicleError, load_vehicle

TRACKING_ALLOWANCE = 0.3  # m, the default of `[vehicle] tracking_allowance`


def _numbers(text: str | None) -> list[float]:
    return [float(v) for v in (text or "").split()]


def _extent(geom, meshes: dict[str, float], file: Path) -> float:
    """The radius of the sphere about the geom's own frame that holds the geom."""
    kind, size = geom.get("type", "sphere"), [*_numbers(geom.get("size")), 0.0, 0.0, 0.0]
    if kind == "mesh":
        if geom.get("mesh") not in meshes:
            raise VehicleError(f"{file}: geom {geom.get('name')}: a mesh needs inline vertices for the planner's margin")
        return meshes[geom.get("mesh")]
    extents = {
        "sphere": size[0],
        "capsule": size[0] + size[1],
        "cylinder": math.hypot(size[0], size[1]),
        "ellipsoid": max(size[:3]),
        "box": math.sqrt(size[0] ** 2 + size[1] ** 2 + size[2] ** 2),
    }
    if kind not in extents:
        raise VehicleError(f"{file}: geom {geom.get('name')}: type {kind!r} has no bound for the planner's margin")
    return extents[kind]


@cache
def bounding_radius(mjcf: Path) -> float:
    """The radius of the sphere about the body origin that holds every geom of body "auv"."""
    root = ET.parse(mjcf).getroot()
    meshes = {}
    for mesh in root.iter("mesh"):
        v = _numbers(mesh.get("vertex"))
        if v:
            meshes[mesh.get("name", "")] = max(math.sqrt(v[i] ** 2 + v[i + 1] ** 2 + v[i + 2] ** 2) for i in range(0, len(v), 3))
    body = next((b for b in root.iter("body") if b.get("name") == "auv"), None)
    if body is None:
        raise VehicleError(f"{mjcf}: no body auv")
    return max(math.sqrt(sum(c * c for c in _numbers(g.get("pos", "0 0 0")))) + _extent(g, meshes, mjcf) for g in body.findall("geom"))


def _euler_axis(geom) -> tuple[float, float, float]:
    """The geom's local z axis in the body frame from its `euler` (degrees, MuJoCo's default
    intrinsic x-y-z sequence); +z without one. Other orientation attributes are refused."""
    if any(geom.get(k) is not None for k in ("quat", "axisangle", "xyaxes", "zaxis")):
        raise VehicleError(f"geom {geom.get('name')}: only euler orientations have a cross-section bound")
    a, b, _ = (math.radians(v) for v in (_numbers(geom.get("euler")) or [0.0, 0.0, 0.0]))
    # R = Rx(a) Ry(b) Rz(c); its third column (Rz leaves z alone)
    return math.sin(b), -math.sin(a) * math.cos(b), math.cos(a) * math.cos(b)


@cache
def cross_radius(mjcf: Path) -> float:
    """The largest distance from the body x axis of any geom of body "auv" (hull and fins):
    what must pass a dock's tube. Exact for spheres, meshes, and ellipsoids and boxes
    unrotated; for a cylinder or capsule of radius r, half length h along the unit axis a,
    |p_yz| + h |a_yz| + r (exact along x). Read as text, like `bounding_radius`."""
    root = ET.parse(mjcf).getroot()
    meshes = {}
    for mesh in root.iter("mesh"):
        v = _numbers(mesh.get("vertex"))
        meshes[mesh.get("name", "")] = max((math.hypot(v[i + 1], v[i + 2]) for i in range(0, len(v), 3)), default=0.0)
    body = next((b for b in root.iter("body") if b.get("name") == "auv"), None)
    if body is None:
        raise VehicleError(f"{mjcf}: no body auv")
    far = 0.0
    for g in body.findall("geom"):
        _, py, pz = _numbers(g.get("pos", "0 0 0"))
        kind, size = g.get("type", "sphere"), [*_numbers(g.get("size")), 0.0, 0.0, 0.0]
        ax, ay, az = _euler_axis(g)
        rotated = abs(ax) > 1e-9 or abs(ay) > 1e-9
        if kind == "mesh":
            reach = math.hypot(py, pz) + meshes.get(g.get("mesh") or "", math.inf)  # exact unrotated at the body's x axis
        elif kind in ("cylinder", "capsule"):
            reach = math.hypot(py, pz) + size[1] * math.hypot(ay, az) + size[0]
        elif kind == "box" and not rotated:
            reach = math.hypot(abs(py) + size[1], abs(pz) + size[2])
        elif kind == "ellipsoid" and not rotated:
            reach = math.hypot(py, pz) + max(size[1], size[2])
        else:
            reach = math.hypot(py, pz) + _extent(g, meshes, mjcf)
        far = max(far, reach)
    return far


def planner_margin(vehicle: str | Path, allowance: float = TRACKING_ALLOWANCE) -> float:
    """The margin the planner adds to every no-fly zone about the CG (Problem.vehicle_radius)."""
    return _hull_reach(str(vehicle)) + allowance


@functools.lru_cache(maxsize=8)
def _hull_reach(vehicle: str) -> float:
    """The hull's bounding radius about the CG, once per vehicle table (a campaign loads
    thousands of trial scenarios of one vehicle; its table and MJCF are package data)."""
    params = load_vehicle(vehicle)
    return bounding_radius(params.mjcf) + math.sqrt(sum(c * c for c in params.rg))
