"""Uncharted hazards (paper Sec. 2.1, Fig. 3: "potential threats (mines, nets, kelp forest,
sunken-ship debris) that need to be avoided on the way to the DS"): solid shapes in the
MuJoCo scene that the planner is not told of. Only the forward-looking sonar
(sim/sonar.py) finds them, and only what it sees becomes a zone (sim/hazard_map.py).

Four shapes, each a MuJoCo primitive (`Hazard.geom`, added by sim/world.py):

| shape     | stands for             | size keys (m)                        | orientation            |
|-----------|------------------------|--------------------------------------|------------------------|
| `sphere`  | a mine                 | radius                               | -                      |
| `box`     | a wreck, debris field  | length (along yaw), width, height    | yaw                    |
| `capsule` | a pipe, a mooring line | length (of its axis), radius         | yaw, pitch (90: upright) |
| `sheet`   | a net, a kelp line     | length (along yaw), height, thickness| yaw (always vertical)  |

World frame NED: yaw from north towards east, pitch positive nose up (a capsule of pitch
90 deg stands vertical). `distance` is the signed distance of points from the hazard's
surface (negative inside), closed forms written here with numpy only: the scenario loader
checks with it that no hazard overlaps the start or the docking station, without
MuJoCo (`auvdock plan` never imports MuJoCo).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SHAPES = ("sphere", "box", "capsule", "sheet")
SHEET_THICKNESS = 0.05  # m, the default of a sheet's `thickness`: a net's mesh and floats


@dataclass(frozen=True)
class Hazard:
    """One uncharted hazard. `half` holds the shape's half-extents in its own frame:
    sphere (r, r, r); box and sheet (length/2, width/2, height/2) along its (yaw-rotated)
    x, y, z; capsule (length/2 + r, r, r) with `radius` r, its axis along its own x."""

    shape: str
    center: tuple[float, float, float]
    half: tuple[float, float, float]
    yaw: float = 0.0  # rad
    pitch: float = 0.0  # rad, capsules only

    @property
    def radius(self) -> float:
        """A sphere's or a capsule's radius (the smallest half-extent of the others)."""
        return min(self.half)

    @property
    def bounding_radius(self) -> float:
        """The radius of the sphere about `center` that holds the hazard."""
        if self.shape in ("sphere", "capsule"):
            return self.half[0]
        return math.hypot(*self.half)

    def axes(self) -> np.ndarray:
        """The hazard's frame: its rows are its x, y, z axes in the world frame (NED)."""
        cy, sy, cp, sp = math.cos(self.yaw), math.sin(self.yaw), math.cos(self.pitch), math.sin(self.pitch)
        x = np.array([cp * cy, cp * sy, -sp])  # pitch up is towards -z (NED)
        y = np.array([-sy, cy, 0.0])
        return np.array([x, y, np.cross(x, y)])

    def distance(self, points) -> np.ndarray:
        """Signed distance (m) of points (n, 3) or one point from the hazard's surface."""
        p = np.atleast_2d(np.asarray(points, dtype=float)) - np.asarray(self.center, dtype=float)
        if self.shape == "sphere":
            return np.linalg.norm(p, axis=1) - self.half[0]
        local = p @ self.axes().T
        if self.shape == "capsule":
            r = self.radius
            along = np.clip(local[:, 0], -(self.half[0] - r), self.half[0] - r)
            return np.linalg.norm(local - np.outer(along, [1.0, 0.0, 0.0]), axis=1) - r
        q = np.abs(local) - np.asarray(self.half)
        return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)

    def geom(self) -> dict:
        """The MuJoCo geom's type name, size and placement (keyword arguments of MjSpec's
        add_geom, the type as a name: sim/world.py turns it into mjtGeom)."""
        c = list(self.center)
        if self.shape == "sphere":
            return {"type": "sphere", "pos": c, "size": [self.half[0], 0.0, 0.0]}
        if self.shape == "capsule":
            r = self.radius
            a = (self.half[0] - r) * self.axes()[0]
            return {"type": "capsule", "fromto": [*(np.asarray(c) - a), *(np.asarray(c) + a)], "size": [r, 0.0, 0.0]}
        return {"type": "box", "pos": c, "size": list(self.half), "quat": _yaw_quat(self.yaw)}


def _yaw_quat(yaw: float) -> list[float]:
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]


def size_keys(shape: str) -> tuple[str, ...]:
    """The size keys a shape takes (each > 0), in the order of the table above."""
    return {"sphere": ("radius",), "box": ("length", "width", "height"), "capsule": ("length", "radius"), "sheet": ("length", "height", "thickness")}[shape]


def make_hazard(shape: str, center, sizes: dict[str, float], yaw: float = 0.0, pitch: float = 0.0) -> Hazard:
    """A hazard from its shape, centre and size keys (m; `size_keys(shape)`; a sheet's
    thickness defaults to SHEET_THICKNESS). Sizes must be > 0 (the scenario loader checks)."""
    center = tuple(float(v) for v in center)
    s = sizes
    if shape == "sphere":
        r = s["radius"]
        return Hazard(shape, center, (r, r, r))
    if shape == "box":
        return Hazard(shape, center, (s["length"] / 2, s["width"] / 2, s["height"] / 2), yaw)
    if shape == "capsule":
        r = s["radius"]
        return Hazard(shape, center, (s["length"] / 2 + r, r, r), yaw, pitch)
    if shape == "sheet":
        return Hazard(shape, center, (s["length"] / 2, s.get("thickness", SHEET_THICKNESS) / 2, s["height"] / 2), yaw)
    raise ValueError(f"unknown hazard shape {shape!r} (have: {', '.join(SHAPES)})")
