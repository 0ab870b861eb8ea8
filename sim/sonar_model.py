"""The forward-looking sonar's parameters and the geometry of its fan (numpy only: the
scenario loader builds them, and `auvdock plan` never imports MuJoCo). The sensor that
casts the fan is sim/sonar.py, which documents the model."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SonarModel:
    """The sonar's parameters (SI, radians; scenario keys `[sonar]`, docs/scenarios.md)."""

    rate: float = 5.0  # Hz, pings per second
    range: float = 50.0  # m
    hfov: float = math.radians(120.0)  # rad, horizontal field of view
    vfov: float = math.radians(20.0)  # rad, vertical
    beams_h: int = 128
    beams_v: int = 8
    range_sigma: float = 0.05  # m, one sigma
    p_detect: float = 0.9  # probability a ray that hits returns an echo

    def directions(self) -> np.ndarray:
        """Unit rays (beams_h * beams_v, 3) in the sonar's frame (x forward, y starboard, z down)."""
        A, E = np.meshgrid(self.azimuths, self.elevations)
        return np.stack([np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)], axis=-1).reshape(-1, 3)

    @property
    def azimuths(self) -> np.ndarray:
        """The beams' azimuths (rad, positive to starboard), one per column of the fan."""
        return _spread(self.hfov, self.beams_h)

    @property
    def elevations(self) -> np.ndarray:
        """The beams' elevations (rad, positive down), one per row of the fan."""
        return _spread(self.vfov, self.beams_v)

    @property
    def beam_spacing(self) -> float:
        """The larger angle between neighbouring rays (rad): the gap a return may hide in."""
        return max(self.hfov / max(self.beams_h - 1, 1), self.vfov / max(self.beams_v - 1, 1))

    def outline(self) -> np.ndarray:
        """The fan's edge at full range as a closed polyline (sonar frame), for the recording."""
        a, e = self.hfov / 2, self.vfov / 2
        edge = [(az, el) for el in (-e, e) for az in np.linspace(-a, a, 9)[:: 1 if el < 0 else -1]]
        rim = np.array([[math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)] for az, el in edge]) * self.range
        return np.vstack([np.zeros(3), rim, np.zeros(3)])


def _spread(fov: float, n: int) -> np.ndarray:
    """n angles evenly over fov, centred on 0 (a full turn without repeating its ends)."""
    if n == 1:
        return np.zeros(1)
    return np.linspace(-fov / 2, fov / 2, n, endpoint=fov < 2 * math.pi - 1e-9)
