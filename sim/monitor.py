"""What the SITL loop watches after every control tick: contacts (a no-fly zone, an
uncharted hazard or the seabed ends the run; the dock's are sim/contact.py's), the
clearance to every no-fly zone and to each hazard, a diverged physics state, and the
control energy (the integral of the squared delivered thrusts).

The clearance is the vehicle's own: MuJoCo's signed distance (mj_geomDistance) from each
of the vehicle's geoms (hull and fins) to each no-fly zone of the world, the smallest
over the run; negative means the hull is inside a zone. A zone farther from the body
origin than the vehicle's bounding radius plus the smallest clearance so far cannot
lower it and is skipped. Each hazard's clearance (`hazard_clearance`, one per hazard) is
the same distance to its geom, skipped likewise against that hazard's own smallest so
far, with MuJoCo's bounding radius of the geom (`geom_rbound`) in place of the zone's.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..control.jit import compiled
from .actuators import delivered_thrusts
from .hull import bounding_radius

_COLLIDERS = {"nfz": "a no-fly zone", "hazard": "an uncharted hazard", "seabed": "the seabed"}


class Monitor:
    def __init__(self, world):
        self.world = world
        m = world.model
        self.kind = {}
        for i in range(m.ngeom):
            name = m.geom(i).name
            self.kind[i] = next((k for k in ("nfz", "dock", "hazard") if name.startswith(k + "_")), name)
        self.nfz = [(i, m.geom_pos[i].tolist(), float(m.geom_size[i, 0])) for i in range(m.ngeom) if self.kind[i] == "nfz"]
        self.hull = sorted(world.vehicle_geoms)
        self.reach = bounding_radius(world.params.mjcf)
        self.body = m.body("auv").id
        self.hazards = [(i, m.geom_pos[i].tolist(), float(m.geom_rbound[i])) for i in range(m.ngeom) if self.kind[i] == "hazard"]
        self.min_clearance = math.inf
        self.hazard_clearance = [math.inf] * len(self.hazards)
        self._energy = np.zeros(1)  # N^2 s, `energy`
        self._bad_qacc = world.data.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)]  # a live view
        self._qpos = world.data.qpos  # a view
        self._origin = world.data.xpos[self.body]  # a view: the body's origin, for the zones' and hazards' bounds

    @property
    def energy(self) -> float:
        """The control energy so far: the integral of the squared delivered thrusts (N^2 s)."""
        return float(self._energy[0])

    def after_step(self, t: float, commander, dt: float) -> tuple[str, str] | None:
        """Account for `dt` seconds just stepped, the thrusts `commander` (an ActuatorCommander)
        delivers now; (ended, message) when the run must stop."""
        d = self.world.data
        finite = accounted(commander.table, commander.thrusts, self.world.data.act, self._qpos, self._energy, dt)
        if not finite or self._bad_qacc.number > 0:  # a NaN or inf anywhere
            return "diverged", f"physics diverged (non-finite state) at t = {t:.2f} s"
        hit = None
        if d.ncon:
            for c in d.contact[: d.ncon]:
                a, b = self.kind[c.geom1], self.kind[c.geom2]
                other = b if c.geom1 in self.world.vehicle_geoms else a
                if other in _COLLIDERS:
                    hit = other
        if self.nfz:
            self._clearance()
        if self.hazards:
            self._hazard_clearance()
        if hit:
            return "collision", f"collision with {_COLLIDERS[hit]} at t = {t:.2f} s"
        return None

    def _hazard_clearance(self) -> None:
        m, d = self.world.model, self.world.data
        origin = self._origin.tolist()
        for k, (geom, center, rbound) in enumerate(self.hazards):
            low = self.hazard_clearance[k]
            bound = math.dist(origin, center) - rbound - self.reach
            if bound < low:
                cap = min(low, bound + rbound + 2.0 * self.reach)
                self.hazard_clearance[k] = min([low, *(mujoco.mj_geomDistance(m, d, g, geom, cap, None) for g in self.hull)])

    def _clearance(self) -> None:
        origin, reach = self._origin.tolist(), self.reach
        for zone, center, radius in self.nfz:
            bound = math.dist(origin, center) - radius - reach
            if bound < self.min_clearance:
                m, d = self.world.model, self.world.data
                cap = min(self.min_clearance, bound + 2.0 * self.reach) if math.isfinite(self.min_clearance) else bound + 2.0 * self.reach
                for g in self.hull:
                    self.min_clearance = min(self.min_clearance, mujoco.mj_geomDistance(m, d, g, zone, cap, None))


@compiled
def accounted(commander, thrusts, act, qpos, energy, dt) -> bool:
    """The delivered thrusts (`delivered_thrusts`, into `thrusts`), their squares' sum times
    dt added to energy[0], and whether the sum of qpos is finite (a NaN or inf anywhere
    makes it not): the sums in index order, as Python's sum of the lists made them."""
    delivered_thrusts(commander, act, thrusts)
    s = 0.0
    for f in thrusts:
        s += f * f
    energy[0] += s * dt
    q = 0.0
    for v in qpos:
        q += v
    return math.isfinite(q)
