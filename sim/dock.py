"""The funnel docking station's geometry and Eq. (67)'s docking tolerances (paper Fig. 2), from
models/docking_station.toml: a cone opening against the approach, its outer end (the
mouth) centred on the DS position, narrowing to the throat along the DS heading, then a
tube. The vehicle enters travelling along the heading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..models import table

_DS = table("docking_station.toml")
MOUTH_RADIUS = float(_DS["mouth_radius"])  # m, Eq. (67)'s tolerance sphere has this cross-section
THROAT_RADIUS = float(_DS["throat_radius"])
CONE_LENGTH = float(_DS["cone_length"])
TUBE_LENGTH = float(_DS["tube_length"])
RODS = int(_DS["rods"])


@dataclass(frozen=True)
class Tolerance:
    """Eq. (67): docked when, at the arrival time, the CG lies within `position_m` of the DS
    position (the sphere whose cross-section is the funnel's mouth) and the heading within
    `heading_deg` of the DS heading (the cone's entrance angle). The heading bound is kept
    in degrees beside Eq. (67)'s errors, which are reported in degrees (`dpsi_deg`)."""

    position_m: float
    heading_deg: float

    def admits(self, drho_m: float, dpsi_deg: float) -> bool:
        return drho_m <= self.position_m and dpsi_deg <= self.heading_deg

    def __str__(self) -> str:
        return f"{self.position_m:g} m / {self.heading_deg:g} deg"


TOLERANCE = Tolerance(float(_DS["tolerance"]["position_m"]), float(_DS["tolerance"]["heading_deg"]))  # models/docking_station.toml


def funnel_rods() -> list[np.ndarray]:
    """The funnel as RODS polylines in the DS frame (x along the DS heading, origin at the
    mouth's centre): each rod runs mouth -> throat (the cone) -> tube end. The MuJoCo scene
    builds its capsules and the recording draws its lines from these."""
    rods = []
    for k in range(RODS):
        a = 2 * math.pi * k / RODS
        ca, sa = math.cos(a), math.sin(a)
        rods.append(
            np.array(
                [
                    [0.0, MOUTH_RADIUS * ca, MOUTH_RADIUS * sa],
                    [CONE_LENGTH, THROAT_RADIUS * ca, THROAT_RADIUS * sa],
                    [CONE_LENGTH + TUBE_LENGTH, THROAT_RADIUS * ca, THROAT_RADIUS * sa],
                ]
            )
        )
    return rods


@dataclass(frozen=True)
class Dock:
    position: tuple[float, float, float]
    heading: float  # rad: the direction the vehicle travels when entering
    tolerance: Tolerance = TOLERANCE  # Eq. (67)

    def to_world(self, points) -> np.ndarray:
        """Points (n, 3) in the DS frame to the world frame."""
        c, s = math.cos(self.heading), math.sin(self.heading)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return np.asarray(points, dtype=float) @ R.T + np.asarray(self.position, dtype=float)

    def funnel_strips(self) -> list[np.ndarray]:
        """The funnel's rods (`funnel_rods`) and its mouth ring as polylines in the world frame:
        what the recording and the report's figures draw."""
        a = np.linspace(0, 2 * math.pi, 33)
        ring = np.column_stack([np.zeros_like(a), MOUTH_RADIUS * np.cos(a), MOUTH_RADIUS * np.sin(a)])
        return [self.to_world(rod) for rod in funnel_rods()] + [self.to_world(ring)]

    @property
    def axis(self) -> np.ndarray:
        return np.array([math.cos(self.heading), math.sin(self.heading), 0.0])

    def distance_to_structure(self, point) -> float:
        """Distance from a point to the funnel's bounding capsule (mouth radius, mouth to tube end)."""
        p0 = np.asarray(self.position, dtype=float)
        d = np.asarray(point, dtype=float) - p0
        s = float(np.clip(d @ self.axis, 0.0, CONE_LENGTH + TUBE_LENGTH))
        return float(np.linalg.norm(d - s * self.axis)) - MOUTH_RADIUS
