"""A forward-looking imaging sonar (multibeam FLS class; the paper's Sec. 2.1, Fig. 3:
"sensors providing situational awareness"): the sensor that finds the uncharted hazards
of sim/hazards.py.

Geometry: a fan of `beams_h` x `beams_v` rays, evenly spread over the horizontal field of
view `hfov` (azimuth, positive to starboard) and the vertical `vfov` (elevation, positive
down), cast from the site `sonar` on the vehicle's nose (its MJCF; the rays in the site's
frame, x forward) by MuJoCo's `mj_multiRay` up to `range` metres. The geom group mask
holds only `SENSED_GROUP` (sim/world.py): the dock, the seabed and the hazards; the
vehicle's own geoms (groups 1 and 2) and the charted no-fly zones (keep-out volumes, not
objects) are never seen.

Measurement: each ray that hits is detected with probability `p_detect` (independently:
a beam's echo fades with aspect and clutter) and its range gets Gaussian noise of one
sigma `range_sigma`. The rays are cast from the true pose; the returns are placed in the
world frame (NED) from the *estimated* pose (what the vehicle knows), so navigation error
moves them as it would a real sonar's. The kinematics MuJoCo computed at the start of the
last physics step are used (one timestep, 10 ms, old: the sensor's latency).

Defaults are a typical FLS (120 x 20 deg, 50 m, 5 Hz; range resolution a few cm). The
beam counts are our choice for CPU (README, "Uncharted hazards": the sonar's share of a
run's CPU): 128 x 8 rays, 0.94 deg apart horizontally (0.8 m at 50 m, finer than a
mine), 2.9 deg vertically.

Cost (the sonar's share of a run's CPU, README): a ray can only hit a geom whose bounding
sphere it passes through, so each ping first finds the rays that may hit anything sensed
(`_candidates`: for a geom's bounding sphere of radius b at distance D, the beams within
its angular extent, asin(b/D) about its centre; for the seabed plane, the rays that reach
it within the range) and casts only those. The test is conservative (a ray it drops
cannot hit: the bounding sphere holds the geom), so the returns are exactly those of the
whole fan cast (tests/sim/test_sonar.py compares them ray for ray at poses among a dock,
the seabed and hazards); with nothing in reach nothing is cast. In the offline flight most
pings cast no ray at all, and near the dock only the rays towards its panels.

Which hazard a return came from (the geom each ray hit) is kept for the run's report
(`detections`: first time and range each hazard was seen); it is never handed to the
guidance, which sees points only (sim/hazard_map.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..control.smc import Estimate
from .jit import compiled
from .sonar_model import SonarModel
from .vehicle import VehicleError
from .world import SENSED_GROUP, World

SITE = "sonar"


@dataclass(frozen=True)
class Ping:
    """One ping's returns: world positions (n, 3) placed from the estimated pose, their
    measured ranges (n,); the sonar's estimated position and body-to-world rotation."""

    t: float
    origin: np.ndarray
    rotation: np.ndarray
    points: np.ndarray
    ranges: np.ndarray
    beams: np.ndarray  # the ray index of each return (SonarModel.directions' order)
    geoms: np.ndarray  # the geom each return came from: for the report, never the guidance


class Sonar:
    """Pings the world from the vehicle's nose."""

    def __init__(self, world: World, model: SonarModel, seed: int):
        m = world.model
        sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, SITE)
        if sid < 0:
            raise VehicleError(f"{world.params.mjcf}: site {SITE}: missing (the forward-looking sonar's place on the nose)")
        self.world, self.model, self.site = world, model, sid
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, m.site_quat[sid])
        self.rays_body = model.directions() @ R.reshape(3, 3).T  # in the body frame
        self.offset = np.asarray(m.site_pos[sid]) - np.asarray(world.params.rg)  # from the CG, body frame
        self.mask = np.zeros(6, dtype=np.uint8)
        self.mask[SENSED_GROUP] = 1
        n = len(self.rays_body)
        self._geom, self._dist = np.zeros(n, dtype=np.int32), np.zeros(n)
        self._hit_geom, self._hit_dist = np.zeros(n, dtype=np.int32), np.zeros(n)
        sensed = np.flatnonzero(m.geom_group == SENSED_GROUP)
        plane = m.geom_type[sensed] == mujoco.mjtGeom.mjGEOM_PLANE
        self._solids, self._planes = sensed[~plane], sensed[plane]  # planes have no bounding sphere (MuJoCo casts them unbounded)
        self._rbound = m.geom_rbound[self._solids] * (1.0 + 1e-9) + 1e-9  # a hair wider: rounding never drops a grazing ray
        self._site_R = R.reshape(3, 3)  # the site's frame in the body's
        self._rays_site = model.directions()
        self._az, self._el = model.azimuths, model.elevations  # the fan's grid (SonarModel.directions' order: rows of elevation)
        self.rng = np.random.default_rng(seed + 104729)
        self.hazard_of = {m.geom(f"hazard_{i}").id: i for i in range(m.ngeom) if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"hazard_{i}") >= 0}
        self.detections: dict[int, tuple[float, float]] = {}  # hazard -> (t, range) of its first return

    def cast(self) -> tuple[np.ndarray, np.ndarray]:
        """(true distance, geom) of every ray from the true pose; distance -1 where nothing is
        hit (a hit beyond the range may be reported: `ping` drops it)."""
        which, dist, geom = self._cast()
        self._dist.fill(-1.0)
        self._geom.fill(-1)
        self._dist[which], self._geom[which] = dist, geom
        return self._dist, self._geom

    def _cast(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The rays that may hit something (`_candidates`, in order) cast from the true pose:
        (their indices, true distances, geoms)."""
        m, d, s = self.world.model, self.world.data, self.site
        R = d.xmat[m.site_bodyid[s]].reshape(3, 3)  # body to world, truth
        origin = d.site_xpos[s].copy()
        frame = R @ self._site_R  # the sonar's axes in the world
        fan = (self.model.range, self._az, self._el, self._rays_site)
        which = _candidates(d.geom_xpos, d.geom_xmat, self._solids, self._rbound, self._planes, origin, frame, *fan)
        n = len(which)
        if n:
            rays = self.rays_body[which] @ R.T
            mujoco.mj_multiRay(m, d, origin, rays.ravel(), self.mask, 1, -1, self._hit_geom[:n], self._hit_dist[:n], None, n, self.model.range)
        return which, self._hit_dist[:n], self._hit_geom[:n]

    def ping(self, t: float, est: Estimate) -> Ping:
        """One ping at time t, its returns placed from the estimate `est`."""
        which, dist, geom = self._cast()
        R = _rotation(*est.euler)
        origin = np.asarray(est.position) + R @ self.offset
        if not len(which):  # nothing within reach of the fan
            return Ping(t, origin, R, np.zeros((0, 3)), np.zeros(0), which, np.zeros(0, dtype=np.int32))
        ok = (geom >= 0) & (dist <= self.model.range)  # mj_multiRay's cutoff culls by bounding sphere: a plane passes it
        seen, dist, geom = which[ok], dist[ok], geom[ok]
        keep = self.rng.random(len(seen)) < self.model.p_detect
        hit, geom = seen[keep], geom[keep]
        ranges = np.maximum(dist[keep] + self.rng.normal(0.0, self.model.range_sigma, len(hit)), 0.0)
        points = origin + (self.rays_body[hit] * ranges[:, None]) @ R.T
        if len(self.detections) < len(self.hazard_of):
            self._note_detections(t, geom, ranges)
        return Ping(t, origin, R, points, ranges, hit, geom)

    def _note_detections(self, t: float, geoms: np.ndarray, ranges: np.ndarray) -> None:
        """The first return of each hazard not seen before (its nearest this ping)."""
        for g, k in self.hazard_of.items():
            if k not in self.detections:
                mine = geoms == g
                if mine.any():
                    self.detections[k] = (t, float(ranges[mine].min()))


def _rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """Body (FRD) to world (NED), ZYX Euler angles (Fossen's R(Theta))."""
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    return np.array(
        [
            [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
            [sp * ct, cp * cf + sf * st * sp, -cp * sf + sp * st * cf],
            [-st, ct * sf, ct * cf],
        ]
    )


@compiled
def _candidates(xpos, xmat, solids, rbound, planes, origin, frame, reach, az, el, rays):
    """The bounding test of the module docstring on the fan's grid (rows of elevation `el`,
    columns of azimuth `az`; `rays` the same in the sonar's frame, whose axes in the world
    are the columns of `frame`): for each solid within reach of its bounding sphere, the
    beams inside the sphere's angular extent (elevation e0 +- a, azimuth a0 +- asin(sin a /
    cos e0), a = asin(b / D); every azimuth when that band holds a pole or crosses the
    stern); for each plane in front of the sonar, the rays that reach it within the range.
    Every ray when the sonar is inside a bounding sphere or behind a plane."""
    nv, nh = el.size, az.size
    may = np.zeros(nv * nh, dtype=np.bool_)
    eps = 1e-9
    for k in range(solids.size):
        g = solids[k]
        r0, r1, r2 = xpos[g, 0] - origin[0], xpos[g, 1] - origin[1], xpos[g, 2] - origin[2]
        dist = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        b = rbound[k]
        if dist > reach + b:
            continue
        if dist <= b:
            return np.arange(nv * nh)
        x = r0 * frame[0, 0] + r1 * frame[1, 0] + r2 * frame[2, 0]  # the centre in the sonar's frame
        y = r0 * frame[0, 1] + r1 * frame[1, 1] + r2 * frame[2, 1]
        z = r0 * frame[0, 2] + r1 * frame[1, 2] + r2 * frame[2, 2]
        a0, e0, half = math.atan2(y, x), math.asin(min(max(z / dist, -1.0), 1.0)), math.asin(b / dist)
        lo_a, hi_a = -math.inf, math.inf
        if abs(e0) + half < 0.5 * math.pi:
            spread = math.asin(min(math.sin(half) / math.cos(e0), 1.0))
            if a0 - spread > -math.pi and a0 + spread < math.pi:
                lo_a, hi_a = a0 - spread, a0 + spread
        for v in range(nv):
            if el[v] < e0 - half - eps or el[v] > e0 + half + eps:
                continue
            for h in range(nh):
                if lo_a - eps <= az[h] <= hi_a + eps:
                    may[v * nh + h] = True
    for g in planes:
        w0, w1, w2 = xmat[g, 2], xmat[g, 5], xmat[g, 8]  # the plane's local +z in the world
        height = (origin[0] - xpos[g, 0]) * w0 + (origin[1] - xpos[g, 1]) * w1 + (origin[2] - xpos[g, 2]) * w2  # the sonar above it
        if height <= 0.0:
            return np.arange(nv * nh)
        n0 = w0 * frame[0, 0] + w1 * frame[1, 0] + w2 * frame[2, 0]  # the normal in the sonar's frame
        n1 = w0 * frame[0, 1] + w1 * frame[1, 1] + w2 * frame[2, 1]
        n2 = w0 * frame[0, 2] + w1 * frame[1, 2] + w2 * frame[2, 2]
        for i in range(nv * nh):
            if -(rays[i, 0] * n0 + rays[i, 1] * n1 + rays[i, 2] * n2) * reach >= height * (1.0 - eps):
                may[i] = True
    return np.flatnonzero(may)
