"""The vehicle's contacts with the dock, physics step by physics step: how many, how long,
how hard, how deep, and where (for the recording).

Within reach of the dock (the vehicle's bounding sphere about its body origin within
`REACH_SLACK` of the funnel's bounding capsule) the SITL loop steps the physics one step
at a time and calls `after_step` after each, so no contact step is missed (a contact at
1 m/s lasts a few 10 ms steps); farther out nothing can touch and nothing is read.

Per step with a dock contact: each contact's force from `mj_contactForce` (normal and
friction, in the contact frame, turned into the world frame as the force on the vehicle),
its point and its distance (negative: penetration). Figures:
- `count`: contact episodes, a run of consecutive steps with at least one dock contact
  (one touch, whatever the number of contact points);
- `time_s`: the time in contact, steps with a contact times the timestep;
- `peak_force`: the largest, over the steps, magnitude of the net contact force on the
  vehicle (the vector sum over its contact points: what an impulse estimate predicts);
- `max_penetration`: the deepest overlap of the real geometry (MuJoCo's distance below
  zero; the contact margin keeps the surfaces apart until the margin is used up);
- `first`: the time, the speed over ground (m/s) and the angle (deg) between the
  vehicle's x axis and the DS axis at the first contact.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..control.jit import compiled, square
from .hull import bounding_radius

REACH_SLACK = 0.2  # m beyond the bounding sphere: 10 control ticks at 1 m/s


class DockContacts:
    def __init__(self, world, dock):
        m = world.model
        self.world, self.dock, self.dt = world, dock, float(m.opt.timestep)
        self.dock_geoms = {i for i in range(m.ngeom) if m.geom(i).name.startswith("dock_")}
        self.vehicle_geoms = world.vehicle_geoms
        self.body = m.body("auv").id
        self.reach = bounding_radius(world.params.mjcf) + REACH_SLACK + dock.funnel.mouth_radius
        # within_reach's numbers: the funnel's mouth point, its axis (north, east), its length,
        # the reach, and 2.0 (the squares' exponent, control/jit.py)
        p0, heading = dock.position, dock.heading
        self.bounds = np.array([p0[0], p0[1], p0[2], math.cos(heading), math.sin(heading), dock.funnel.length, self.reach, 2.0], dtype=float)
        self._xpos = world.data.xpos[self.body]  # a view
        self.count, self.steps, self.peak_force, self.max_penetration = 0, 0, 0.0, 0.0
        self.first: tuple[float, float, float] | None = None  # (t, speed, angle_deg)
        self.impulse = np.zeros(3)  # N s, the net contact impulse on the vehicle
        self.frames: list[tuple[float, np.ndarray, np.ndarray]] = []  # (t, points (n, 3), forces (n, 3))
        self._touching = False
        self._before: tuple[float, float] | None = None  # the motion after the last step without contact
        self._f6 = np.zeros(6)

    def near(self) -> bool:
        """The vehicle's bounding sphere within REACH_SLACK of the funnel's bounding capsule
        (`within_reach`: called every control tick)."""
        return within_reach(self._xpos, self.bounds)

    def after_step(self, t: float) -> None:
        """Account for the physics step that ended at time t."""
        m, d = self.world.model, self.world.data
        points, forces = [], []
        for i in range(d.ncon):
            c = d.contact[i]
            # the frame's normal points from geom1 to geom2 and a positive normal force pushes
            # them apart: the force on geom2 is +frame' f, on geom1 -frame' f
            if c.geom1 in self.dock_geoms and c.geom2 in self.vehicle_geoms:
                on_vehicle = 1.0
            elif c.geom2 in self.dock_geoms and c.geom1 in self.vehicle_geoms:
                on_vehicle = -1.0
            else:
                continue
            if c.exclude or c.efc_address < 0:
                continue
            mujoco.mj_contactForce(m, d, i, self._f6)
            forces.append(on_vehicle * (c.frame.reshape(3, 3).T @ self._f6[:3]))
            points.append(c.pos.copy())
            self.max_penetration = max(self.max_penetration, -float(c.dist))
        if not forces:
            self._touching = False
            self._before = self._motion()
            return
        if not self._touching:
            self.count += 1
            if self.first is None:
                speed, angle = self._before if self._before is not None else self._motion()
                self.first = (t, speed, angle)
        self._touching = True
        self.steps += 1
        net = np.sum(forces, axis=0)
        self.impulse += net * self.dt
        self.peak_force = max(self.peak_force, float(np.linalg.norm(net)))
        self.frames.append((t, np.array(points), np.array(forces)))

    def _motion(self) -> tuple[float, float]:
        """(speed over ground, angle in deg between the vehicle's x axis and the DS axis) now:
        kept after every step without contact, so a first contact gets the motion it met
        the dock with, not the one its impulse left."""
        d = self.world.data
        speed = float(np.linalg.norm(d.qvel[:3]))
        x_axis = d.xmat[self.body].reshape(3, 3)[:, 0]
        return speed, math.degrees(math.acos(max(-1.0, min(1.0, float(x_axis @ self.dock.axis)))))

    @property
    def time_s(self) -> float:
        return self.steps * self.dt


@compiled
def within_reach(xpos, bounds) -> bool:
    """The body origin `xpos` nearer the funnel's axis segment than the reach (`bounds`:
    DockContacts.bounds); the clamps as builtins.min/max make them."""
    dx, dy, dz = xpos[0] - bounds[0], xpos[1] - bounds[1], xpos[2] - bounds[2]
    ax, ay, two = bounds[3], bounds[4], bounds[7]
    s = dx * ax + dy * ay
    s = 0.0 if s < 0.0 else s
    s = bounds[5] if bounds[5] < s else s
    return math.sqrt(square(dx - s * ax, two) + square(dy - s * ay, two) + dz * dz) < bounds[6]
