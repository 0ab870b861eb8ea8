"""What the SITL loop watches after every physics step: contacts (the funnel guides the
vehicle in and is counted; a no-fly zone or the seabed ends the run), the clearance to
every no-fly zone, a diverged physics state, and the control energy (the integral of the
squared delivered thrusts)."""

from __future__ import annotations

import math

import mujoco


class Monitor:
    def __init__(self, world, obstacles, hull_radius: float):
        self.world = world
        self.nfz = [(tuple(float(c) for c in o.center), float(o.radius)) for o in obstacles]
        self.hull_radius = hull_radius
        self.kind = {}
        for i in range(world.model.ngeom):
            name = world.model.geom(i).name
            self.kind[i] = "nfz" if name.startswith("nfz_") else ("dock" if name.startswith("dock_") else name)
        self.body = world.model.body("auv").id
        self.min_clearance = math.inf
        self.dock_contacts = 0
        self.energy = 0.0
        self._bad_qacc = world.data.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)]  # a live view
        self._qpos = world.data.qpos  # a view

    def after_step(self, t: float, thrusts, dt: float) -> tuple[str, str] | None:
        """Account for `dt` seconds just stepped; (ended, message) when the run must stop."""
        d = self.world.data
        self.energy += sum([f * f for f in thrusts]) * dt
        if not math.isfinite(sum(self._qpos.tolist())) or self._bad_qacc.number > 0:  # a NaN or inf anywhere
            return "diverged", f"physics diverged (non-finite state) at t = {t:.2f} s"
        hit = None
        if d.ncon:
            for c in d.contact[: d.ncon]:
                a, b = self.kind[c.geom1], self.kind[c.geom2]
                other = b if c.geom1 in self.world.vehicle_geoms else a
                if other == "dock":
                    self.dock_contacts += 1
                elif other in ("nfz", "seabed"):
                    hit = other
        if self.nfz:
            pos = d.xipos[self.body].tolist()
            for center, radius in self.nfz:
                self.min_clearance = min(self.min_clearance, math.dist(pos, center) - radius - self.hull_radius)
        if hit:
            return "collision", f"collision with {'a no-fly zone' if hit == 'nfz' else 'the seabed'} at t = {t:.2f} s"
        return None
