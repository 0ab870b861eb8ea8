"""Actuator commands: slew-rate limits and saturation on the commanded thrusts and fin
angles, and the thrust-to-command map (force, or propeller speed n).

In `speed` mode a thruster gives T = kT n|n| - kTa |n| u_a (sim/hydrodynamics.py: the
thrust falls with the advance speed u_a through the water along its axis), so the shaft
speed for a thrust T is the root of that quadratic on the side of T's sign, u_a taken from
the navigation's velocity through the water (`apply(..., nu)`; the vehicle's own knowledge,
never the truth): with b = kTa u_a, n = (b + sqrt(b^2 + 4 kT T)) / (2 kT) for T >= 0 and
n = -(sqrt(b^2 - 4 kT T) - b) / (2 kT) for T < 0 (b = 0: the static n = sign(T) sqrt(|T| / kT)).
Decision: a propeller is never asked to windmill (0 < n < b / kT, where it gives a small
drag instead of thrust); a small negative thrust is made by reversing it. Without that
inversion the SMC's surge feedback took up the loss (REMUS's propeller loses about 10% of
its thrust at 0.5 m/s).

The first-order lags themselves are the MuJoCo actuators' filter dynamics (their
activation is the lagged command; see the vehicle's MJCF and sim/hydrodynamics.py).
Actuators are in the MJCF's order: the thrusters, then the fins (sim/vehicle.py). The limits
are applied by a compiled routine (sim/jit.py), a few values per control step.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import compiled

# ActuatorCommander.table's columns, per actuator: slew per control step, limit, the edge
# counted as saturated, held (1.0: a fault holds it) and the value held, the command in force,
# shaft speed (1.0: the command is written as the shaft speed of `speed` mode), kT, b = kTa u_a,
# and the control steps it spent at a limit
SLEW, LIMIT, EDGE, HELD, HELD_VALUE, LAST, SPEED, KT, B, SATURATED = range(10)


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
        # per thruster kTa times its axis (body frame): b = kTa u_a = this . (u, v, w)
        axes = np.asarray(P.geometry.thruster_axis, dtype=float).reshape(-1, 3) if P.geometry is not None else np.zeros((n, 3))
        self._advance = np.array([t.kTa for t in P.thrusters])[:, None] * axes
        self.speed_mode = world.thrust_mode == "speed"
        self.table = np.zeros((n + n_fins, 10))
        self.table[:, SLEW], self.table[:, LIMIT], self.table[:, EDGE] = self.rate * dt, self.max, self.max * (1.0 - 1e-9)
        self.table[:n, KT], self.table[:n, SPEED] = self.k, 1.0 if self.speed_mode else 0.0
        self._ctrl = world.data.ctrl
        self.held: dict[int, float] = {}  # faulted actuators: index -> the value they are held at
        self._act = world.data.act
        self.thrusts = np.empty(n)  # the delivered thrusts, as `actual_thrusts` last read them

    @property
    def saturated(self) -> np.ndarray:
        """Control steps each actuator spent at a limit (a view)."""
        return self.table[:, SATURATED]

    @property
    def last(self) -> list[float]:
        """The command in force (thrusts N, fins rad)."""
        return self.table[:, LAST].tolist()

    def start_from(self, thrust, nu=None) -> None:
        """Start with these thrusts already delivered (steady motion at t = 0, `nu` the
        velocity through the water then, as in `apply`): commands and lags."""
        n = self.n_thrusters
        self.table[:n, LAST] = [float(f) for f in thrust]
        act = np.asarray(thrust, dtype=float)
        if self.speed_mode:
            self.advance_of(nu)
            act = np.array([shaft_speed(float(T), float(k), float(b)) for T, k, b in zip(act, self.k, self.table[:n, B], strict=True)])
        self._act[:n] = act
        self._ctrl[:n] = act

    def advance_of(self, nu) -> None:
        """b = kTa u_a per thruster for the velocity through the water `nu` (None: 0, the static map)."""
        self.table[: self.n_thrusters, B] = self._advance @ np.asarray(nu[:3], dtype=float) if nu is not None else 0.0

    def hold(self, index: int, value: float) -> None:
        """Actuator `index` no longer follows commands: it is driven to `value` (N or rad) at
        its own slew limit and stays there (a fault: sim/faults.py)."""
        self.held[index] = float(value)
        self.table[index, HELD], self.table[index, HELD_VALUE] = 1.0, float(value)

    def apply(self, thrust, fins, nu=None) -> list[float]:
        """Rate-limit and saturate, write data.ctrl; returns the limited command (thrusts N, fins
        rad). `nu`: the estimated velocity through the water (u, v, w, ...), for the shaft
        speeds of `speed` mode (module docstring; None: the static map)."""
        if self.speed_mode:
            self.advance_of(nu)
        limit_commands(np.array((*thrust, *fins), dtype=float), self.table, self._ctrl)
        return self.last

    def actual_thrusts(self) -> list[float]:
        """Thrust each thruster delivers now (after its lag): `delivered_thrusts`."""
        delivered_thrusts(self.table, self._act, self.thrusts)
        return self.thrusts.tolist()


@compiled
def limit_commands(desired, table, ctrl) -> None:
    """Each actuator's command (`table`'s LAST) moved towards `desired` (or the value a fault
    holds it at) by at most its slew per step and held within its limit, in place; counts
    the steps at a limit and writes the MuJoCo controls: the command, or in `speed` mode the
    thrusters' shaft speed that gives it at b = kTa u_a (the module docstring)."""
    for i in range(table.shape[0]):
        w, c = table[i, HELD_VALUE] if table[i, HELD] != 0.0 else desired[i], table[i, LAST]
        step, hi, edge = table[i, SLEW], table[i, LIMIT], table[i, EDGE]
        c = c + step if w > c + step else (c - step if w < c - step else w)
        c = hi if c > hi else (-hi if c < -hi else c)
        if c >= edge or c <= -edge:
            table[i, SATURATED] += 1.0
        table[i, LAST] = c
        ctrl[i] = shaft_speed(c, table[i, KT], table[i, B]) if table[i, SPEED] != 0.0 else c


@compiled
def delivered_thrusts(table, act, thrusts) -> None:
    """Each thruster's thrust from its lagged command `act` into `thrusts`: the force itself,
    or in `speed` mode the static thrust kT n|n| of its shaft speed n."""
    for i in range(len(thrusts)):
        a = act[i]
        thrusts[i] = table[i, KT] * a * abs(a) if table[i, SPEED] != 0.0 else a


@compiled
def shaft_speed(T, kT, b) -> float:
    """The shaft speed n giving thrust T = kT n|n| - kTa |n| u_a, b = kTa u_a (module docstring)."""
    if T >= 0.0:
        return (b + math.sqrt(b * b + 4.0 * kT * T)) / (2.0 * kT)
    return -(math.sqrt(b * b - 4.0 * kT * T) - b) / (2.0 * kT)
