"""6-DOF hydrodynamic forces (Fossen's form) and their application through MuJoCo's
passive callback.

    M_RB nu' + C_RB(nu) nu + M_A nu_r' + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau

with nu_r = nu - nu_c for a constant, irrotational current. MuJoCo integrates M_RB,
C_RB and the weight; `body_wrench` gives everything velocity-dependent (C_A with the
Munk moment, linear and quadratic damping, body lift, fin lift, thrust);
`passive_force` adds buoyancy and the added-mass inertia.

Added mass (DESIGN.md, the classic trap): REMUS's Yvdot = Zwdot = -35.5 kg exceed
m = 30.5 kg, so an explicit force -M_A a_prev diverges (loop gain > 1). We put the
rotational added inertia into the free joint's body-frame rotational armature and the
largest translational added mass into its three (world-frame) translational armature
entries (isotropic, hence frame-invariant), and apply only the residual M_A - armature
explicitly with the previous step's acceleration (surge: -34.6 kg against 66 kg, loop
gain 0.52), together with the terms the armature gets wrong: the armature acts on the
world-frame acceleration, i.e. on a = nu' + omega x v in the body frame, where M_A needs
nu_r' = nu' + omega x v_c = a - omega x v_r. So the explicit force is
-(M_A - armature) a + M_A (omega x v_r, 0), a the previous step's acceleration.

Callbacks are process-wide and break later model compiles: install them only inside
`Hydrodynamics.installed()` (after compiling), which dispatches on the MjData in hand.

The two force routines are compiled (sim/jit.py: numba, scalar code on the MjData's own
arrays): the physics step costs about a third of what it did with them interpreted.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .jit import compiled
from .vehicle import VehicleParams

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
    empty when the thrusters' commands are forces, else kT per thruster (thrust kT n|n|)."""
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
            force = a if len(k_thrust) == 0 else k_thrust[j - n_fins] * a * abs(a)
        X += columns[0, j] * force
        Y += columns[1, j] * force
        Z += columns[2, j] * force
        K += columns[3, j] * force
        M += columns[4, j] * force
        N += columns[5, j] * force
    return X, Y, Z, K, M, N


@compiled
def passive_force(qpos, qvel, qacc, act, qfrc, inertia, coef, fins, columns, k_thrust):
    """Add the vehicle's passive force to qfrc (its free joint is the first): the body
    wrench, the added-mass inertia the armature does not carry, and buoyancy. `inertia`:
    the residual M_A - armature (6), M_A's diagonal (3) and coupling terms (a_vr, a_wq),
    the current (3, world) and the buoyancy B."""
    r0, r1, r2, r3, r4, r5, a0, a1, a2, a_vr, a_wq, cx, cy, cz, B = inertia
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = quat_to_matrix_jit(qpos[3], qpos[4], qpos[5], qpos[6])
    # body frame (x_b = R^T x_w): velocity through the water, previous step's acceleration
    vx, vy, vz, p, q, r = qvel[0] - cx, qvel[1] - cy, qvel[2] - cz, qvel[3], qvel[4], qvel[5]
    u = r00 * vx + r10 * vy + r20 * vz
    v = r01 * vx + r11 * vy + r21 * vz
    w = r02 * vx + r12 * vy + r22 * vz
    wx, wy, wz, dp, dq, dr = qacc[0], qacc[1], qacc[2], qacc[3], qacc[4], qacc[5]
    ax, ay, az = r00 * wx + r10 * wy + r20 * wz, r01 * wx + r11 * wy + r21 * wz, r02 * wx + r12 * wy + r22 * wz
    X, Y, Z, K, M, N = body_wrench(u, v, w, p, q, r, act, coef, fins, columns, k_thrust)
    # added-mass inertia the armature does not carry: -(M_A - armature) a + M_A (omega x v_r, 0)
    ox, oy, oz = q * w - r * v, r * u - p * w, p * v - q * u
    X += a0 * ox - r0 * ax
    Y += a1 * oy - r1 * ay - a_vr * dr
    Z += a2 * oz - r2 * az - a_wq * dq
    K -= r3 * dp
    M -= r4 * dq + a_wq * (az - oz)
    N -= r5 * dr + a_vr * (ay - oy)
    qfrc[0] += r00 * X + r01 * Y + r02 * Z
    qfrc[1] += r10 * X + r11 * Y + r12 * Z
    qfrc[2] += r20 * X + r21 * Y + r22 * Z - B  # buoyancy at the CB, world up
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
        self.k_thrust = np.array([th.kT for th in params.thrusters] if thrust_mode == "speed" else [], dtype=float)
        self._k = self.k_thrust.tolist()

    def thrusts(self, act: list[float]) -> list[float]:
        """Thrust (N) of each thruster from its lagged command (force, or speed in rad/s)."""
        n = self.n_thrusters
        if self.thrust_mode == "force":
            return act[:n]
        return [k * a * abs(a) for k, a in zip(self._k, act[:n], strict=True)]

    def wrench(self, u, v, w, p, q, r, act) -> tuple[float, ...]:
        """Body-frame (X, Y, Z, K, M, N) at the CB for relative velocities nu_r and actuator states."""
        act = np.asarray(act, dtype=float)
        return body_wrench(float(u), float(v), float(w), float(p), float(q), float(r), act, self.coef, self.fins, self.columns, self.k_thrust)


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


# MjData address -> the arguments of `passive_force` for it (its arrays, its vehicle's vectors)
_HANDLERS: dict[int, tuple] = {}


def _dispatch(m, d):
    args = _HANDLERS.get(d._address)
    if args is not None:
        passive_force(*args)


class Hydrodynamics:
    """The passive force of one MjData: hydrodynamics, buoyancy and the added-mass inertia.

    `armature()` gives the six dof_armature entries to set on the compiled model
    (sim/world.py does it); `naive=True` instead applies the whole M_A explicitly with the
    previous acceleration and no armature (the diverging scheme, kept for the test).
    """

    def __init__(self, params: VehicleParams, current=(0.0, 0.0, 0.0), thrust_mode="force", naive=False):
        self.model = HydroModel(params, thrust_mode)
        self.params = params
        self.current = tuple(float(c) for c in current) + (0.0,) * (3 - len(current))
        self.naive = naive
        a = self.model.a
        self.a_iso = 0.0 if naive else max(a[0], a[1], a[2])
        self.a_rot = (0.0, 0.0, 0.0) if naive else (a[3], a[4], a[5])
        res = (a[0] - self.a_iso, a[1] - self.a_iso, a[2] - self.a_iso, a[3] - self.a_rot[0], a[4] - self.a_rot[1], a[5] - self.a_rot[2])
        self.B = params.B
        self.inertia = np.array((*res, *a[:3], self.model.a_vr, self.model.a_wq, *self.current, self.B))

    def armature(self) -> list[float]:
        return [self.a_iso] * 3 + list(self.a_rot)

    def arguments(self, d) -> tuple:
        """`passive_force`'s arguments for the MjData d (views of its arrays)."""
        h = self.model
        return (d.qpos, d.qvel, d.qacc, d.act, d.qfrc_passive, self.inertia, h.coef, h.fins, h.columns, h.k_thrust)

    def apply(self, d) -> None:
        """Add the passive force to d.qfrc_passive (the vehicle's free joint is the first)."""
        passive_force(*self.arguments(d))

    def installed(self, data) -> _Installed:
        """A context in which this model's forces apply to `data`; compile no model meanwhile."""
        return _Installed(self, data)


class _Installed:
    """The context of `Hydrodynamics.installed`: a plain class, cheap enough to enter every
    control tick."""

    __slots__ = ("args", "hydro", "key")

    def __init__(self, hydro: Hydrodynamics, data):
        self.hydro, self.key = hydro, data._address
        self.args = hydro.arguments(data)

    def __enter__(self) -> Hydrodynamics:
        if self.key in _HANDLERS:
            raise RuntimeError("this MjData already has hydrodynamics installed")
        _HANDLERS[self.key] = self.args
        mujoco.set_mjcb_passive(_dispatch)
        return self.hydro

    def __exit__(self, *exc) -> None:
        del _HANDLERS[self.key]
        if not _HANDLERS:
            mujoco.set_mjcb_passive(None)
