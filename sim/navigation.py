"""Navigation that drifts: the dead-reckoning error of the vehicle's position estimate when
its DVL loses bottom lock (numpy only; sim/estimator.py adds it to the estimate).

With bottom lock the DVL-aided INS holds the position error to the estimator's noise and
bias (sim/noise.py). Without it (above `dvl_max_altitude` over the seabed, or inside a
configured outage) the vehicle dead-reckons, and the horizontal position error performs a
random walk in the distance travelled: each control tick adds N(0, drift^2 ds) per
horizontal axis, ds the distance travelled in the tick, so after s metres of dead
reckoning the one-sigma per axis is drift sqrt(s). The default drift = 0.05 m/sqrt(m)
gives 0.5 m after 100 m (0.5% of the distance) and 0.71 m after 200 m (0.35%), inside the
0.1-1% of distance travelled quoted for DVL-less dead reckoning. Depth comes from the
pressure sensor and does not drift. Regaining lock stops the growth but does not undo
the error: a DVL measures velocity, not position; only a position fix would.

Decision: a random walk (the error's variance grows in proportion to the distance) and not
a constant heading or scale-factor bias (whose error grows in proportion to the distance
itself): it is Markov, so the DS filter (guidance/ds_filter.py) can carry its growth as
process noise exactly (`variance`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class NavigationDrift:
    dvl_max_altitude: float = math.inf  # m above the seabed the DVL holds bottom lock up to
    drift: float = 0.05  # m per sqrt(m) of distance travelled without lock
    outages: tuple[tuple[float, float], ...] = ()  # (start, end) s: no bottom lock inside

    @property
    def active(self) -> bool:
        return math.isfinite(self.dvl_max_altitude) or bool(self.outages)

    def locked(self, t: float, altitude: float) -> bool:
        """Bottom lock at time t at `altitude` m above the seabed."""
        return altitude <= self.dvl_max_altitude and not any(a <= t < b for a, b in self.outages)


class DeadReckoning:
    """The accumulated horizontal position error (`error`, 2) and its variance per axis."""

    def __init__(self, model: NavigationDrift, seabed_depth: float, rng: np.random.Generator):
        self.model = model
        self.seabed = seabed_depth
        self.rng = rng
        self.error = [0.0, 0.0]
        self.variance = 0.0  # m^2 per horizontal axis, the error's variance so far
        self.distance = 0.0  # m travelled without lock
        self.lock = True
        self._last: tuple[float, float] | None = None

    def step(self, t: float, position) -> list[float]:
        """Advance to time t with the vehicle's true CG at `position`; the error now (x, y)."""
        x, y, z = position[0], position[1], position[2]
        last, self._last = self._last, (x, y)
        self.lock = self.model.locked(t, self.seabed - z)
        if last is None or self.lock:
            return self.error
        ds = math.hypot(x - last[0], y - last[1])
        if ds > 0.0:
            s = self.model.drift * math.sqrt(ds)
            dx, dy = self.rng.normal(0.0, s, 2).tolist()
            self.error = [self.error[0] + dx, self.error[1] + dy]
            self.variance += s * s
            self.distance += ds
        return self.error
