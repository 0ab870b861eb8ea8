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
        self.rng = np.random.default_rng(seed + 104729)
        self.hazard_of = {m.geom(f"hazard_{i}").id: i for i in range(m.ngeom) if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"hazard_{i}") >= 0}
        self.detections: dict[int, tuple[float, float]] = {}  # hazard -> (t, range) of its first return

    def cast(self) -> tuple[np.ndarray, np.ndarray]:
        """(true distance, geom) of every ray from the true pose; distance -1 where nothing is
        hit (a hit beyond the range may be reported: `ping` drops it)."""
        m, d, s = self.world.model, self.world.data, self.site
        rays = self.rays_body @ d.xmat[m.site_bodyid[s]].reshape(3, 3).T  # body to world, truth
        mujoco.mj_multiRay(m, d, d.site_xpos[s].copy(), rays.ravel(), self.mask, 1, -1, self._geom, self._dist, None, len(rays), self.model.range)
        return self._dist, self._geom

    def ping(self, t: float, est: Estimate) -> Ping:
        """One ping at time t, its returns placed from the estimate `est`."""
        dist, geom = self.cast()
        seen = np.flatnonzero((geom >= 0) & (dist <= self.model.range))  # mj_multiRay's cutoff culls by bounding sphere: a plane passes it
        hit = seen[self.rng.random(len(seen)) < self.model.p_detect]
        ranges = np.maximum(dist[hit] + self.rng.normal(0.0, self.model.range_sigma, len(hit)), 0.0)
        R = _rotation(*est.euler)
        origin = np.asarray(est.position) + R @ self.offset
        points = origin + (self.rays_body[hit] * ranges[:, None]) @ R.T
        if len(self.detections) < len(self.hazard_of):
            self._note_detections(t, geom[hit], ranges)
        return Ping(t, origin, R, points, ranges, hit, geom[hit].copy())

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
