"""USBL fixes of the docking station's position (the paper's Sec. 5.3, Eq. 68).

Eq. (68): the perceived DS position is the true one scaled by (1 + delta),
delta ~ N(0, sigma(D)^2), sigma(D) = k D^2 with D the range from the vehicle to the DS,
so fixes sharpen as the vehicle closes in (k = 4.1e-6 /m^2: 7% at 130 m, 0.7% at 40 m,
0.04% at 10 m).

`error = "scalar"` (the default, the paper's model): ONE delta multiplies all three
coordinates, x_f = 180 (1 + delta), y_f = 70 (1 + delta), z_f = 11 (1 + delta); the
perceived DS slides along the ray from the NED origin through the true DS. The paper's
own check agrees: at 40 m it is "within 1 m horizontally and 0.1 m vertically"
(180 x 0.0066 = 1.2 m, 11 x 0.0066 = 0.07 m).
`error = "per_axis"`: an independent delta per coordinate (the same sigma), a model of a
fix whose bearing is as uncertain as its range; a scenario option, not the paper's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

USBL_ERRORS = ("scalar", "per_axis")


@dataclass(frozen=True)
class UsblModel:
    period: float = 20.0  # s between fixes (t_sample)
    sigma_coeff: float = 4.1e-6  # 1/m^2, sigma(D) = sigma_coeff D^2
    min_remaining: float = 15.0  # s: no re-plan closer to T than this (the final approach)
    error: str = "scalar"  # one of USBL_ERRORS
    replan_budget: float = 0.15  # CPU s each re-plan may take (the first plan, made before the mission clock starts, has none)

    def __post_init__(self):
        if self.error not in USBL_ERRORS:
            raise ValueError(f"USBL error model {self.error!r} is not one of {', '.join(USBL_ERRORS)}")


class Usbl:
    def __init__(self, model: UsblModel, true_position, rng: np.random.Generator):
        self.model = model
        self.true = np.asarray(true_position, dtype=float)
        self.rng = rng

    def fix(self, vehicle_position) -> np.ndarray:
        """One perceived DS position (3) for the vehicle's current true position, Eq. (68)."""
        D = float(np.linalg.norm(self.true - np.asarray(vehicle_position, dtype=float)))
        sigma = self.model.sigma_coeff * D * D
        delta = self.rng.normal(0.0, sigma, 3 if self.model.error == "per_axis" else 1)
        return self.true * (1.0 + delta)
