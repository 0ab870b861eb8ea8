"""The funnel docking station (paper Fig. 2) and Eq. (67)'s tolerances as data, from
models/docking_station.toml: a cone opening against the approach, its outer end (the
mouth) centred on the DS position, narrowing to the throat along the DS heading, then a
tube with a latch plane inside. The vehicle enters travelling along the heading.
`Tolerance` is Eq. (67)'s, `Funnel` holds every dimension and the contact parameters,
`Capture` the latch's and the structure's limits; sim/world.py builds the MuJoCo body
from them and sim/terminal.py judges the capture against them.

The DS frame: x along the DS heading (into the funnel), origin at the mouth's centre.

Geometry. The cone and the tube are each `rods` flat panels (boxes `wall` thick), each
tangent to the nominal circle at its middle: the free interior is the inscribed regular
polygon, so the tube's free radius is exactly `throat_radius`. Each panel is as wide as
its polygon side at its wide end plus 5%, so neighbours overlap outside the interior and
leave no gap (rods of capsules, the previous build, left 0.21 m gaps at the mouth: a
0.19 m hull could poke through).

Contact parameters (MuJoCo, `[contact]`), with the hand calculation behind them. A soft
contact pulls the penetration r back as a damped spring of time constant tau and damping
ratio zeta (solref), a'' = -(2/tau) r' - r/tau^2 for zeta = 1, scaled by the impedance d
(solimp, 0.95-0.99 here). From an approach speed v the largest penetration of the
critically damped response is v tau / e, and the largest deceleration, at first touch,
2 v / tau.
- timeconst 0.02 s: MuJoCo needs at least twice the timestep (10 ms) to be stable; the
  stiffest allowed keeps the penetration smallest: at the capture limit 1 m/s, 7.4 mm
  (< 1 cm); at the 0.5 m/s approach 3.7 mm.
- dampratio 1: critically damped, so a contact never springs the vehicle back with more
  speed than it came in with (no energy gained; tested).
- margin 5 mm: a contact enters the solver before the surfaces meet, so a step never
  starts with the hull already 10 mm (1 m/s x 10 ms) deep in a panel, and its normal is
  the right one. With `wall` 30 mm a panel is three such steps thick: no tunnelling.
- friction 0.2: the cone's half-angle is atan((0.6 - 0.16) / 0.9) = 26 deg, so a hull
  pushed along the axis meets the wall with its normal 64 deg from the push: it sticks
  only if atan(mu) > 64 deg (mu > 2.05); any wet-contact friction slides in.
- the peak force of a head-on hit is m_eff 2 v / tau: with MuJoCo's surge mass (the body
  and the isotropic added mass, sim/hydrodynamics.py) of about 66 kg, 6.6 kN at 1 m/s;
  `[capture] force_max` (8 kN) is the structure's rating above that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ..models import models_dir, table

_DS = table("docking_station.toml")
DS_FILE = str(models_dir() / "docking_station.toml")
FUNNEL_KEYS = ("mouth_radius", "throat_radius", "cone_length", "tube_length", "latch_depth")
"""The dimensions a scenario's [funnel] table may override (metres)."""


@dataclass(frozen=True)
class Tolerance:
    """Eq. (67): docked when, at the arrival time, the CG lies within `position_m` of the DS
    position (the sphere whose cross-section is the funnel's mouth) and the heading within
    `heading_deg` of the DS heading (the cone's entrance angle). The heading bound is kept
    in degrees beside Eq. (67)'s errors, which are reported in degrees (`dpsi_deg`)."""

    position_m: float
    heading_deg: float

    def admits(self, drho_m: float, dpsi_deg: float) -> bool:
        return drho_m <= self.position_m and dpsi_deg <= self.heading_deg

    def __str__(self) -> str:
        return f"{self.position_m:g} m / {self.heading_deg:g} deg"


TOLERANCE = Tolerance(float(_DS["tolerance"]["position_m"]), float(_DS["tolerance"]["heading_deg"]))  # models/docking_station.toml


class FunnelError(ValueError):
    """A funnel that cannot be built: `key` and `why` (the caller names the file)."""

    def __init__(self, key: str, why: str):
        super().__init__(f"{key}: {why}")
        self.key, self.why = key, why


@dataclass(frozen=True)
class Contact:
    """MuJoCo contact parameters of the dock's geoms (see the module docstring)."""

    timeconst: float
    dampratio: float
    solimp: tuple[float, ...]
    friction: float
    margin: float


@dataclass(frozen=True)
class Funnel:
    mouth_radius: float
    throat_radius: float
    cone_length: float
    tube_length: float
    latch_depth: float  # past the throat
    rods: int
    wall: float
    contact: Contact

    @staticmethod
    def default() -> Funnel:
        c = _DS["contact"]
        contact = Contact(float(c["timeconst"]), float(c["dampratio"]), tuple(float(v) for v in c["solimp"]), float(c["friction"]), float(c["margin"]))
        dims = {k: float(_DS[k]) for k in FUNNEL_KEYS}
        return Funnel(**dims, rods=int(_DS["rods"]), wall=float(_DS["wall"]), contact=contact).checked()

    def with_dimensions(self, dims: dict[str, float]) -> Funnel:
        """The same funnel with some of FUNNEL_KEYS changed, checked."""
        unknown = set(dims) - set(FUNNEL_KEYS)
        if unknown:
            raise FunnelError(sorted(unknown)[0], f"not a funnel dimension (have: {', '.join(FUNNEL_KEYS)})")
        return replace(self, **dims).checked()  # type: ignore[arg-type]

    def checked(self) -> Funnel:
        """Itself, or FunnelError: every length > 0, a mouth wider than the tube, the latch inside it."""
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not (math.isfinite(value) and value > 0):
                raise FunnelError(f.name, f"must be a finite length > 0, got {value:g}")
        if not self.mouth_radius > self.throat_radius:
            why = f"must exceed throat_radius = {self.throat_radius:g} m (a funnel narrows into its tube), got {self.mouth_radius:g}"
            raise FunnelError("mouth_radius", why)
        if not self.latch_depth < self.tube_length:
            raise FunnelError("latch_depth", f"must lie inside the tube (< tube_length = {self.tube_length:g} m), got {self.latch_depth:g}")
        if self.rods < 6:
            raise FunnelError("rods", f"must be >= 6 panels, got {self.rods}")
        return self

    def check_fits(self, vehicle_radius: float) -> None:
        """FunnelError unless a vehicle of this cross-section radius (hull and fins) fits the tube."""
        if not self.throat_radius > vehicle_radius:
            raise FunnelError("throat_radius", f"the tube ({self.throat_radius:g} m) is narrower than the vehicle ({vehicle_radius:.3g} m over hull and fins)")

    @property
    def latch_x(self) -> float:
        """The latch plane's distance from the mouth along the DS axis."""
        return self.cone_length + self.latch_depth

    @property
    def length(self) -> float:
        return self.cone_length + self.tube_length

    def radius_at(self, x: float) -> float:
        """The free radius at distance x from the mouth (the cone, then the tube)."""
        f = min(max(x / self.cone_length, 0.0), 1.0)
        return self.mouth_radius + f * (self.throat_radius - self.mouth_radius)

    def rods_ds(self) -> list[np.ndarray]:
        """The funnel as `rods` polylines in the DS frame (mouth -> throat -> tube end), one
        along the middle of each panel: what the recording and the figures draw."""
        out = []
        for k in range(self.rods):
            ca, sa = math.cos(2 * math.pi * k / self.rods), math.sin(2 * math.pi * k / self.rods)
            r0, r1 = self.mouth_radius, self.throat_radius
            out.append(np.array([[0.0, r0 * ca, r0 * sa], [self.cone_length, r1 * ca, r1 * sa], [self.length, r1 * ca, r1 * sa]]))
        return out

    def panels(self) -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray]]:
        """(name, centre (3), rotation (3x3, columns: along, across, outward normal), half
        sizes (3)) of every panel box in the DS frame: the cone's, then the tube's."""
        out = []
        half_angle = math.pi / self.rods
        cone = ("cone", 0.0, self.cone_length, self.mouth_radius, self.throat_radius)
        tube = ("tube", self.cone_length, self.length, self.throat_radius, self.throat_radius)
        for part, x0, x1, r0, r1 in (cone, tube):
            width = 1.05 * 2 * max(r0, r1) * math.tan(half_angle)
            for k in range(self.rods):
                a = 2 * math.pi * k / self.rods
                radial, across = np.array([0.0, math.cos(a), math.sin(a)]), np.array([0.0, -math.sin(a), math.cos(a)])
                p0, p1 = x0 * np.array([1.0, 0, 0]) + r0 * radial, x1 * np.array([1.0, 0, 0]) + r1 * radial
                along = (p1 - p0) / np.linalg.norm(p1 - p0)
                normal = np.cross(across, along)  # outward: away from the axis
                R = np.column_stack([along, np.cross(normal, along), normal])  # right-handed
                half = np.array([0.5 * np.linalg.norm(p1 - p0), 0.5 * width, 0.5 * self.wall])
                out.append((f"dock_{part}_{k}", 0.5 * (p0 + p1) + half[2] * normal, R, half))
        return out


@dataclass(frozen=True)
class Capture:
    """The latch's speed limit and the structure's force limit (`[capture]`)."""

    speed_max: float = float(_DS["capture"]["speed_max"])  # m/s at the latch plane
    force_max: float = float(_DS["capture"]["force_max"])  # N, any contact


@dataclass(frozen=True)
class Dock:
    position: tuple[float, float, float]
    heading: float  # rad: the direction the vehicle travels when entering
    tolerance: Tolerance = TOLERANCE  # Eq. (67)
    funnel: Funnel = field(default_factory=Funnel.default)

    @property
    def rotation(self) -> np.ndarray:
        """DS frame to world frame."""
        c, s = math.cos(self.heading), math.sin(self.heading)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def to_world(self, points) -> np.ndarray:
        """Points (n, 3) in the DS frame to the world frame."""
        return np.asarray(points, dtype=float) @ self.rotation.T + np.asarray(self.position, dtype=float)

    def to_ds(self, point) -> np.ndarray:
        """A world point (3,) in the DS frame."""
        return self.rotation.T @ (np.asarray(point, dtype=float) - np.asarray(self.position, dtype=float))

    def funnel_strips(self) -> list[np.ndarray]:
        """The funnel's rods (`Funnel.rods_ds`) and its mouth ring as polylines in the world
        frame: what the recording and the report's figures draw."""
        a = np.linspace(0, 2 * math.pi, 33)
        r = self.funnel.mouth_radius
        ring = np.column_stack([np.zeros_like(a), r * np.cos(a), r * np.sin(a)])
        return [self.to_world(rod) for rod in self.funnel.rods_ds()] + [self.to_world(ring)]

    @property
    def axis(self) -> np.ndarray:
        return np.array([math.cos(self.heading), math.sin(self.heading), 0.0])

    def distance_to_structure(self, point) -> float:
        """Distance from a point to the funnel's bounding capsule (mouth radius, mouth to tube end)."""
        p0 = np.asarray(self.position, dtype=float)
        d = np.asarray(point, dtype=float) - p0
        s = float(np.clip(d @ self.axis, 0.0, self.funnel.length))
        return float(np.linalg.norm(d - s * self.axis)) - self.funnel.mouth_radius
