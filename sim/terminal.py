"""The terminal phase: from the arrival time T into the funnel, until the vehicle is
captured, has missed, or a timeout.

The trajectory generator's job ends at T, as in the paper (its Eq. 67 is judged there and
still reported); the run goes on from T under the terminal homing law
(control/homing.py) on the nose camera's measurements of the DS light (sim/homing.py),
at `approach_speed` over ground along the DS axis. The handover is one place,
`Simulation._control` (sim/simulation.py): the plan in force up to T, this phase after.
Until its first frame the law aims at the DS estimate the plans aimed at.

Outcomes, judged after every control tick from the true state (the nose tip's place in
the DS frame: x along the axis from the mouth, its distance from the axis):
- `captured`: the nose crosses the latch plane (`latch_depth` into the tube) inside the
  tube at an axial speed at or below `[capture] speed_max`: the latch holds, the run ends;
- `overspeed`: the same crossing faster than that: the latch does not hold;
- `missed`: the nose passed the mouth's plane outside the funnel's wall (it went by), or,
  without touching the dock, it backed out by `abort_m` from the deepest it reached;
- `bounced`: it touched the dock (sim/contact.py) and then backed out by `abort_m`;
- `timeout`: none of these within `timeout_s` after T (stuck against the cone, say).
A nose already past the latch at T (the vehicle ran ahead of its plan) is judged at T.
A nose farther from the funnel's mouth at T than the phase can travel (`approach_speed`
x `timeout_s`, 10 m) is `missed` at T, without homing: the homing law steers straight for
the DS and knows no no-fly zone, and from that far it would cross water no plan cleared
(a vehicle 20 m off at T, narrow-gap stress variant seed 50064, came within 1 mm of a
zone's hull clearance homing for 20 s) for a capture it could not make in time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..control.homing import homing_setpoint
from ..control.signals import Estimate, Setpoint
from ..models import table
from .dock import Capture, Dock
from .homing import HomingModel, HomingSensor

_T = table("docking_station.toml")["terminal"]
OUTCOMES = ("captured", "overspeed", "bounced", "missed", "timeout")


@dataclass(frozen=True)
class TerminalConfig:
    approach_speed: float = float(_T["approach_speed"])  # m/s over ground along the DS axis
    timeout: float = float(_T["timeout_s"])  # s after T
    abort: float = float(_T["abort_m"])  # m backed out from the deepest point
    homing: HomingModel = field(default_factory=HomingModel)
    capture: Capture = field(default_factory=Capture)


def _rotation(euler) -> np.ndarray:
    """ZYX Euler angles to the body-to-world rotation."""
    phi, theta, psi = euler
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    return np.array(
        [
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ]
    )


class TerminalPhase:
    """One run's terminal phase, from control tick k0 at time t0 = T."""

    def __init__(self, world, dock: Dock, config: TerminalConfig, ds_estimate, t0: float, seed: int, dt_c: float, lookahead: float, nose_x: float):
        self.world, self.dock, self.config, self.t0, self.lookahead = world, dock, config, t0, lookahead
        f = dock.funnel
        self.nose = np.array([nose_x, 0.0, 0.0])
        self.rg = np.asarray(world.params.rg, dtype=float)
        self.sensor = HomingSensor(config.homing, dock.to_world([[f.length, 0.0, 0.0]])[0], self.nose, np.random.default_rng(seed + 104729), dt_c)
        lx, ly, lz = (float(v) for v in np.asarray(ds_estimate, dtype=float) + f.length * dock.axis)
        self.light = (lx, ly, lz)
        self.body = world.model.body("auv").id
        self.x_prev = self._nose_ds()[0]
        self.deepest = self.x_prev
        self.outcome: str | None = None
        self.capture_time = math.nan  # s after T
        self.latch_speed = math.nan  # m/s along the axis at the latch plane

    def setpoint(self, k: int, est: Estimate) -> Setpoint:
        """The homing law's setpoint at tick k, after the camera's frame if one is due."""
        d = self.world.data
        R_true = d.xmat[self.body].reshape(3, 3)
        seen = self.sensor.measure(k, d.xpos[self.body], R_true)
        if seen is not None:
            R = _rotation(est.euler)
            origin = np.asarray(est.position) - R @ self.rg
            lx, ly, lz = (origin + R @ (self.nose + seen)).tolist()
            self.light = (lx, ly, lz)
        return homing_setpoint(est, self.light, self.dock.heading, self.config.approach_speed, self.lookahead)

    def _nose_ds(self) -> np.ndarray:
        d = self.world.data
        return self.dock.to_ds(d.xpos[self.body] + d.xmat[self.body].reshape(3, 3) @ self.nose)

    def judge(self, t: float, touched: bool) -> tuple[str, str] | None:
        """(ended, message) once the outcome is decided (also set as `outcome`)."""
        f, cap = self.dock.funnel, self.config.capture
        x, y, z = self._nose_ds()
        radial = math.hypot(y, z)
        x_prev, self.x_prev = self.x_prev, x
        self.deepest = max(self.deepest, x)
        after = t - self.t0
        reach = self.config.approach_speed * self.config.timeout
        off = math.hypot(x, radial)
        if after == 0.0 and off > reach:
            return self._decide("missed", f"t = {t:.2f} s: the nose {off:.1f} m from the funnel's mouth at T, past the phase's reach ({reach:g} m): not homed")
        if x >= f.latch_x and (x_prev < f.latch_x or after == 0.0):
            if radial > f.throat_radius:
                return self._decide("missed", f"t = {t:.2f} s: the nose passed the latch plane outside the tube ({radial:.2f} m off the axis)")
            self.latch_speed = float(self.world.data.qvel[:3] @ self.dock.axis)
            self.capture_time = after
            if self.latch_speed <= cap.speed_max:
                return self._decide("captured", f"the nose past the latch {after:.2f} s after T at {self.latch_speed:.2f} m/s")
            return self._decide("overspeed", f"the nose crossed the latch at {self.latch_speed:.2f} m/s, over the {cap.speed_max:g} m/s it holds")
        if x > 0.0 and radial > f.radius_at(x) + f.wall:
            return self._decide("missed", f"t = {t:.2f} s: the nose passed the mouth outside the funnel ({radial:.2f} m off the axis, {x:.2f} m in)")
        if x < self.deepest - self.config.abort:
            kind = "bounced" if touched else "missed"
            how = "touched the dock and backed out" if touched else "backed out"
            return self._decide(kind, f"t = {t:.2f} s: {how} {self.config.abort:g} m from {self.deepest:.2f} m in")
        if after >= self.config.timeout:
            return self._decide("timeout", f"neither captured nor missed {self.config.timeout:g} s after T (the nose {x:.2f} m in)")
        return None

    def _decide(self, outcome: str, message: str) -> tuple[str, str]:
        self.outcome = outcome
        return "terminal", f"{outcome}: {message}"
