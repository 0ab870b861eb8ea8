"""The funnel docking station's geometry (paper Fig. 2, Eq. 67).

A cone opens against the approach: its outer end (the mouth) has Eq. 67's 0.6 m radius
and its centre is the DS position; the cone narrows to the throat along the DS heading,
and a tube follows. The vehicle enters travelling along the heading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MOUTH_RADIUS = 0.6  # m, Eq. (67)'s tolerance sphere has this cross-section
THROAT_RADIUS = 0.16  # m, hull radius 0.095 plus clearance
CONE_LENGTH = 0.9  # m
TUBE_LENGTH = 1.4  # m


@dataclass(frozen=True)
class Dock:
    position: tuple[float, float, float]
    heading: float  # rad: the direction the vehicle travels when entering

    @property
    def axis(self) -> np.ndarray:
        return np.array([math.cos(self.heading), math.sin(self.heading), 0.0])

    def distance_to_structure(self, point) -> float:
        """Distance from a point to the funnel's bounding capsule (mouth radius, mouth to tube end)."""
        p0 = np.asarray(self.position, dtype=float)
        d = np.asarray(point, dtype=float) - p0
        s = float(np.clip(d @ self.axis, 0.0, CONE_LENGTH + TUBE_LENGTH))
        return float(np.linalg.norm(d - s * self.axis)) - MOUTH_RADIUS
