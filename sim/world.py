"""The MuJoCo world: a vehicle's MJCF (sim/vehicle.py) in a docking scene built with MjSpec.

The scene holds the vehicle (mass properties, actuator lags and ranges from its
coefficient table; its geometry and timestep from its MJCF), the funnel docking station
of sim/dock.py as rods (cone and tube, its axis along the DS heading), spherical no-fly
zones, the uncharted hazards of sim/hazards.py and a seabed plane. World frame NED,
gravity +z.

Geom groups: the vehicle's hull is group 1 and its appendages group 2 (its MJCF); the
dock, the seabed and the hazards are group 0, what a sensor can see (`SENSED_GROUP`: the
sonar's ray mask, sim/sonar.py); a no-fly zone is a keep-out volume, not a thing in the
water, and is group `ZONE_GROUP`, which no sensor sees. Every geom added here names its
group: the vehicle MJCF's default class (group 1) would otherwise apply.

The vehicle's actuators are MuJoCo filters of zero gain (their activation is the lagged
command, turned into forces by sim/hydrodynamics.py at the sites of the vehicle's geometry);
once the geometry is read their transmissions point at the free joint with zero gear
(`forceless_transmissions`: the same zero forces without a site Jacobian each step), so
read a vehicle's geometry from a model compiled from its MJCF, not from `World.model`.

Collision detection runs only where a contact can arise: `World.step` switches it off for
steps in which the vehicle's bounding sphere stays clear of everything it can touch
(`ContactGate`), which are steps MuJoCo would have taken finding no contact.

Compile every model before installing the hydrodynamics callback (see
sim/hydrodynamics.py): `World.physics()` is the context to step in. Inside it MuJoCo's
warnings (a diverging state, say) go to `World.warnings`, not to MuJoCo's default
MUJOCO_LOG.TXT in the working folder (`MujocoWarnings`).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from .current import CurrentField, constant_field
from .dock import Dock
from .hazards import Hazard
from .hull import cross_radius
from .hydrodynamics import Hydrodynamics
from .jit import ARRAY_WORDS, compiled, matrix, vector, words_of
from .vehicle import VehicleError, VehicleParams, geom_points, load_vehicle

SENSED_GROUP = 0  # the geom group of what is in the water: dock, seabed, hazards
ZONE_GROUP = 5  # charted no-fly zones: volumes to keep out of, seen by no sensor


def euler_to_quat(phi: float, theta: float, psi: float) -> np.ndarray:
    """ZYX Euler angles (roll, pitch, yaw) to a MuJoCo quaternion (w, x, y, z)."""
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    cp, sp = math.cos(theta / 2), math.sin(theta / 2)
    cy, sy = math.cos(psi / 2), math.sin(psi / 2)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )


def quat_to_euler(q) -> tuple[float, float, float]:
    """MuJoCo quaternion (w, x, y, z) to ZYX Euler angles (roll, pitch, yaw)."""
    w, x, y, z = q
    phi = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    theta = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    psi = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return phi, theta, psi


def _add_dock(spec, dock: Dock):
    """The funnel of sim/dock.py as one body: the cone's and the tube's panels (boxes, with
    the dock's contact parameters taking priority over the vehicle's), the mouth's centre,
    the latch plane and the homing light as sites."""
    body = spec.worldbody.add_body(name="dock", pos=list(dock.position), quat=list(euler_to_quat(0, 0, dock.heading)))
    f, c = dock.funnel, dock.funnel.contact
    quat = np.zeros(4)
    for name, centre, R, half in f.panels():
        mujoco.mju_mat2Quat(quat, R.ravel())
        body.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=centre.tolist(),
            quat=quat.tolist(),
            size=half.tolist(),
            rgba=[0.6, 0.6, 0.65, 1.0],
            contype=0,
            conaffinity=1,
            condim=3,
            priority=1,
            solref=[c.timeconst, c.dampratio],
            solimp=list(c.solimp),
            friction=[c.friction, 0.005, 0.0001],
            margin=c.margin,
            group=SENSED_GROUP,
        )
    body.add_site(name="dock_mouth", pos=[0, 0, 0], size=[0.02, 0, 0])
    # the latch plane: a thin disc across the tube, its normal (site z) along the DS axis
    body.add_site(name="dock_latch", type=mujoco.mjtGeom.mjGEOM_CYLINDER, pos=[f.latch_x, 0, 0], euler=[0, math.pi / 2, 0], size=[f.throat_radius, 0.002, 0])
    body.add_site(name="dock_light", pos=[f.length, 0, 0], size=[0.02, 0, 0])
    return body


def nose_x(model) -> float:
    """The vehicle's nose tip: the largest body-frame x of its geoms' bounding points
    (sim/vehicle.py's `geom_points`). The homing camera sits there and the latch judges it."""
    body = model.body("auv").id
    return max(float(np.max(geom_points(model, g)[:, 0])) for g in range(model.ngeom) if model.geom_bodyid[g] == body)


def _vehicle_spec(params: VehicleParams, thrust_mode: str, timestep: float | None):
    """The vehicle's MJCF with the table's mass properties and actuator lags and ranges
    (commanded force, or shaft speed with thrust kT n|n|)."""
    spec = mujoco.MjSpec.from_file(str(params.mjcf))
    if timestep is not None:
        spec.option.timestep = timestep
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC  # the normal force apart from friction (sim/dock.py)
    auv = spec.body("auv")
    if auv is None:
        raise VehicleError(f"{params.mjcf}: body auv: missing")
    auv.mass = params.m
    auv.ipos = list(params.rg)
    auv.inertia = list(params.I_cg)
    auv.explicitinertial = True
    limits = [(t.name, t.tau, math.sqrt(t.max / t.kT) if thrust_mode == "speed" else t.max) for t in params.thrusters]
    limits += [(name, params.fins.tau, params.fins.max) for name in params.fins.names]
    for name, tau, limit in limits:
        act = spec.actuator(name)
        if act is None:
            raise VehicleError(f"{params.mjcf}: actuator {name}: missing")
        act.dynprm[0] = tau
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = [-limit, limit]
    return spec


def forceless_transmissions(model) -> bool:
    """Point the actuators' transmissions at the free joint with zero gear, if none of them
    exerts a force (zero fixed gain, no bias: the MJCF's filters whose activation
    sim/hydrodynamics.py turns into forces); True if it did. Such an actuator's force is a
    zero whatever its transmission, but a site transmission costs MuJoCo the site's Jacobian
    every step (about 15% of a physics step); the sites stay the vehicle's geometry, read
    from the model before (`VehicleParams.with_geometry`). An actuator with a force leaves
    every transmission as the MJCF has it."""
    fixed, none = mujoco.mjtGain.mjGAIN_FIXED, mujoco.mjtBias.mjBIAS_NONE
    gainless = all(model.actuator_gaintype[i] == fixed and not model.actuator_gainprm[i].any() and model.actuator_biastype[i] == none for i in range(model.nu))
    free = model.body("auv").jntadr[0]
    # a free joint's transmission has the 6 nonzeros a row that the model's sparse moment holds
    if not gainless or model.jnt_type[free] != mujoco.mjtJoint.mjJNT_FREE or model.nJmom < 6 * model.nu:
        return False
    model.actuator_trntype[:] = mujoco.mjtTrn.mjTRN_JOINT
    model.actuator_trnid[:] = (free, -1)
    model.actuator_gear[:] = 0.0
    return True


def _add_seabed(spec, depth: float) -> None:
    """The seabed: a plane at `depth` (m, world z), seen by the sensors."""
    # a plane's normal is its local +z: flip it to point up (-z, world NED)
    spec.worldbody.add_geom(
        name="seabed",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        pos=[0, 0, depth],
        quat=[0, 1, 0, 0],
        size=[0, 0, 1],
        rgba=[0.55, 0.5, 0.4, 1],
        contype=0,
        conaffinity=1,
        group=SENSED_GROUP,
    )


def _add_hazard(spec, i: int, hazard: Hazard) -> None:
    """Hazard i as geom `hazard_<i>`: solid (contact with the vehicle is a collision), seen by the sonar."""
    kw = hazard.geom()
    kind = {"sphere": mujoco.mjtGeom.mjGEOM_SPHERE, "box": mujoco.mjtGeom.mjGEOM_BOX, "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE}[kw.pop("type")]
    spec.worldbody.add_geom(name=f"hazard_{i}", type=kind, rgba=[0.45, 0.3, 0.55, 1.0], contype=0, conaffinity=1, group=SENSED_GROUP, **kw)


class MujocoWarnings:
    """A context routing MuJoCo's warnings into `sink`, instead of its default (a line
    appended to MUJOCO_LOG.TXT in the working folder, and printed). The handler is
    process-wide, like the physics callbacks: an enclosing handler still receives each
    message, and leaving restores it. A plain class, cheap enough to enter every tick."""

    __slots__ = ("previous", "sink")

    def __init__(self, sink: list[str]):
        self.sink, self.previous = sink, None

    def __call__(self, message: str) -> None:
        self.sink.append(message)
        if self.previous is not None:
            self.previous(message)

    def __enter__(self) -> list[str]:
        self.previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(self)
        return self.sink

    def __exit__(self, *exc) -> None:
        mujoco.set_mju_user_warning(self.previous)


class _Physics:
    """World.physics(): the hydrodynamics installed and MuJoCo's warnings routed; `held`
    while entered (World.step leaves its collision switch between steps then)."""

    __slots__ = ("held", "hydro", "warnings", "world")

    def __init__(self, world: World):
        self.hydro, self.warnings = world.hydro.installed(world.data), MujocoWarnings(world.warnings)
        self.world, self.held = world, False

    def __enter__(self):
        hydro = self.hydro.__enter__()
        self.warnings.__enter__()
        self.held = True
        return hydro

    def __exit__(self, *exc) -> None:
        self.held = False
        try:
            self.world._detect(True)
            self.hydro.__exit__(*exc)
        finally:
            self.warnings.__exit__(*exc)


class World:
    """A compiled MuJoCo scene with the vehicle's hydrodynamics ready to install."""

    def __init__(
        self,
        dock: Dock | None = None,
        obstacles=(),
        hazards: tuple[Hazard, ...] = (),
        seabed_depth: float | None = None,
        current: CurrentField | tuple = (0.0, 0.0),
        params: VehicleParams | None = None,
        thrust_mode: str = "force",
        timestep: float | None = None,
        naive_added_mass: bool = False,
    ):
        """`timestep` None keeps the vehicle MJCF's; `current` a field (sim/current.py) or a
        constant (north, east[, down])."""
        params = params if params is not None else load_vehicle()
        spec = _vehicle_spec(params, thrust_mode, timestep)
        if dock is not None:
            _add_dock(spec, dock)
        for i, (center, radius) in enumerate(obstacles):
            spec.worldbody.add_geom(
                name=f"nfz_{i}",
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                pos=list(center),
                size=[radius, 0, 0],
                rgba=[0.9, 0.2, 0.2, 0.35],
                contype=0,
                conaffinity=1,
                group=ZONE_GROUP,
            )
        for i, hazard in enumerate(hazards):
            _add_hazard(spec, i, hazard)
        if seabed_depth is not None:
            _add_seabed(spec, seabed_depth)
        self.model = spec.compile()
        self.params = params.with_geometry(self.model)
        forceless_transmissions(self.model)  # after the geometry: its sites are the actuators'
        self.field = current if isinstance(current, CurrentField) else constant_field(current)
        self.hydro = Hydrodynamics(self.params, self.field, thrust_mode, naive=naive_added_mass)
        self.model.dof_armature[:6] = self.hydro.armature()
        self.data = mujoco.MjData(self.model)
        self.thrust_mode = thrust_mode
        self.warnings: list[str] = []  # MuJoCo's, collected while stepping in physics()
        self.vehicle_geoms = {i for i in range(self.model.ngeom) if self.model.geom_bodyid[i] == self.model.body("auv").id}
        self.nose_x = nose_x(self.model)  # m, body frame
        self.cross_radius = cross_radius(params.mjcf)  # m, hull and fins from the body x axis
        if dock is not None:
            dock.funnel.check_fits(self.cross_radius)  # FunnelError: the caller names the file
        self._physics = _Physics(self)  # one context, entered every control tick
        self._gate = ContactGate(self.model, self.vehicle_geoms, self.data.qpos, self.data.qvel)
        self._opt, self._undetected, self._flags = self.model.opt, False, 0  # `step`'s: detection switched off; the flags before

    def set_state(self, position, euler=(0.0, 0.0, 0.0), nu=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)):
        """Place the vehicle at t = 0: world position (of the CB, the body's origin), ZYX Euler
        angles, body velocities relative to the water there."""
        d = self.data
        mujoco.mj_resetData(self.model, d)
        q = euler_to_quat(*euler)
        d.qpos[:3] = position
        d.qpos[3:7] = q
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, q)
        R = R.reshape(3, 3)
        d.qvel[:3] = R @ np.asarray(nu[:3]) + self.field.velocity(0.0, position)
        d.qvel[3:6] = nu[3:6]
        mujoco.mj_kinematics(self.model, d)  # poses only: qacc stays zero for the added-mass residual

    def body_state(self):
        """(position (3), euler (3), body velocity (6) relative to the water) of the vehicle."""
        d = self.data
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, d.qpos[3:7])
        R = R.reshape(3, 3)
        vrel = R.T @ (d.qvel[:3] - self.current_here())
        return d.qpos[:3].copy(), np.array(quat_to_euler(d.qpos[3:7])), np.concatenate([vrel, d.qvel[3:6]])

    def current_here(self) -> np.ndarray:
        """The water's velocity (world) at the vehicle's CB now: the truth, for the recording
        and the estimator's reference (the guidance never reads it unless told it is known)."""
        return self.field.velocity(self.data.time, self.data.qpos[:3])

    def physics(self):
        """The context in which to step: hydrodynamics applied to this world's data, MuJoCo's
        warnings into `self.warnings`."""
        return self._physics

    def step(self, n: int = 1):
        """n physics steps; collision detection off for them where no contact can arise in
        them (`ContactGate`), which leaves every step as MuJoCo takes it finding none. The
        switch is left as it is between steps inside `physics()` (MuJoCo's option, changed
        only when the gate's answer changes) and put back when the context ends, or after
        the steps outside it."""
        clear = self._gate.clear(n)
        if clear is not self._undetected:
            self._detect(not clear)
        if self._physics.held:
            mujoco.mj_step(self.model, self.data, nstep=n)
            return
        try:
            mujoco.mj_step(self.model, self.data, nstep=n)
        finally:
            self._detect(True)

    def _detect(self, on: bool) -> None:
        """Collision detection on (MuJoCo's disable flags as they were) or off."""
        if on is not self._undetected:
            return
        if on:
            self._opt.disableflags = self._flags
        else:
            self._flags = self._opt.disableflags
            self._opt.disableflags = self._flags | NO_CONTACT
        self._undetected = not on


NO_CONTACT = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)


class ContactGate:
    """Whether the next n physics steps can hold a contact: collision detection (MuJoCo's
    broad and narrow phase, about a quarter of a step of this scene) finds none in them when
    the vehicle's bounding sphere (about its body origin, every geom's MuJoCo bounding
    radius and margin in, so its rotation does not matter) stays farther than the sum of the
    margins from every fixed geom it can touch: each fixed body's geoms within one sphere
    (the dock's panels; the world's own geoms, zones and hazards, one by one) and each plane
    (the seabed) by its distance. The steps move the vehicle at most n dt twice its speed now
    plus SLACK (an acceleration of 250 m/s^2 over two 10 ms steps from rest stays inside it;
    no force in the water comes near it, and a contact, the only one that could, is not
    possible there). A geom on another moving body keeps detection on always. With no
    contact detected MuJoCo's step is the same computation with detection on or off (no
    contact, no contact constraint), so the runs are the same bit for bit
    (tests/sim/test_seeded_runs.py and tests/sim/test_vehicle_physics.py)."""

    SLACK = 0.05  # m

    def __init__(self, model, vehicle_geoms: set[int], qpos, qvel):
        data = mujoco.MjData(model)  # the fixed geoms' poses, without touching the world's data
        mujoco.mj_kinematics(model, data)
        vehicle = sorted(vehicle_geoms)
        self.reach = max(float(np.linalg.norm(model.geom_pos[g]) + model.geom_rbound[g] + model.geom_margin[g]) for g in vehicle) + self.SLACK
        kinds = {(int(model.geom_contype[g]), int(model.geom_conaffinity[g])) for g in vehicle}
        bodies: dict[int, list[tuple[np.ndarray, float]]] = {}
        planes, self.never = [], False
        for g in range(model.ngeom):
            if g in vehicle_geoms or not any(c & int(model.geom_conaffinity[g]) or int(model.geom_contype[g]) & a for c, a in kinds):
                continue
            body = int(model.geom_bodyid[g])
            if int(model.body_weldid[body]) != 0:
                self.never = True  # a geom that moves: no bound here
            elif int(model.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_PLANE):
                planes.append((*data.geom_xpos[g], *data.geom_xmat[g].reshape(3, 3)[:, 2], float(model.geom_margin[g])))
            else:
                bodies.setdefault(g if body == 0 else -1 - body, []).append((data.geom_xpos[g].copy(), float(model.geom_rbound[g] + model.geom_margin[g])))
        spheres = []
        for parts in bodies.values():
            centre = np.mean([c for c, _ in parts], axis=0)
            spheres.append((*centre.tolist(), max(float(np.linalg.norm(c - centre)) + r for c, r in parts)))
        self.spheres = np.array(spheres, dtype=float).reshape(-1, 4)  # centre, radius
        self.planes = np.array(planes, dtype=float).reshape(-1, 7)  # a point, the normal, the margin
        self._reach = np.array([self.reach, 2.0 * float(model.opt.timestep)])
        # `contact_clear`'s arrays: the free joint's origin and its world velocity (the MjData's), the bounds
        self._words = words_of((qpos, 1), (qvel, 1), (self._reach, 1), (self.spheres, 2), (self.planes, 2))

    def clear(self, n: int) -> bool:
        """No contact can arise in the next n steps."""
        return not self.never and contact_clear(self._words, n)


@compiled
def contact_clear(words, n) -> bool:
    """ContactGate's test, compiled (a numba call costs less than the test in Python): the
    vehicle's bounding sphere, grown by n steps' travel, clear of every sphere and plane."""
    p, v, bound = vector(words, 0), vector(words, ARRAY_WORDS), vector(words, 2 * ARRAY_WORDS)
    spheres, planes = matrix(words, 3 * ARRAY_WORDS), matrix(words, 4 * ARRAY_WORDS)
    reach = bound[0] + n * bound[1] * math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    for i in range(spheres.shape[0]):
        dx, dy, dz, r = p[0] - spheres[i, 0], p[1] - spheres[i, 1], p[2] - spheres[i, 2], spheres[i, 3] + reach
        if dx * dx + dy * dy + dz * dz <= r * r:
            return False
    for i in range(planes.shape[0]):
        q = planes[i]
        if (p[0] - q[0]) * q[3] + (p[1] - q[1]) * q[4] + (p[2] - q[2]) * q[5] <= reach + q[6]:
            return False
    return True
