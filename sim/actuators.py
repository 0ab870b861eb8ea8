"""Actuator commands: slew-rate limits and saturation on the commanded thrusts and fin
angles, and the thrust-to-command map (force, or propeller speed n with T = k n|n|).

The first-order lags themselves are the MuJoCo actuators' filter dynamics (their
activation is the lagged command; see models/auv.xml and sim/hydrodynamics.py).
"""

from __future__ import annotations

import math

import numpy as np

from .vehicle import FINS, THRUSTERS


class ActuatorCommander:
    """Turns desired thrusts (5, N) and fin angles (4, rad) into MuJoCo controls each control step."""

    def __init__(self, world, dt: float):
        P = world.params
        th = P.thrusters
        self.world = world
        self.dt = dt
        self.max = np.array([th["main_max"]] + [th["tunnel_max"]] * 4 + [P.fins["max"]] * 4)
        self.rate = np.array([th["main_rate"]] + [th["tunnel_rate"]] * 4 + [P.fins["rate"]] * 4)
        self.k = np.array([P.propeller["Tnn"]] + [th["tunnel_kT"]] * 4)
        self.speed_mode = world.thrust_mode == "speed"
        self.last = np.zeros(len(THRUSTERS) + len(FINS))
        self.saturated = np.zeros(len(THRUSTERS) + len(FINS), dtype=int)  # control steps at a limit
        self._steps = (self.rate * dt).tolist()
        self._max = self.max.tolist()
        self._k = self.k.tolist()

    def start_from(self, thrust) -> None:
        """Start with these thrusts already delivered (steady motion at t = 0): commands and lags."""
        self.last[:5] = thrust
        act = np.asarray(thrust, dtype=float)
        if self.speed_mode:
            act = np.sign(act) * np.sqrt(np.abs(act) / self.k)
        self.world.data.act[:5] = act
        self.world.data.ctrl[:5] = act

    def apply(self, thrust, fins) -> np.ndarray:
        """Rate-limit and saturate, write data.ctrl; returns the limited command (thrusts N, fins rad).

        Scalar Python on purpose: nine values per control step cost less than numpy's overhead."""
        cmd = []
        for i, (w, last, step, hi) in enumerate(zip([*thrust, *fins], self.last.tolist(), self._steps, self._max)):
            c = min(max(w, last - step), last + step)
            c = min(max(c, -hi), hi)
            if abs(c) >= hi * (1.0 - 1e-9):
                self.saturated[i] += 1
            cmd.append(c)
        self.last = np.array(cmd)
        ctrl = list(cmd)
        if self.speed_mode:
            ctrl[:5] = [math.copysign(math.sqrt(abs(c) / k), c) for c, k in zip(cmd[:5], self._k)]
        self.world.data.ctrl[:] = ctrl
        return self.last

    def actual_thrusts(self) -> list[float]:
        """Thrust each thruster delivers now (after its lag)."""
        return self.world.hydro.model.thrusts(self.world.data.act.tolist())


def steady_controls(world, Tu: float) -> list[float]:
    """Thrusts (5) holding steady level flight: the surge thrust, and the vertical pair
    pushing down against the net buoyancy."""
    half = 0.5 * world.params.B_minus_W
    return [Tu, 0.0, 0.0, half, half]
