"""Actuator commands: slew-rate limits and saturation on the commanded thrusts and fin
angles, and the thrust-to-command map (force, or propeller speed n with T = k n|n|).

The first-order lags themselves are the MuJoCo actuators' filter dynamics (their
activation is the lagged command; see the vehicle's MJCF and sim/hydrodynamics.py).
Actuators are in the MJCF's order: the thrusters, then the fins (sim/vehicle.py).
"""

from __future__ import annotations

import math

import numpy as np


class ActuatorCommander:
    """Turns desired thrusts (N) and fin angles (rad) into MuJoCo controls each control step."""

    def __init__(self, world, dt: float):
        P = world.params
        self.world = world
        self.dt = dt
        self.n_thrusters = n = len(P.thrusters)
        n_fins = len(P.fins.names)
        self.max = np.array([t.max for t in P.thrusters] + [P.fins.max] * n_fins)
        self.rate = np.array([t.rate for t in P.thrusters] + [P.fins.rate] * n_fins)
        self.k = np.array([t.kT for t in P.thrusters])
        self.speed_mode = world.thrust_mode == "speed"
        self.last = [0.0] * (n + n_fins)  # the command in force (thrusts N, fins rad)
        self.saturated = np.zeros(n + n_fins, dtype=int)  # control steps at a limit
        self._steps = (self.rate * dt).tolist()
        self._max = self.max.tolist()
        self._at_limit = (self.max * (1.0 - 1e-9)).tolist()
        self._k = self.k.tolist()
        self._ctrl = world.data.ctrl
        self._act = world.data.act

    def start_from(self, thrust) -> None:
        """Start with these thrusts already delivered (steady motion at t = 0): commands and lags."""
        n = self.n_thrusters
        self.last[:n] = [float(f) for f in thrust]
        act = np.asarray(thrust, dtype=float)
        if self.speed_mode:
            act = np.sign(act) * np.sqrt(np.abs(act) / self.k)
        self._act[:n] = act
        self._ctrl[:n] = act

    def apply(self, thrust, fins) -> list[float]:
        """Rate-limit and saturate, write data.ctrl; returns the limited command (thrusts N, fins rad).

        Scalar Python on purpose: a few values per control step cost less than numpy's overhead."""
        cmd = []
        saturated = self.saturated
        for i, (w, last, step, hi, edge) in enumerate(zip((*thrust, *fins), self.last, self._steps, self._max, self._at_limit, strict=True)):
            c = last + step if w > last + step else (last - step if w < last - step else w)
            c = hi if c > hi else (-hi if c < -hi else c)
            if c >= edge or c <= -edge:
                saturated[i] += 1
            cmd.append(c)
        self.last = cmd
        if self.speed_mode:
            n = self.n_thrusters
            self._ctrl[:] = [math.copysign(math.sqrt(abs(c) / k), c) for c, k in zip(cmd[:n], self._k, strict=True)] + cmd[n:]
        else:
            self._ctrl[:] = cmd
        return cmd

    def actual_thrusts(self) -> list[float]:
        """Thrust each thruster delivers now (after its lag)."""
        return self.world.hydro.model.thrusts(self._act.tolist())
