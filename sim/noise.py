"""The estimator's noise model as data: one-sigma noise per channel, a constant bias per
run and the Gauss-Markov correlation time (sim/estimator.py draws it). A module of its own,
with nothing but the standard library, so that a scenario can carry it without importing
the estimator's numerics."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class EstimatorNoise:
    """One-sigma noise per channel, and a constant bias drawn once per run (same units)."""

    position: float = 0.03  # m, horizontal (INS aided by DVL)
    depth: float = 0.01  # m (pressure sensor)
    attitude: float = math.radians(0.1)  # rad, roll/pitch
    heading: float = math.radians(0.1)  # rad (fibre-optic-gyro INS class)
    velocity: float = 0.005  # m/s (DVL)
    rate: float = math.radians(0.05)  # rad/s (gyro)
    position_bias: float = 0.02  # m
    heading_bias: float = math.radians(0.2)  # rad
    correlation_time: float = 1.0  # s, of the Gauss-Markov noise (0: white)

    @staticmethod
    def none() -> EstimatorNoise:
        return EstimatorNoise(0, 0, 0, 0, 0, 0, 0, 0, 0)

    @staticmethod
    def from_table(table: dict) -> EstimatorNoise:
        """From a scenario's [estimator] table (degrees where a key ends in _deg); None keeps a default."""
        out = {}
        for key, value in table.items():
            if value is None:
                continue
            name = key.removesuffix("_deg").removesuffix("_s")
            out[name] = math.radians(value) if key.endswith("_deg") else value
        return EstimatorNoise(**out)
