"""USBL fixes of the docking station's (DS) position: the paper's error model (Sec. 5.3,
Eq. 68) and the sensor that delivers the fixes the way an acoustic system does.

Error models (`UsblModel.error`), each a draw of the DS position as the vehicle's array
measures it, with D the slant range from the transducer to the DS transponder:
- `"scalar"` (the default, the paper's Eq. 68): the perceived DS is the true one scaled by
  (1 + delta), ONE delta ~ N(0, sigma(D)^2), sigma(D) = k D^2 (k = 4.1e-6 /m^2: 7% at
  130 m, 0.7% at 40 m, 0.04% at 10 m), multiplying all three coordinates, so the fix
  slides along the ray from the NED origin through the true DS. The paper's own check
  agrees: at 40 m it is "within 1 m horizontally and 0.1 m vertically" (180 x 0.0066 =
  1.2 m, 11 x 0.0066 = 0.07 m).
- `"per_axis"`: one delta per coordinate (the same sigma): a scenario option, not the
  paper's.
- `"range_bearing"`: the physical form of a USBL's error: the slant range with a one-sigma
  error `range_sigma` x D and the bearing (two angles about axes normal to the line of
  sight) with `bearing_sigma_deg` each, independent (a commercial unit: 0.2-1% of range
  and 0.1-0.3 deg).
`covariance` gives each model's covariance of the fix for a filter (guidance/ds_filter.py).

The sensor (`UsblSensor`), decisions:
- The vehicle carries the transceiver, at its CG; the DS carries the transponder, at the
  funnel's mouth centre. A fix is the DS *relative to the vehicle* (world NED axes: the
  array's attitude is the INS's, whose 0.1 deg is far below the bearing noise); the
  guidance adds it to its own navigated position at the ping (the delay compensation;
  sim/plan_manager.py), so a common navigation bias cancels.
- Pings every `period_s` with a jitter drawn uniformly in +-`jitter_s`; a ping happens at
  the first control tick at or after its time and refers to the geometry then.
- A fix arrives `2 D / sound_speed + processing_delay_s` after its ping (`latency = true`),
  D the range at the ping (the vehicle moves about 7 cm during the 0.17 s of sound at
  130 m: ignored), at the first control tick at or after that instant.
- A ping is lost (counted by cause in `UsblSensor.lost`), checked in this order: `range`
  beyond `max_range`; `line_of_sight` (with `line_of_sight = true` and a MuJoCo world): a
  MuJoCo ray (mj_ray, the vehicle's own body excluded) from the transducer to the
  transponder meets a geom more than 5 cm short of it: a no-fly zone (`zone`), the seabed
  (`seabed`), the dock's own structure (`dock`), an uncharted hazard (`uncharted`,
  sim/hazards.py) or any other geom (`other`); `dropout` with probability `dropout`.
- An outlier (probability `outlier`, a multipath return) replaces the fix: half of them
  (by a fair draw) a path longer by U(0, `outlier_range`) m along the true bearing (a
  reflection off the surface or the seabed is always longer), the other half the true
  range on a bearing turned by U(-`outlier_bearing_deg`, +`outlier_bearing_deg`) about a
  random axis normal to the line of sight.
- Re-interrogation (`retries`, 0 by default): the transceiver knows a ping is lost when no
  reply has come by the end of its listen window (a reply from `max_range`: 2 max_range /
  sound_speed + processing_delay_s, 1.83 s at 1000 m), and it knows a fix was refused
  when the guidance says so (`request`); it then pings again, up to `retries` times per
  scheduled ping, as long as the retry falls before the next scheduled ping. A retry is a
  ping like any other (the same loss, outlier and noise draws), counted in `retries`.
  Without it a lost last ping (t = 110 s, 11 m out, a quarter of the runs of online-harsh)
  leaves the run on the fix from 22 m (0.38 m one-sigma against Eq. 67's 0.6 m).
- Seeking a fix (`seek`, false by default; decision): while the guidance says it cannot
  dock on its DS estimate (`seeking`, set by sim/ds_tracker.py: the estimate's worst
  one-sigma above Eq. 67's position tolerance), the retries have no cap: a lost ping is
  asked again each time its listen window closes and a refused fix at once, until a fix
  comes (the cap `retries` holds again once the estimate is good enough). A transceiver's
  interrogation rate is bounded by its listen window, not by the nominal schedule, and a
  vehicle that cannot dock on what it knows has nothing better to spend the acoustic
  channel on. The case it is for: zones that hide the DS (online-harsh's lie on the
  route's line to it) leave short gaps of clear sight as the vehicle rounds them, 2-5 s
  long; three tries per 10 s period missed them (seeds 5 and 178 of 0-199: no fix until
  13-15 m out, on a chart 10 m off, 5-7 m misses), an interrogation every 1.83 s finds
  them (both dock).
- Eq. (68)'s draws come from the run's USBL generator, the timing, loss and outlier
  draws from a second one, so switching dropouts or outliers on keeps the noise of every
  fix that survives; with `latency = false`, no jitter, no loss and no outliers the sensor
  is the paper's (a fix at every ping, arriving at once).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

USBL_ERRORS = ("scalar", "per_axis", "range_bearing")
LOSS_CAUSES = ("range", "zone", "uncharted", "seabed", "dock", "other", "dropout")
LOS_TOLERANCE = 0.05  # m: a geom this close to the transponder does not block it (the mouth's own rods)


@dataclass(frozen=True)
class UsblModel:
    period: float = 20.0  # s between pings (t_sample)
    sigma_coeff: float = 4.1e-6  # 1/m^2, sigma(D) = sigma_coeff D^2 (scalar, per_axis)
    error: str = "scalar"  # one of USBL_ERRORS
    range_sigma: float = 0.005  # one-sigma slant-range error per metre of range (range_bearing)
    bearing_sigma: float = math.radians(0.2)  # rad, one-sigma of each bearing angle (range_bearing)
    jitter: float = 0.0  # s, each ping time drawn within +-jitter of its schedule
    latency: bool = True  # a fix arrives 2 D / c + processing_delay after its ping
    sound_speed: float = 1500.0  # m/s
    processing_delay: float = 0.5  # s
    max_range: float = 1000.0  # m: no fix from farther
    dropout: float = 0.0  # probability a ping is lost
    outlier: float = 0.0  # probability a fix is an outlier
    outlier_range: float = 30.0  # m, the largest extra path of a range outlier
    outlier_bearing: float = math.radians(30.0)  # rad, the largest bearing error of a bearing outlier
    line_of_sight: bool = False  # a ping whose ray meets a geom is lost
    retries: int = 0  # re-interrogations after a scheduled ping is lost or its fix refused, before the next one
    seek: bool = False  # while the guidance is seeking a fix (UsblSensor.seeking), retries have no cap
    zones_opaque: bool = True  # with line_of_sight: a no-fly zone blocks sound (False: only matter does: dock, seabed, hazards)
    prior_sigma: float = 5.0  # m per horizontal axis (a tenth in depth): the DS's charted position, flown to when no fix comes before the start
    gate: float = 16.27  # the DS filter's chi-square gate, 3 degrees of freedom (16.27: 99.9%)
    replan_shift: float = 0.1  # m: re-plan when the DS estimate moved this far from the plan's aim
    replan_sharpen: float = 0.5  # re-plan when the estimate's sigma fell below this share of the plan's

    def __post_init__(self):
        if self.error not in USBL_ERRORS:
            raise ValueError(f"USBL error model {self.error!r} is not one of {', '.join(USBL_ERRORS)}")

    def listen_window(self) -> float:
        """s after a ping by which a reply from `max_range` has arrived: later, the ping is lost."""
        return 2.0 * self.max_range / self.sound_speed + self.processing_delay

    def delay(self, slant_range: float) -> float:
        """s from a ping to its fix: the two-way travel time plus processing (0 without latency)."""
        return 2.0 * slant_range / self.sound_speed + self.processing_delay if self.latency else 0.0

    def covariance(self, ds, ds_cov, transducer, nav_var: float, fix=None) -> np.ndarray:
        """3 x 3 covariance of a fix (the DS in world NED) about a DS believed at `ds` with
        covariance `ds_cov` from the transducer at `transducer` (the range is the believed
        one: a noisy fix's own range would make sigma(D) = k D^2 too small for a fix that
        came out short), `nav_var` (m^2 per axis) the navigation's variance at the ping (the
        fix is added to the navigated position). Eq. (68)'s error delta x DS has
        E[delta^2 |DS|^2] = sigma^2 (|ds|^2 + tr P); `scalar`: all of it along the ray from
        the NED origin through the fix `fix` (the scaled DS lies exactly on the true DS's
        ray; the believed DS's ray, used when no fix is given, is off it by the estimate's
        error, which the product delta x (DS - ds) turns into a heavy-tailed error across it,
        several times the covariance's there: the over-confidence at the far fixes);
        `per_axis`: sigma^2 diag(ds_i^2 + P_ii); `range_bearing`: (range_sigma D)^2 along
        the line of sight and (bearing_sigma D)^2 across."""
        ds, ds_cov = np.asarray(ds, dtype=float), np.asarray(ds_cov, dtype=float)
        rel = ds - np.asarray(transducer, dtype=float)
        D = float(np.linalg.norm(rel))
        if self.error == "range_bearing":
            u = rel / max(D, 1e-9)
            along = np.outer(u, u)
            sensor = (self.range_sigma * D) ** 2 * along + (self.bearing_sigma * D) ** 2 * (np.eye(3) - along)
        elif self.error == "scalar":
            ray = ds if fix is None else np.asarray(fix, dtype=float)
            u = ray / max(float(np.linalg.norm(ray)), 1e-9)
            sensor = (self.sigma_coeff * D * D) ** 2 * (float(ds @ ds) + float(np.trace(ds_cov))) * np.outer(u, u)
        else:
            sensor = (self.sigma_coeff * D * D) ** 2 * np.diag(ds * ds + np.diag(ds_cov))
        return sensor + nav_var * np.eye(3)


class Usbl:
    """Draws of the measured DS position (the error models above)."""

    def __init__(self, model: UsblModel, true_position, rng: np.random.Generator):
        self.model = model
        self.true = np.asarray(true_position, dtype=float)
        self.rng = rng

    def fix(self, vehicle_position) -> np.ndarray:
        """One measured DS position (3, world NED) from the transducer at `vehicle_position`."""
        p = np.asarray(vehicle_position, dtype=float)
        rel = self.true - p
        D = float(np.linalg.norm(rel))
        m = self.model
        if m.error == "range_bearing":
            e_range, e1, e2 = self.rng.normal(0.0, 1.0, 3) * (m.range_sigma * D, m.bearing_sigma, m.bearing_sigma)
            n1, n2 = _normals(rel)
            return p + (D + e_range) * _unit(rel / D + e1 * n1 + e2 * n2)
        delta = self.rng.normal(0.0, m.sigma_coeff * D * D, 3 if m.error == "per_axis" else 1)
        return self.true * (1.0 + delta)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / float(np.linalg.norm(v))


def _normals(v) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors normal to v and to each other."""
    u = _unit(np.asarray(v, dtype=float))
    a = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    n1 = _unit(np.cross(u, a))
    return n1, np.cross(u, n1)


@dataclass(frozen=True)
class Fix:
    """One ping's outcome. `relative` is what the guidance receives (None: the ping was
    lost); `true_relative`, `outlier` and `error` are the simulation's own accounting."""

    t_ping: float
    t_arrival: float
    range_m: float  # true slant range at the ping
    relative: np.ndarray | None  # measured DS - transducer (world NED axes)
    true_relative: np.ndarray
    lost: str | None = None  # one of LOSS_CAUSES
    outlier: bool = False

    @property
    def error(self) -> float:
        """m between the measured and the true DS (nan for a lost ping)."""
        return math.nan if self.relative is None else float(np.linalg.norm(self.relative - self.true_relative))


def _geom_causes(model) -> list[str]:
    """The loss cause each geom of a MuJoCo model stands for, from its name."""
    out = []
    for i in range(model.ngeom):
        name = model.geom(i).name
        kind = {"nfz": "zone", "hazard": "uncharted", "dock": "dock", "seabed": "seabed"}.get(name.partition("_")[0], "other")
        out.append(kind)
    return out


@dataclass
class UsblSensor:
    """The acoustic sensor: pings on a schedule, fixes that arrive late, get lost or lie.

    `tick(t, transducer)` at every control tick pings when one is due and returns the fixes
    that have arrived by t; `ping(t, transducer)` makes one ping now (the first fix, taken
    before the mission clock starts). `world` (a sim.world.World) is needed for the
    line-of-sight rule only. `seeking` (set by the guidance, sim/ds_tracker.py): it cannot
    dock on its DS estimate; with `UsblModel.seek`, retries then have no cap."""

    model: UsblModel
    ds: np.ndarray
    seed: int
    world: Any = None
    lost: dict = field(default_factory=lambda: dict.fromkeys(LOSS_CAUSES, 0))
    pings: list = field(default_factory=list)  # every Fix, lost ones included

    def __post_init__(self):
        self.ds = np.asarray(self.ds, dtype=float)
        self.noise = Usbl(self.model, self.ds, np.random.default_rng(self.seed))
        self.events = np.random.default_rng([self.seed, 1])
        self.n = 1  # the next scheduled ping (ping 0 is the one before the mission)
        self.next_ping = self._schedule(1)
        self.in_flight: list[Fix] = []
        self.retries_left, self.retry_at = 0, math.inf  # re-interrogations left for this scheduled ping, and when the next is due
        self.retries = 0  # retry pings sent
        self.seeking = False  # the guidance cannot dock on its DS estimate (UsblModel.seek)
        if self.world is not None and self.model.line_of_sight:
            from .world import ZONE_GROUP  # MuJoCo's scene: imported only when there is one

            self._causes = _geom_causes(self.world.model)
            self._body = self.world.model.body("auv").id
            self._geomid = np.zeros(1, dtype=np.int32)
            # every geom group but, unless zones are opaque, the no-fly zones' (sim/world.py)
            self._groups = None if self.model.zones_opaque else np.array([g != ZONE_GROUP for g in range(6)], dtype=np.uint8)

    def _schedule(self, n: int) -> float:
        j = self.model.jitter
        return n * self.model.period + (float(self.events.uniform(-j, j)) if j > 0 else 0.0)

    def tick(self, t: float, transducer) -> list[Fix]:
        """Ping if due at t (on the schedule, or a retry); the fixes (not lost) that have arrived by t, oldest first."""
        if t >= self.next_ping:
            self.n += 1
            self.next_ping = self._schedule(self.n)
            self.retries_left, self.retry_at = self.model.retries, math.inf
            self._send(t, transducer)
        elif t >= self.retry_at:
            self.retries_left -= 1
            self.retry_at = math.inf
            self.retries += 1
            self._send(t, transducer)
        if not self.in_flight or self.in_flight[0].t_arrival > t:
            return []
        arrived = [f for f in self.in_flight if f.t_arrival <= t]
        self.in_flight = self.in_flight[len(arrived) :]
        return arrived

    def _send(self, t: float, transducer) -> None:
        fix = self.ping(t, transducer)
        if fix.lost is None:
            self.in_flight.append(fix)
        else:
            self.request(t + self.model.listen_window())

    def request(self, t: float) -> None:
        """Ping again at t (a lost ping's listen window has closed, or the guidance refused a
        fix), if a retry is left (or the guidance is seeking a fix, with `seek`) and t falls
        before the next scheduled ping."""
        if (self.retries_left > 0 or (self.seeking and self.model.seek)) and t < self.next_ping:
            self.retry_at = min(self.retry_at, t)

    def may_deliver(self, t: float) -> bool:
        """A fix may come at t: a ping due without latency, or one in flight whose time has come."""
        due = t >= self.next_ping or t >= self.retry_at
        return (due and not self.model.latency) or bool(self.in_flight and self.in_flight[0].t_arrival <= t)

    def ping(self, t: float, transducer) -> Fix:
        """One ping from the transducer's true position now: a fix, or a loss and its cause."""
        p = np.asarray(transducer, dtype=float)
        true_rel = self.ds - p
        D = float(np.linalg.norm(true_rel))
        m = self.model
        cause = "range" if m.max_range < D else self._blocked(p, true_rel, D)
        if cause is None and m.dropout > 0 and self.events.random() < m.dropout:
            cause = "dropout"
        rel, outlier = None, False
        if cause is None:
            rel = self.noise.fix(p) - p
            if m.outlier > 0 and self.events.random() < m.outlier:
                rel, outlier = self._outlier(true_rel, D), True
        else:
            self.lost[cause] += 1
        fix = Fix(t, t + m.delay(D), D, rel, true_rel, cause, outlier)
        self.pings.append(fix)
        return fix

    def _blocked(self, p: np.ndarray, rel: np.ndarray, D: float) -> str | None:
        """The cause of a blocked line of sight (None: clear, or the rule off)."""
        if self.world is None or not self.model.line_of_sight:
            return None
        import mujoco

        w = self.world
        x = mujoco.mj_ray(w.model, w.data, p, rel, self._groups, 1, self._body, self._geomid)
        if x >= 0.0 and x * D < D - LOS_TOLERANCE:
            return self._causes[int(self._geomid[0])]
        return None

    def _outlier(self, true_rel: np.ndarray, D: float) -> np.ndarray:
        m, ev = self.model, self.events
        u = true_rel / D
        if ev.random() < 0.5:
            return (D + ev.uniform(0.0, m.outlier_range)) * u
        n1, n2 = _normals(u)
        phi = ev.uniform(0.0, 2.0 * math.pi)
        axis = math.cos(phi) * n1 + math.sin(phi) * n2
        angle = ev.uniform(-m.outlier_bearing, m.outlier_bearing)
        # Rodrigues: u turned by `angle` about `axis` (normal to u)
        return D * (math.cos(angle) * u + math.sin(angle) * np.cross(axis, u))

    def summary(self) -> dict:
        """Counts for the run JSON: pings, fixes delivered, outliers, losses by cause."""
        sent = [f for f in self.pings if f.lost is None]
        return {"pings": len(self.pings), "retries": self.retries, "fixes": len(sent), "outliers": sum(f.outlier for f in sent), "lost": dict(self.lost)}
