"""USBL fixes of the docking station's position (the paper's Sec. 5.3, Eq. 68).

The perceived DS position is the true one scaled by (1 + delta), delta ~ N(0, sigma(D)^2)
with sigma(D) = k D^2 and D the range from the vehicle to the DS, so fixes sharpen as the
vehicle closes in (k = 4.1e-6 /m^2: 7% at 130 m, 0.7% at 40 m, 0.04% at 10 m).
Decision: Eq. (68) writes one delta; we draw it independently per coordinate, as the
errors of a USBL fix are (the paper is silent on it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class UsblModel:
    period: float = 20.0  # s between fixes (t_sample)
    sigma_coeff: float = 4.1e-6  # 1/m^2, sigma(D) = sigma_coeff D^2
    min_remaining: float = 15.0  # s: no re-plan closer to T than this (the final approach)


class Usbl:
    def __init__(self, model: UsblModel, true_position, rng: np.random.Generator):
        self.model = model
        self.true = np.asarray(true_position, dtype=float)
        self.rng = rng

    def fix(self, vehicle_position) -> np.ndarray:
        """One perceived DS position (3) for the vehicle's current true position, Eq. (68)."""
        D = float(np.linalg.norm(self.true - np.asarray(vehicle_position, dtype=float)))
        delta = self.rng.normal(0.0, self.model.sigma_coeff * D * D, 3)
        return self.true * (1.0 + delta)
