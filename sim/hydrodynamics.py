"""6-DOF hydrodynamic forces (Fossen's form) and their application through MuJoCo's
passive callback, in a current that varies in time and space (sim/current.py).

    M_RB nu' + C_RB(nu) nu + M_A nu_r' + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau + tau_FK

MuJoCo integrates M_RB, C_RB and the weight; `body_wrench` gives everything
velocity-dependent (C_A with the Munk moment, linear and quadratic damping, body lift,
fin lift, thrust); `passive_force` adds buoyancy, the added-mass inertia and the
Froude-Krylov force.

The water (derivation). The current c(p, t) (world NED) is sampled at the centre of
buoyancy o, the body frame's origin, with its local rate dc/dt and gradient J = dc/dp
(`current_at`); over the vehicle's 1.3 m it is taken as uniform plus a rotation. With
R the body-to-world rotation, v_o the origin's world velocity and omega the body's rate:
- the velocity through the water is nu_r = [R^T (v_o - c); omega - R^T Omega_c], Omega_c =
  curl(c) / 2 the water's own rotation rate (a shear U(z) rotates the water at U'(z)/2);
  every velocity-dependent term (damping, lift, Munk, fins, thrust) sees nu_r;
- the added-mass force is Fossen's -M_A nu_r', nu_r' the rate of nu_r's body-frame
  components: d/dt (R^T c) = R^T c_dot - omega x R^T c, with c_dot = dc/dt + J v_o the
  water's rate along the vehicle's path (local plus advective), so the linear part is
  nu_r' = nu' - R^T c_dot + omega x R^T c;
- the pressure gradient that accelerates the water pushes the displaced volume alike
  (Froude-Krylov): tau_FK = m_f [R^T Dc/Dt; 0] at the CB, m_f = rho V = B / g and Dc/Dt =
  dc/dt + J c the water's own (material) acceleration.
A neutrally buoyant body (m = m_f) at rest in a uniformly accelerating flow then has
(m + A)(v' - c_dot) = (m_f - m) c_dot = 0: it follows the water exactly, whatever its
added mass and drag. Decisions: the rate of the water's rotation (second derivatives of
c) is left out of nu_r'; the added mass acts on the rate along the path, as Fossen's
nu_r', where Auton, Hunt & Prud'homme (1988) put the material derivative for a sphere:
the two differ by A J (v_o - c), below 0.2 N for the 0.01 1/s shear of the `shear`
scenario at 0.5 m/s; a body long against the flow's scale (the vehicle in a jet) would
need the flow along its length (strip theory), which is not modelled.

Added mass (the classic trap of MuJoCo AUV models): REMUS's Yvdot = Zwdot = -35.5 kg exceed
m = 30.5 kg, so an explicit force -M_A a_prev diverges (loop gain > 1). We put the
rotational added inertia into the free joint's body-frame rotational armature and the
largest translational added mass into its three (world-frame) translational armature
entries (isotropic, hence frame-invariant), and apply only the residual M_A - armature
explicitly with the previous step's acceleration (surge: -34.6 kg against 66 kg, loop
gain 0.52), together with the terms the armature gets wrong: the armature acts on the
world-frame acceleration, i.e. on a = nu' + omega x v in the body frame, where M_A needs
nu_r' = a - omega x v_r - R^T c_dot. So the explicit force is
-(M_A - armature) a + M_A (omega x v_r + R^T c_dot, 0), a the previous step's
acceleration; the water's rate c_dot is this step's (a forcing, not a feedback).

Thrust in `speed` mode (T = kT n|n| - kTa |n| u_a): a propeller's thrust falls with its
advance speed u_a through the water along its axis (a K_T(J) falling linearly with the
advance ratio J; the vehicle table's `J0`, `diameter`, `wake_fraction`, sim/vehicle.py).

The two force routines are compiled (sim/jit.py: numba, scalar code on the MjData's own
arrays): the physics step costs about a third of what it did with them interpreted.

MuJoCo calls compiled code. Callbacks are process-wide and break later model compiles:
install them only inside `Hydrodynamics.installed()` (after compiling). The callback is a
numba cfunc (`_passive`, mjcb_passive's void(const mjModel*, mjData*)) that calls
`passive_force` with no Python between (a physics step of the offline scenario 19k machine
instructions fewer than through pybind11 and numba's dispatcher, README). It gets the two
pointers only, so it finds the MjData in a registry: SLOTS rows of int64 words in this
process's memory (`jit.SharedTable`) whose address LLVM resolves by a symbol when the code
is linked, so numba's on-disk cache holds nothing of one process. A slot holds the MjData's
address (its key; 0 a free slot), the address of its `time`, then per array argument the
data's address and sizes (the MjData's own arrays, which stay in its buffer for its life,
the vehicle's vectors and the current's arrays, all kept referenced by the context). An
MjData in no slot gets no force. Entering writes a slot (its key last) and refuses an
MjData already installed; leaving clears it (its key first) and, with the last, removes
the callback. `time` is the one field read from the struct itself: its offset is found
once a process by setting d.time to two sentinels in turn (`_time_offset`) and checked on
each MjData (a mismatch raises). Once a process the cfunc's force is checked against
`passive_force` run by Python on a state with every term at work (`_check`: a cfunc loaded
with code older than current.py's or jit.py's would differ; its cache's stamp holds every
kernel module's digest, as `compiled`'s does, and the check guards where numba names its
stamp otherwise). Where the probe finds nothing, numba cannot build the cfunc or the check
fails, MuJoCo calls the Python `_dispatch` instead, with a RuntimeWarning once saying why
(`passive_callback()` says which). Both give the same forces bit for bit
(tests/sim/test_passive_callback.py). Over 400 lines, one module: numba's cache tracks only
the file of the function it compiles, and the cfunc carries passive_force's code, so it
sits in passive_force's file, where an edit of the force recompiles it too.
"""

from __future__ import annotations

import ctypes
import math
import warnings

import mujoco
import numpy as np
from numba import types

from .current import OUT, CurrentField, constant_field, current_at
from .jit import ARRAY_WORDS, SharedTable, array_words, callback, compiled, grid, matrix, number, vector
from .vehicle import G, VehicleParams

# the order of the coefficient vector `HydroModel.coef` (diagonal added mass, the two
# coupling terms, damping, body lift; then one fin's lift factor and its stall angle)
COEFFICIENTS = (
    *("au", "av", "aw", "ap", "aq", "ar", "a_vr", "a_wq"),
    *("Xu", "Yv", "Zw", "Kp", "Mq", "Nr"),
    *("Xuu", "Yvv", "Yrr", "Zww", "Zqq", "Kpp", "Mww", "Mqq", "Nvv", "Nrr"),
    *("Yuvl", "Zuwl", "Muwl", "Nuvl", "k_fin", "stall"),
)


def quat_to_matrix(qw, qx, qy, qz):
    """Rows of the body-to-world rotation matrix R of a unit quaternion (w, x, y, z)."""
    return (
        (1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)),
        (2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)),
        (2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)),
    )


quat_to_matrix_jit = compiled(quat_to_matrix)  # the same, compiled for passive_force


@compiled
def body_wrench(u, v, w, p, q, r, act, coef, fins, columns, k_thrust):
    """Body-frame (X, Y, Z, K, M, N) at the CB for relative velocities nu_r and actuator
    states `act` (the thrusters' lagged commands, then the fins' angles).

    `coef` as COEFFICIENTS; `fins` (n_fins, 8): per fin the lever (y, z) of the flow along
    x at the fin, its lift axis n and the moment arm r x n; `columns` (6, n_fins +
    n_thrusters): the wrench per newton of each fin's and thruster's force; `k_thrust`:
    (0, 2) when the thrusters' commands are forces, else (kT, kTa) per thruster (thrust
    kT n|n| - kTa |n| u_a, u_a the advance speed through the water along its axis)."""
    (au, av, aw, ap, aq, ar, a_vr, a_wq, Xu, Yv, Zw, Kp, Mq, Nr,
     Xuu, Yvv, Yrr, Zww, Zqq, Kpp, Mww, Mqq, Nvv, Nrr, Yuv, Zuw, Muw, Nuv, k, stall) = coef  # fmt: skip
    # -C_A(nu_r) nu_r = [a1 x omega ; a1 x v + a2 x omega]  (Munk moment included)
    a1x, a1y, a1z = au * u, av * v + a_vr * r, aw * w + a_wq * q
    a2x, a2y, a2z = ap * p, aq * q + a_wq * w, ar * r + a_vr * v
    # plus linear and quadratic damping, cross-flow terms, body lift
    uu, vv, ww, pp, qq, rr = u * abs(u), v * abs(v), w * abs(w), p * abs(p), q * abs(q), r * abs(r)
    X = a1y * r - a1z * q + Xu * u + Xuu * uu
    Y = a1z * p - a1x * r + Yv * v + Yvv * vv + Yrr * rr + Yuv * u * v
    Z = a1x * q - a1y * p + Zw * w + Zww * ww + Zqq * qq + Zuw * u * w
    K = a1y * w - a1z * v + a2y * r - a2z * q + Kp * p + Kpp * pp
    M = a1z * u - a1x * w + a2z * p - a2x * r + Mq * q + Mww * ww + Mqq * qq + Muw * u * w
    N = a1x * v - a1y * u + a2x * q - a2y * p + Nr * r + Nvv * vv + Nrr * rr + Nuv * u * v
    n_fins, n_thrusters = fins.shape[0], columns.shape[1] - fins.shape[0]
    for j in range(n_fins + n_thrusters):
        if j < n_fins:
            # fin lift k (u_f^2 delta - u_f v_n) along its axis, stalled beyond `stall`;
            # no flow over the fin from ahead, no lift
            f = fins[j]
            uf = u + q * f[1] - r * f[0]
            if uf <= 1e-6:
                continue
            alpha = act[n_thrusters + j] - (f[2] * u + f[3] * v + f[4] * w + f[5] * p + f[6] * q + f[7] * r) / uf
            alpha = min(max(alpha, -stall), stall)
            force = k * uf * uf * alpha
        else:  # a thruster's force along its axis at its site, with its reaction torque
            a = act[j - n_fins]
            if len(k_thrust) == 0:
                force = a
            else:
                ua = columns[0, j] * u + columns[1, j] * v + columns[2, j] * w
                force = k_thrust[j - n_fins, 0] * a * abs(a) - k_thrust[j - n_fins, 1] * abs(a) * ua
        X += columns[0, j] * force
        Y += columns[1, j] * force
        Z += columns[2, j] * force
        K += columns[3, j] * force
        M += columns[4, j] * force
        N += columns[5, j] * force
    return X, Y, Z, K, M, N


@compiled
def passive_force(qpos, qvel, qacc, act, qfrc, inertia, coef, fins, columns, k_thrust, spec, series, profile, grid, t, water) -> None:
    """Add the vehicle's passive force to qfrc (its free joint is the first): the body
    wrench, the added-mass inertia the armature does not carry, the Froude-Krylov force
    and buoyancy. `inertia`: the residual M_A - armature (6), M_A's diagonal (3) and
    coupling terms (a_vr, a_wq), the buoyancy B and the displaced mass m_f; `spec`,
    `series`, `profile`, `grid`: the current (sim/current.py) at time t; `water` (15)
    receives current_at's sample at the CB."""
    r0, r1, r2, r3, r4, r5, a0, a1, a2, a_vr, a_wq, B, m_f = inertia
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = quat_to_matrix_jit(qpos[3], qpos[4], qpos[5], qpos[6])
    current_at(spec, series, profile, grid, qpos[0], qpos[1], qpos[2], t, water)
    cx, cy, cz = water[0], water[1], water[2]
    J00, J01, J02, J10, J11, J12, J20, J21, J22 = water[6], water[7], water[8], water[9], water[10], water[11], water[12], water[13], water[14]
    vx, vy, vz = qvel[0], qvel[1], qvel[2]
    # the water's rate along the path (c_dot) and its own acceleration (Dc/Dt), world frame
    dx, dy, dz = water[3] + J00 * vx + J01 * vy + J02 * vz, water[4] + J10 * vx + J11 * vy + J12 * vz, water[5] + J20 * vx + J21 * vy + J22 * vz
    mx, my, mz = water[3] + J00 * cx + J01 * cy + J02 * cz, water[4] + J10 * cx + J11 * cy + J12 * cz, water[5] + J20 * cx + J21 * cy + J22 * cz
    # the water's rotation rate curl(c) / 2, world frame
    wrx, wry, wrz = 0.5 * (J21 - J12), 0.5 * (J02 - J20), 0.5 * (J10 - J01)
    # body frame (x_b = R^T x_w): velocity through the water, previous step's acceleration
    ex, ey, ez, p, q, r = vx - cx, vy - cy, vz - cz, qvel[3], qvel[4], qvel[5]
    u = r00 * ex + r10 * ey + r20 * ez
    v = r01 * ex + r11 * ey + r21 * ez
    w = r02 * ex + r12 * ey + r22 * ez
    wx, wy, wz, dp, dq, dr = qacc[0], qacc[1], qacc[2], qacc[3], qacc[4], qacc[5]
    ax, ay, az = r00 * wx + r10 * wy + r20 * wz, r01 * wx + r11 * wy + r21 * wz, r02 * wx + r12 * wy + r22 * wz
    bx, by, bz = r00 * dx + r10 * dy + r20 * dz, r01 * dx + r11 * dy + r21 * dz, r02 * dx + r12 * dy + r22 * dz
    pr = p - (r00 * wrx + r10 * wry + r20 * wrz)
    qr = q - (r01 * wrx + r11 * wry + r21 * wrz)
    rr = r - (r02 * wrx + r12 * wry + r22 * wrz)
    X, Y, Z, K, M, N = body_wrench(u, v, w, pr, qr, rr, act, coef, fins, columns, k_thrust)
    # added-mass inertia the armature does not carry: -(M_A - armature) a + M_A (omega x v_r + R^T c_dot, 0)
    ox, oy, oz = q * w - r * v + bx, r * u - p * w + by, p * v - q * u + bz
    X += a0 * ox - r0 * ax
    Y += a1 * oy - r1 * ay - a_vr * dr
    Z += a2 * oz - r2 * az - a_wq * dq
    K -= r3 * dp
    M -= r4 * dq + a_wq * (az - oz)
    N -= r5 * dr + a_vr * (ay - oy)
    qfrc[0] += r00 * X + r01 * Y + r02 * Z + m_f * mx  # Froude-Krylov at the CB
    qfrc[1] += r10 * X + r11 * Y + r12 * Z + m_f * my
    qfrc[2] += r20 * X + r21 * Y + r22 * Z + m_f * mz - B  # buoyancy at the CB, world up
    qfrc[3] += K
    qfrc[4] += M
    qfrc[5] += N


class HydroModel:
    """The velocity-dependent body wrench at the CB origin (`body_wrench`), its vectors
    built once from the vehicle's table and geometry.

    The vehicle's actuators are read from `act` in the MJCF's order: the thrusters' lagged
    commands (force, or shaft speed), then the fins' angles."""

    def __init__(self, params: VehicleParams, thrust_mode: str = "force"):
        if params.geometry is None:
            raise ValueError("VehicleParams needs its geometry (VehicleParams.with_geometry)")
        if thrust_mode not in ("force", "speed"):
            raise ValueError(f"thrust_mode must be 'force' or 'speed', got {thrust_mode!r}")
        self.params = params
        self.thrust_mode = thrust_mode
        c = params.coef
        A = params.added_mass_matrix()
        self.a = [A[i, i] for i in range(6)]
        self.a_vr = A[1, 5]
        self.a_wq = A[2, 4]
        named = {"a_vr": self.a_vr, "a_wq": self.a_wq, "k_fin": 0.5 * c["Yuudr"], "stall": params.fins.stall}  # k_fin: one fin of a pair
        named |= dict(zip(("au", "av", "aw", "ap", "aq", "ar"), self.a, strict=True))
        self.coef = np.array([named[k] if k in named else c[k] for k in COEFFICIENTS])
        g = params.geometry
        # per fin: the lever (y, z) for the flow along x at the fin, the lift axis n and the
        # moment arm r x n (the normal flow is n . (v + omega x r) = n . v + (r x n) . omega)
        self.fins = np.array([(pos[1], pos[2], *axis, *_cross(pos, axis)) for pos, axis in zip(g.fin_pos, g.fin_axis, strict=True)]).reshape(-1, 8)
        # the wrench per newton of every force (the fins', then the thrusters', each along its
        # axis at its point; a thruster's reaction torque kQ/kT along its axis included)
        columns = [(*axis, *_cross(pos, axis)) for pos, axis in zip(g.fin_pos, g.fin_axis, strict=True)] + [
            (*axis, *(m + th.kQ / th.kT * a for m, a in zip(_cross(pos, axis), axis, strict=True)))
            for th, pos, axis in zip(params.thrusters, g.thruster_pos, g.thruster_axis, strict=True)
        ]
        self.columns = np.array(columns, dtype=float).reshape(-1, 6).T.copy()
        self.n_thrusters = len(params.thrusters)
        self.k_thrust = np.array([(th.kT, th.kTa) for th in params.thrusters] if thrust_mode == "speed" else [], dtype=float).reshape(-1, 2)

    def wrench(self, u, v, w, p, q, r, act) -> tuple[float, ...]:
        """Body-frame (X, Y, Z, K, M, N) at the CB for relative velocities nu_r and actuator states."""
        act = np.asarray(act, dtype=float)
        return body_wrench(float(u), float(v), float(w), float(p), float(q), float(r), act, self.coef, self.fins, self.columns, self.k_thrust)


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


class Hydrodynamics:
    """The passive force of one MjData: hydrodynamics, buoyancy and the added-mass inertia.

    `armature()` gives the six dof_armature entries to set on the compiled model
    (sim/world.py does it); `naive=True` instead applies the whole M_A explicitly with the
    previous acceleration and no armature (the diverging scheme, kept for the test).
    """

    def __init__(self, params: VehicleParams, current: CurrentField | tuple = (0.0, 0.0, 0.0), thrust_mode="force", naive=False):
        self.model = HydroModel(params, thrust_mode)
        self.params = params
        self.field = current if isinstance(current, CurrentField) else constant_field(current)
        self.naive = naive
        a = self.model.a
        self.a_iso = 0.0 if naive else max(a[0], a[1], a[2])
        self.a_rot = (0.0, 0.0, 0.0) if naive else (a[3], a[4], a[5])
        res = (a[0] - self.a_iso, a[1] - self.a_iso, a[2] - self.a_iso, a[3] - self.a_rot[0], a[4] - self.a_rot[1], a[5] - self.a_rot[2])
        self.B = params.B
        self.inertia = np.array((*res, *a[:3], self.model.a_vr, self.model.a_wq, self.B, self.B / G))
        self.water = np.zeros(OUT)  # the current at the CB, as the last physics step saw it

    def armature(self) -> list[float]:
        return [self.a_iso] * 3 + list(self.a_rot)

    def arguments(self, d) -> tuple:
        """`passive_force`'s arguments for the MjData d but the time (views of its arrays)."""
        h = self.model
        return (d.qpos, d.qvel, d.qacc, d.act, d.qfrc_passive, self.inertia, h.coef, h.fins, h.columns, h.k_thrust, *self.field.arrays())

    def apply(self, d) -> None:
        """Add the passive force to d.qfrc_passive (the vehicle's free joint is the first)."""
        passive_force(*self.arguments(d), d.time, self.water)

    def installed(self, data) -> _Installed:
        """A context in which this model's forces apply to `data`; compile no model meanwhile."""
        return _Installed(self, data)


# MuJoCo's passive callback. Compiled: a slot of the registry per installed MjData holds its
# address (0: a free slot), its time's address, then passive_force's arrays (jit.array_words).
ARRAY_NDIM = (1, 1, 1, 1, 1, 1, 1, 2, 2, 2, 1, 2, 2, 4, 1)  # qpos ... grid (`arguments`), water
SLOTS = 32  # MjData with hydrodynamics installed at once
_AT = tuple(2 + ARRAY_WORDS * j for j in range(len(ARRAY_NDIM)))  # each array's first word
_REGISTRY = SharedTable("auvdock_passive_registry", SLOTS, _AT[-1] + ARRAY_WORDS)
_registry = _REGISTRY.table
_SLOT_OF: dict[int, int] = {}  # MjData address -> its slot
_FREE = list(range(SLOTS))
_HANDLERS: dict[int, tuple] = {}  # the Python callback's: MjData address -> passive_force's arguments
_COMPILED: list = []  # once a process: [(the callback's ctypes pointer, mjData.time's offset) or None]
_SENTINELS = (-1.2345678901234567e-300, 9.876543210987654e301)


def _passive(m, d):
    """mjcb_passive(const mjModel* m, mjData* d), the pointers as integers: the force of the
    slot that holds d; none if no slot does."""
    slots = _registry()
    for i in range(SLOTS):
        s = slots[i]
        if s[0] == d:
            a = _AT
            passive_force(
                vector(s, a[0]), vector(s, a[1]), vector(s, a[2]), vector(s, a[3]), vector(s, a[4]), vector(s, a[5]), vector(s, a[6]),
                matrix(s, a[7]), matrix(s, a[8]), matrix(s, a[9]), vector(s, a[10]), matrix(s, a[11]), matrix(s, a[12]), grid(s, a[13]),
                number(s[1]), vector(s, a[14]),
            )  # fmt: skip
            return


def _dispatch(m, d):
    """The Python callback (where the compiled one cannot be built)."""
    args = _HANDLERS.get(d._address)
    if args is not None:
        passive_force(*args[0], d.time, args[1])


def _time_offset(d) -> int | None:
    """mjData.time's byte offset in the struct, or None: the one word that follows d.time
    set to each of two sentinels in turn. The struct is read in 512-byte blocks up to it:
    the header ends with time, and the struct goes on past it (energy, the buffers' and the
    arrays' pointers)."""
    saved = d.time
    try:
        for start in range(0, 1 << 20, 512):
            d.time = _SENTINELS[0]
            block = np.ctypeslib.as_array((ctypes.c_double * 64).from_address(d._address + start))
            for i in np.flatnonzero(block == _SENTINELS[0]):
                d.time = _SENTINELS[1]
                if block[i] == _SENTINELS[1]:
                    return start + 8 * int(i)
                d.time = _SENTINELS[0]
        return None
    finally:
        d.time = saved


def _build(d, args):
    """(the compiled callback, its ctypes pointer, mjData.time's offset), or None with a warning."""
    try:
        offset = _time_offset(d)
        if offset is None:
            raise RuntimeError("mjData.time not found in the MjData's memory")
        compiled_callback = callback(types.void(types.intp, types.intp))(_passive)  # kept: it owns the code
        _check(compiled_callback, args)
        return compiled_callback, compiled_callback.ctypes, offset
    except Exception as e:  # numba's, the probe's, the check's: the Python callback still works
        warnings.warn(f"MuJoCo calls the passive force through Python (the same force, a slower step): {e}", RuntimeWarning, stacklevel=4)
        return None


def _check(compiled_callback, args) -> None:
    """Raise unless the compiled callback gives the force `passive_force` gives run by Python
    (its calls compiled), into arrays of its own, on a state of its own with every velocity,
    acceleration and actuator at work: numba's cache follows this file only, so a cfunc
    loaded with code older than current.py's or jit.py's (or a slot read wrongly) differs."""
    qpos, qvel, qacc, act = args[0][:4]
    quat = np.array([0.9, 0.1, -0.2, 0.3]) / math.sqrt(0.95)
    state = (np.r_[2.0, -3.0, 6.0, quat, qpos[7:] * 0], np.arange(1.0, qvel.size + 1) / 20, np.full(qacc.size, 0.01), np.linspace(-0.3, 0.3, act.size))
    time = np.array([12.5])
    forces = []
    for by_cfunc in (True, False):
        qfrc, water = np.zeros_like(args[0][4]), np.zeros(OUT)
        arrays = (*state, qfrc, *args[0][5:], water)
        if by_cfunc:
            row = _REGISTRY.words[_FREE[-1]]  # a free slot, keyed by an address no MjData has
            row[1:], row[0] = _words(time.ctypes.data, arrays), water.ctypes.data
            compiled_callback.ctypes(0, water.ctypes.data)
            row[:] = 0
        else:
            passive_force.py_func(*arrays[:-1], time[0], water)
        forces.append(np.concatenate([qfrc, water]))
    if not np.allclose(forces[0], forces[1], rtol=1e-12, atol=1e-12, equal_nan=True):
        raise RuntimeError("the compiled callback's force is not passive_force's (numba's cache older than sim/current.py or sim/jit.py?)")


def _words(time: int, arrays) -> np.ndarray:
    """A slot's words but its key: the time's address, then every array's (jit.array_words)."""
    words = (w for a, n in zip(arrays, ARRAY_NDIM, strict=True) for w in array_words(a, n))
    return np.array([time, *words], dtype=np.int64)


def _slot_words(d, args) -> np.ndarray | None:
    """A slot's words for MjData d but its address, or None where this process calls the
    Python callback."""
    if not _COMPILED:
        _COMPILED.append(_build(d, args))
    if _COMPILED[0] is None:
        return None
    offset = _COMPILED[0][2]
    saved, d.time = d.time, _SENTINELS[1]
    found, d.time = ctypes.c_double.from_address(d._address + offset).value, saved
    if found != _SENTINELS[1]:
        raise RuntimeError(f"this MjData's time is not at byte {offset} of its struct, as the process's first MjData's was")
    return _words(d._address + offset, (*args[0], args[1]))


def passive_callback() -> str:
    """How MuJoCo calls the passive force in this process: 'compiled', 'python' (the
    compiled callback could not be built: a warning said why), or 'undecided' (no MjData
    has had hydrodynamics installed yet)."""
    return "undecided" if not _COMPILED else "python" if _COMPILED[0] is None else "compiled"


class _Installed:
    """The context of `Hydrodynamics.installed`: a plain class, cheap enough to enter every
    control tick. The MjData's arrays stay referenced here while a slot may point at them."""

    __slots__ = ("args", "data", "hydro", "key", "words")

    def __init__(self, hydro: Hydrodynamics, data):
        self.hydro, self.data, self.key = hydro, data, data._address
        self.args = (hydro.arguments(data), hydro.water)
        self.words: np.ndarray | bool | None = False  # False: not known until the first entry

    def __enter__(self) -> Hydrodynamics:
        if self.key in _SLOT_OF or self.key in _HANDLERS:
            raise RuntimeError("this MjData already has hydrodynamics installed")
        if self.words is False:
            self.words = _slot_words(self.data, self.args)
        if self.words is None:
            _HANDLERS[self.key] = self.args
            mujoco.set_mjcb_passive(_dispatch)
            return self.hydro
        if not _FREE:
            raise RuntimeError(f"at most {SLOTS} MjData can have hydrodynamics installed at once")
        slot = _FREE.pop()
        row = _REGISTRY.words[slot]
        row[1:] = self.words
        row[0] = self.key  # last: the slot is whole before the callback can match it
        _SLOT_OF[self.key] = slot
        mujoco.set_mjcb_passive(_COMPILED[0][1])
        return self.hydro

    def __exit__(self, *exc) -> None:
        slot = _SLOT_OF.pop(self.key, None)
        if slot is None:
            del _HANDLERS[self.key]
        else:
            _REGISTRY.words[slot, 0] = 0  # first: the callback matches the slot no more
            _REGISTRY.words[slot, 1:] = 0
            _FREE.append(slot)
        if not _HANDLERS and not _SLOT_OF:
            mujoco.set_mjcb_passive(None)
