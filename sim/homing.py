"""The short-range homing sensor of the terminal phase: a camera in the vehicle's nose that
sees a light on the DS axis at the far end of the tube (optical terminal homing, the class
used on funnel docks of REMUS-size vehicles), from models/docking_station.toml `[homing]`.

A measurement is the light's position relative to the camera in the body frame, as the
camera gives it: azimuth and elevation (each with Gaussian noise of `bearing_sigma`) and a
range (from the light's known size in the image; Gaussian noise of `range_sigma` times the
range). It comes at `rate_hz` (held between frames), only when the light lies within
`fov` of the body x axis and within `range_m`; otherwise there is none. Drawn from its own
seeded generator, so a run's homing noise is the same on every machine.

Decision: one light on the axis, not a pattern of lights for a full pose: the DS heading
is surveyed and known (the plans aim at it too), so the relative position is all the
terminal law needs; the vehicle's own attitude estimate turns it into the world frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..models import table

_H = table("docking_station.toml")["homing"]


@dataclass(frozen=True)
class HomingModel:
    rate_hz: float = float(_H["rate_hz"])
    fov: float = math.radians(float(_H["fov_deg"]))  # rad, half-angle about the body x axis
    range_m: float = float(_H["range_m"])
    bearing_sigma: float = math.radians(float(_H["bearing_sigma_deg"]))  # rad
    range_sigma: float = float(_H["range_sigma"])  # fraction of the range


class HomingSensor:
    """Measurements of the DS light from the nose camera, every `every` control ticks."""

    def __init__(self, model: HomingModel, light_world, camera_body, rng: np.random.Generator, dt_c: float):
        self.model, self.rng = model, rng
        self.light = np.asarray(light_world, dtype=float)
        self.camera = np.asarray(camera_body, dtype=float)  # the camera's position in the body frame
        self.every = max(1, int(round(1.0 / (model.rate_hz * dt_c))))
        self.frames = 0  # measurements taken

    def measure(self, k: int, position, R) -> np.ndarray | None:
        """At control tick k (a frame every `every` ticks), the light's noisy position in the
        body frame from the true body origin `position` and attitude `R` (body to world);
        None between frames, outside the field of view or beyond the range."""
        if k % self.every:
            return None
        m = self.model
        rel = R.T @ (self.light - (position + R @ self.camera))
        rng = float(np.linalg.norm(rel))
        if rng > m.range_m or rng == 0.0 or math.acos(max(-1.0, min(1.0, rel[0] / rng))) > m.fov:
            return None
        n = self.rng.standard_normal(3)
        az = math.atan2(rel[1], rel[0]) + m.bearing_sigma * n[0]
        el = math.asin(rel[2] / rng) + m.bearing_sigma * n[1]
        r = rng * (1.0 + m.range_sigma * n[2])
        self.frames += 1
        return np.array([r * math.cos(el) * math.cos(az), r * math.cos(el) * math.sin(az), r * math.sin(el)])
