"""From sonar returns to keep-out zones (numpy only): what the vehicle knows of the
uncharted hazards, as spheres the planner keeps its margin from (Eq. 15, like the charted
no-fly zones; guidance/zones.py).

Each ping's returns (world frame, sim/sonar.py) go through four steps:

1. **Not hazards.** The seabed: the vehicle knows the depth of its flat seabed (the DVL's
   altitude plus its depth sensor; the scenario's `seabed.depth`); a return deeper than
   `seabed_depth - SEABED_MARGIN` is the seabed. The dock: the vehicle knows where the
   DS is (the position the plans aim at: the scenario's offline, the USBL estimate
   online) and its funnel's shape; a return within `DOCK_MARGIN` of the funnel's
   bounding capsule (sim/dock.py) is the dock. Neither ever becomes a zone. Decision:
   the margins cover the return's own error (3 sigma of range, the estimate's pitch error
   at range) and the DS estimate's error at the end of an approach (USBL, decimetres);
   a hazard lying on the seabed is seen by its returns above the margin, and the scenario
   loader keeps hazards off the funnel by more than the vehicle's margin.
2. **Already known.** A return inside an existing zone (with its own inflation, below)
   adds nothing.
3. **Grown.** A return within `LINK` of an existing zone's surface joins it: the zone
   becomes the smallest sphere holding both the old sphere and the new returns'
   spheres, so a zone never shrinks below what has been seen; unless that would make it
   larger than `MAX_RADIUS`: then as many of them as fit (the nearest first) join it, and
   the rest try the next-nearest zone within `LINK`, and so on; only returns no zone
   within `LINK` can take start zones of their own. Decision: before, the returns a full
   zone could not take always started new zones, and since that full zone stayed the
   nearest of the next ping's returns there, each ping at a net's edge made more zones of
   a few returns each (a trial of `montecarlo offline --set hazards --seed 2000`, trial
   seed 2035: 89 zones, most under 1 m; each zone is a constraint of every planner
   evaluation, and its hazard re-plans cost 2.4 s of CPU).
4. **New.** The rest are clustered by single linkage (returns closer than `LINK` are
   one cluster); each cluster becomes the bounding sphere of its returns, split in two
   along its longest extent until each part fits in `MAX_RADIUS` (a net becomes a row
   of spheres, not one huge one the route cannot pass).

A return at range r stands for a patch of the hazard up to half a beam gap around it
and its range error: it is inflated by `3 sigma + r * beam_spacing / 2` (sim/sonar.py's
spacing), so a zone covers the hazard between the beams that hit it. The hazard's far
side is not seen; it is covered as the vehicle passes and sees more (zones grow), and by
the planner's margin (the vehicle's bounding sphere and tracking allowance).
`LINK` is the beam gap at full range with its inflation (two returns from one hazard at
50 m lie 2.5 m apart vertically with the default fan), so one hazard is one cluster.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..guidance.problem import Obstacle
from .dock import Dock
from .sonar_model import SonarModel

SEABED_MARGIN = 0.5  # m above the known seabed depth: a return below is the seabed
DOCK_MARGIN = 1.0  # m from the funnel's bounding capsule: a return closer is the dock
MAX_RADIUS = 5.0  # m, the largest zone made (a bigger cluster is split): a net 16 m long is a few zones, not dozens


@dataclass
class Zone:
    """A keep-out sphere made from returns; it only grows."""

    center: np.ndarray
    radius: float
    t_made: float
    t_grown: float
    returns: int  # the returns it holds

    def covers(self, points: np.ndarray, inflation: np.ndarray) -> np.ndarray:
        return np.linalg.norm(points - self.center, axis=1) + inflation <= self.radius


@dataclass
class MapUpdate:
    """What one ping did: the zones made and grown (indices into HazardMap.zones) and its
    returns by kind."""

    made: list[int] = field(default_factory=list)
    grown: list[int] = field(default_factory=list)
    seabed: int = 0
    dock: int = 0
    hazard: int = 0


class HazardMap:
    """The zones made from every ping so far."""

    def __init__(self, sonar: SonarModel, seabed_depth: float):
        self.sigma3 = 3.0 * sonar.range_sigma
        self.half_gap = 0.5 * sonar.beam_spacing
        self.link = 2.0 * (self.sigma3 + sonar.range * self.half_gap)
        self.seabed_depth = seabed_depth
        self.zones: list[Zone] = []

    def inflation(self, ranges: np.ndarray) -> np.ndarray:
        """How far beyond a return at each range the hazard may reach unseen (m)."""
        return self.sigma3 + ranges * self.half_gap

    def classify(self, points: np.ndarray, dock: Dock | None) -> tuple[np.ndarray, np.ndarray]:
        """(seabed, dock) masks of the returns: what is not a hazard."""
        seabed = points[:, 2] >= self.seabed_depth - SEABED_MARGIN
        if dock is None:
            return seabed, np.zeros(len(points), dtype=bool)
        d = points - np.asarray(dock.position)
        f = dock.funnel
        reach = f.length + f.mouth_radius + DOCK_MARGIN
        if not np.any(np.einsum("ij,ij->i", d, d) < reach * reach):  # nothing near the funnel
            return seabed, np.zeros(len(points), dtype=bool)
        s = np.clip(d @ dock.axis, 0.0, f.length)  # Dock.distance_to_structure, for many points
        near = np.linalg.norm(d - s[:, None] * dock.axis, axis=1) - f.mouth_radius < DOCK_MARGIN
        return seabed, near & ~seabed

    def update(self, t: float, points: np.ndarray, ranges: np.ndarray, dock: Dock | None) -> MapUpdate:
        """Take one ping's returns (world positions, measured ranges) at time t."""
        if not len(points):
            return MapUpdate()
        seabed, at_dock = self.classify(points, dock)
        out = MapUpdate(seabed=int(seabed.sum()), dock=int(at_dock.sum()))
        keep = ~(seabed | at_dock)
        pts, infl = points[keep], self.inflation(ranges[keep])
        out.hazard = len(pts)
        if len(pts) and self.zones:
            pts, infl = self._grow(t, pts, infl, out)
        for members in _clusters(pts, self.link):
            for part in _split(pts[members], infl[members]):
                c, r = _bounding_sphere(*part)
                self.zones.append(Zone(c, r, t, t, len(part[0])))
                out.made.append(len(self.zones) - 1)
        return out

    def _grow(self, t: float, pts: np.ndarray, infl: np.ndarray, out: MapUpdate) -> tuple[np.ndarray, np.ndarray]:
        """Drop the returns the zones already hold, grow the zones by those near them; the
        returns left over."""
        centers = np.array([z.center for z in self.zones])
        radii = np.array([z.radius for z in self.zones])
        d2 = np.maximum(np.einsum("ij,ij->i", pts, pts)[:, None] + np.einsum("ij,ij->i", centers, centers)[None] - 2.0 * pts @ centers.T, 0.0)
        slack = radii[None] - infl[:, None]  # (returns, zones): held where the distance is within it
        fresh = ~((slack > 0.0) & (d2 <= slack * slack)).any(axis=1)
        pts, infl = pts[fresh], infl[fresh]
        if not len(pts):
            return pts, infl
        gap = np.sqrt(d2[fresh]) - radii[None]
        order = np.argsort(gap, axis=1, kind="stable")  # each return's zones, nearest surface first
        left = np.ones(len(pts), dtype=bool)
        for rank in range(len(self.zones)):  # a zone full up passes its returns to the next-nearest
            k_rank = order[:, rank]
            near = left & (gap[np.arange(len(pts)), k_rank] < self.link)
            if not near.any():
                break
            for k in np.unique(k_rank[near]).tolist():
                taken = self._take(self.zones[k], pts, infl, np.flatnonzero(near & (k_rank == k)), t)
                if len(taken):
                    left[taken] = False
                    if k not in out.grown:
                        out.grown.append(k)
        return pts[left], infl[left]

    @staticmethod
    def _take(z: Zone, pts: np.ndarray, infl: np.ndarray, mine: np.ndarray, t: float) -> np.ndarray:
        """Grow zone z by as many of the returns `mine` as keep it within MAX_RADIUS (the
        nearest first: halved until they fit); the returns taken."""
        limit = max(MAX_RADIUS, z.radius)
        reach = np.linalg.norm(pts[mine] - z.center, axis=1) + infl[mine]  # the far side of each return's ball
        fits = reach <= 2.0 * limit - z.radius  # each alone: the sphere holding z and its ball is within the limit
        mine = mine[fits][np.argsort(reach[fits], kind="stable")]
        while len(mine):
            c, r = _enclose(z.center, z.radius, *_bounding_sphere(pts[mine], infl[mine]))
            if r <= limit:
                z.center, z.radius, z.t_grown, z.returns = c, r, t, z.returns + len(mine)
                return mine
            mine = mine[: len(mine) // 2]
        return mine

    def obstacles(self) -> tuple[Obstacle, ...]:
        """The zones as the planner's no-fly zones."""
        return tuple(Obstacle((float(z.center[0]), float(z.center[1]), float(z.center[2])), z.radius) for z in self.zones)


def _bounding_sphere(points: np.ndarray, inflation: np.ndarray) -> tuple[np.ndarray, float]:
    """A sphere holding each point's ball (centre: the middle of the points' box)."""
    c = 0.5 * (points.min(axis=0) + points.max(axis=0))
    return c, float(np.max(np.linalg.norm(points - c, axis=1) + inflation))


def _enclose(c1: np.ndarray, r1: float, c2: np.ndarray, r2: float) -> tuple[np.ndarray, float]:
    """The smallest sphere holding two spheres."""
    d = float(np.linalg.norm(c2 - c1))
    if d + r2 <= r1:
        return c1, r1
    if d + r1 <= r2:
        return c2, r2
    R = 0.5 * (d + r1 + r2)
    return c1 + (R - r1) / d * (c2 - c1), R


def _clusters(points: np.ndarray, link: float) -> list[np.ndarray]:
    """Single-linkage clusters (index arrays): points closer than `link` are connected."""
    n = len(points)
    if n == 0:
        return []
    adjacent = np.linalg.norm(points[:, None, :] - points[None], axis=2) < link
    label = np.full(n, -1)
    out: list[np.ndarray] = []
    for seed in range(n):
        if label[seed] >= 0:
            continue
        members = np.zeros(n, dtype=bool)
        members[seed] = True
        frontier = members.copy()
        while frontier.any():
            reach = adjacent[frontier].any(axis=0) & ~members
            members |= reach
            frontier = reach
        label[members] = len(out)
        out.append(np.flatnonzero(members))
    return out


def _split(points: np.ndarray, inflation: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The cluster cut in halves along its longest extent until each part's bounding sphere
    fits in MAX_RADIUS (a part of one return is never cut)."""
    _, r = _bounding_sphere(points, inflation)
    if r <= MAX_RADIUS or len(points) == 1:
        return [(points, inflation)]
    axis = int(np.argmax(np.ptp(points, axis=0)))
    order = np.argsort(points[:, axis], kind="stable")
    half = len(order) // 2
    a, b = order[:half], order[half:]
    return _split(points[a], inflation[a]) + _split(points[b], inflation[b])
