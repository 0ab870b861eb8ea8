"""Actuator faults: a thruster dead from time t, a thruster stuck at a thrust, a fin stuck
at an angle (a scenario's `[[faults]]`, or `auvdock run --fault`). No MuJoCo.

What happens (sim/simulation.py applies it at the first control tick at or after t):
- the actuator stops following its commands: a dead thruster is commanded 0 N, a stuck
  one its stuck thrust, a stuck fin its stuck angle, each reached through the actuator's
  own slew limit and lag (a propeller spins down, a servo stops where the fault holds it);
- the controller learns of it at once: the fault is *declared* (decision: a thruster's
  drive and a servo report their failure, as their current and position telemetry does
  on a vehicle; detecting it from commanded against delivered thrust would add a
  detection delay and false alarms this simulator does not model). The allocation
  (control/allocation.py) then redistributes over the actuators left, with the held
  actuator's wrench fed forward;
- the guidance re-plans with the limits the actuators left can give (`reduced_limits`),
  and when no plan within them reaches the dock by T the run says so at once (the
  result's `fault_verdict`), before T.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # a scenario carries its faults without importing the numerics
    from ..control.allocation import ThrustAllocator
    from ..guidance.problem import Limits

FAULT_KINDS = ("dead", "stuck")


class FaultError(ValueError):
    """A fault that cannot be: an unknown actuator or kind, a time outside [0, T], a value out of range."""


@dataclass(frozen=True)
class Fault:
    actuator: str  # the MJCF actuator's name (a thruster or a fin)
    kind: str  # "dead" (thrusters) or "stuck"
    t: float  # s, from when
    value: float = 0.0  # a stuck thruster's thrust (N) or a stuck fin's angle (rad); 0 when dead

    def as_dict(self, fins: tuple[str, ...] = ()) -> dict:
        """For the run JSON (a fin's angle in degrees)."""
        out = {"actuator": self.actuator, "kind": self.kind, "t_s": self.t}
        if self.kind == "stuck":
            out["angle_deg" if self.actuator in fins else "thrust_n"] = math.degrees(self.value) if self.actuator in fins else self.value
        return out


def check_fault(fault: Fault, thrusters: dict[str, float], fins: tuple[str, ...], fin_max: float, T: float) -> None:
    """Raise FaultError unless the vehicle has the actuator (`thrusters`: name -> force
    limit N; `fins`, their travel `fin_max` rad), the kind fits it and the time lies in [0, T]."""
    if fault.actuator not in thrusters and fault.actuator not in fins:
        raise FaultError(f"the vehicle has no actuator {fault.actuator!r} (have: {', '.join([*thrusters, *fins])})")
    if fault.kind not in FAULT_KINDS:
        raise FaultError(f"kind must be one of {', '.join(FAULT_KINDS)}, got {fault.kind!r}")
    if fault.actuator in fins and fault.kind == "dead":
        raise FaultError(f'{fault.actuator} is a fin: a fin does not die, it sticks (kind = "stuck" with angle_deg)')
    if not 0.0 <= fault.t <= T:
        raise FaultError(f"the time must lie in [0, T = {T:g}] s, got {fault.t:g}")
    limit = thrusters.get(fault.actuator, fin_max)
    if not abs(fault.value) <= limit:
        unit = f"{math.degrees(limit):g} deg (its travel)" if fault.actuator in fins else f"{limit:g} N (its limit)"
        raise FaultError(f"a stuck {fault.actuator} must lie within +-{unit}")


def parse_fault(text: str, fins: tuple[str, ...] = ()) -> Fault:
    """`ACTUATOR:dead@T` or `ACTUATOR:stuck=VALUE@T` (VALUE in N for a thruster, degrees for
    a fin), the form `auvdock run --fault` takes."""
    head, at, when = text.partition("@")
    name, colon, what = head.partition(":")
    kind, eq, value = what.partition("=")
    if not (at and colon and name and kind):
        raise FaultError(f"{text!r}: give ACTUATOR:dead@T or ACTUATOR:stuck=VALUE@T")
    try:
        t = float(when)
        v = float(value) if eq else 0.0
    except ValueError:
        raise FaultError(f"{text!r}: the time and the value must be numbers") from None
    if not (math.isfinite(t) and math.isfinite(v)):
        raise FaultError(f"{text!r}: the time and the value must be finite")
    if kind == "stuck" and not eq:
        raise FaultError(f"{text!r}: a stuck actuator needs its value (stuck=VALUE)")
    return Fault(name, kind, t, math.radians(v) if name in fins else v)


class FaultSchedule:
    """The faults of a run in time order; `due(t)` hands each out once, when its time has come."""

    def __init__(self, faults=()):
        self.pending = sorted(faults, key=lambda f: f.t)
        self.active: list[Fault] = []
        self.declared: list[tuple[float, Fault]] = []  # (t declared, fault)

    def due(self, t: float) -> list[Fault]:
        out = []
        while self.pending and self.pending[0].t <= t + 1e-9:
            fault = self.pending.pop(0)
            self.active.append(fault)
            self.declared.append((t, fault))
            out.append(fault)
        return out


GUIDANCE_ROWS = {"Tu_max": 0, "Tw_max": 2, "Tr_max": 4}  # the plan's controls on the thrusters' rows X, Z, N


def reduced_limits(limits: Limits, healthy: ThrustAllocator, degraded: ThrustAllocator) -> Limits:
    """The plan's control bounds the thrusters left can give: each of Tu, Tw, Tr scaled by
    the share of its row's capability (ThrustAllocator.capability) the fault leaves, never
    raised. A dead lateral thruster halves the yaw moment (one thruster at its lever arm
    instead of two), a dead vertical one the heave force.

    The yaw-rate bound r_max is scaled by the square of the yaw moment's share (decision:
    the yaw rate a moment holds against the hull's yaw damping grows with the moment,
    linearly for the linear damping that dominates at 0.4 m/s, so one share is the rate
    the moment left can hold; the second keeps the same share of that in reserve for the
    controller, which with a lateral thruster lost also corrects the cross-track through
    the heading, control/smc.py). Without it a plan within the reduced Tr may still end
    in a turn at the healthy rate, which the reduced model (Sec. 3.3) finds cheap: with
    `lat_aft` dead (offline, t = 30 s) the last 3 s of the plan's final turn asked for
    0.2 rad/s, the one thruster left saturated at 0.165 rad/s, the hull slid 0.3 m
    sideways into the funnel's rim and the heading at T was 12 deg off (0 of 100 seeds
    docked). Tuned on seeds 0-5 of that case: one share docks 0 of 6 (3 of 6 with the
    cross-track by heading), two shares 5 of 6 (6 of 6 with it)."""
    scaled = {}
    for name, row in GUIDANCE_ROWS.items():
        full = healthy.capability(row)
        share = min(1.0, degraded.capability(row) / full) if full > 0 else 1.0
        scaled[name] = getattr(limits, name) * share
        if name == "Tr_max":
            scaled["r_max"] = limits.r_max * share * share
    return replace(limits, **scaled)
