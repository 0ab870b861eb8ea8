"""6-DOF hydrodynamic forces (Fossen's form) and their application through MuJoCo's
passive callback.

    M_RB nu' + C_RB(nu) nu + M_A nu_r' + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau

with nu_r = nu - nu_c for a constant, irrotational current. MuJoCo integrates M_RB,
C_RB and the weight; `HydroModel.wrench` gives everything velocity-dependent
(C_A with the Munk moment, linear and quadratic damping, body lift, fin lift, thrust);
`Hydrodynamics` adds buoyancy and the added-mass inertia.

Added mass (DESIGN.md, the classic trap): REMUS's Yvdot = Zwdot = -35.5 kg exceed
m = 30.5 kg, so an explicit force -M_A a_prev diverges (loop gain > 1). We put the
rotational added inertia into the free joint's body-frame rotational armature and the
largest translational added mass into its three (world-frame) translational armature
entries (isotropic, hence frame-invariant), and apply only the residual M_A - armature
explicitly with the previous step's acceleration (surge: -34.6 kg against 66 kg, loop
gain 0.52), together with the terms the armature gets wrong: the armature acts on the
world-frame acceleration, i.e. on nu' + omega x v in the body frame, where M_A needs
nu_r' = nu' + omega x v_c.

Callbacks are process-wide and break later model compiles: install them only inside
`Hydrodynamics.installed()` (after compiling), which dispatches on the MjData in hand.
The force routine is scalar Python: small-array numpy costs more per step than the math.
"""

from __future__ import annotations

import contextlib

import mujoco

from .vehicle import VehicleParams


class HydroModel:
    """The velocity-dependent body wrench at the CB origin, from precomputed scalars."""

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
        self.lin = [c[k] for k in ("Xu", "Yv", "Zw", "Kp", "Mq", "Nr")]
        self.quad = [c[k] for k in ("Xuu", "Yvv", "Yrr", "Zww", "Zqq", "Kpp", "Mww", "Mqq", "Nvv", "Nrr")]
        self.lift = [c[k] for k in ("Yuvl", "Zuwl", "Muwl", "Nuvl")]
        self.k_fin = 0.5 * c["Yuudr"]  # one fin of a pair
        self.stall = params.fins["stall"]
        g = params.geometry
        self.fins = [(pos, axis, _cross(pos, axis)) for pos, axis in zip(g.fin_pos, g.fin_axis)]
        # (axis, moment arm x axis) of every force: the four fins, then the five thrusters
        self.frames = [(axis, m) for _, axis, m in self.fins] + [
            (axis, _cross(pos, axis)) for pos, axis in zip(g.thruster_pos, g.thruster_axis)
        ]
        kt = params.thrusters["tunnel_kT"]
        self.k_thrust = [params.propeller["Tnn"], kt, kt, kt, kt]
        self.q_over_t = params.propeller["Qnn"] / params.propeller["Tnn"]

    def thrusts(self, act) -> list[float]:
        """Thrust (N) of each thruster from its lagged command (force, or speed in rad/s)."""
        if self.thrust_mode == "force":
            return [float(a) for a in act[:5]]
        return [k * a * abs(a) for k, a in zip(self.k_thrust, act[:5])]

    def wrench(self, u, v, w, p, q, r, act) -> list[float]:
        """Body-frame (X, Y, Z, K, M, N) at the CB for relative velocities nu_r and actuator states."""
        au, av, aw, ap, aq, ar = self.a
        # -C_A(nu_r) nu_r = [a1 x omega ; a1 x v + a2 x omega]  (Munk moment included)
        a1x, a1y, a1z = au * u, av * v + self.a_vr * r, aw * w + self.a_wq * q
        a2x, a2y, a2z = ap * p, aq * q + self.a_wq * w, ar * r + self.a_vr * v
        X = a1y * r - a1z * q
        Y = a1z * p - a1x * r
        Z = a1x * q - a1y * p
        K = a1y * w - a1z * v + a2y * r - a2z * q
        M = a1z * u - a1x * w + a2z * p - a2x * r
        N = a1x * v - a1y * u + a2x * q - a2y * p
        # linear and quadratic damping, cross-flow terms, body lift
        Xu, Yv, Zw, Kp, Mq, Nr = self.lin
        Xuu, Yvv, Yrr, Zww, Zqq, Kpp, Mww, Mqq, Nvv, Nrr = self.quad
        Yuv, Zuw, Muw, Nuv = self.lift
        X += Xu * u + Xuu * u * abs(u)
        Y += Yv * v + Yvv * v * abs(v) + Yrr * r * abs(r) + Yuv * u * v
        Z += Zw * w + Zww * w * abs(w) + Zqq * q * abs(q) + Zuw * u * w
        K += Kp * p + Kpp * p * abs(p)
        M += Mq * q + Mww * w * abs(w) + Mqq * q * abs(q) + Muw * u * w
        N += Nr * r + Nvv * v * abs(v) + Nrr * r * abs(r) + Nuv * u * v
        # fins: lift k (u_f^2 delta - u_f v_n) along each fin's axis, stalled beyond `stall`
        k, stall = self.k_fin, self.stall
        forces = []
        for ((px, py, pz), (nx, ny, nz), _), delta in zip(self.fins, act[5:9]):
            uf = u + q * pz - r * py
            if uf <= 1e-6:
                forces.append(0.0)  # no flow over the fin from ahead: no lift
                continue
            vn = (v + r * px - p * pz) * ny + (w + p * py - q * px) * nz + uf * nx
            alpha = delta - vn / uf
            alpha = stall if alpha > stall else (-stall if alpha < -stall else alpha)
            forces.append(k * uf * uf * alpha)
        # thrusters along their axes at their sites: fins and thrusters both act as F along an
        # axis at a point, so one loop applies them
        T = self.thrusts(act)
        for ((nx, ny, nz), (mx, my, mz)), F in zip(self.frames, forces + T):
            X += F * nx
            Y += F * ny
            Z += F * nz
            K += F * mx
            M += F * my
            N += F * mz
        # the propeller's reaction torque in roll
        K += self.q_over_t * T[0]
        return [X, Y, Z, K, M, N]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def quat_to_matrix(qw, qx, qy, qz):
    """Rows of the body-to-world rotation matrix R of a unit quaternion (w, x, y, z)."""
    return (
        (1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)),
        (2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)),
        (2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)),
    )


_HANDLERS: dict[int, "Hydrodynamics"] = {}


def _dispatch(m, d):
    handler = _HANDLERS.get(d._address)
    if handler is not None:
        handler.apply(d)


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
        self.res = [a[0] - self.a_iso, a[1] - self.a_iso, a[2] - self.a_iso, a[3] - self.a_rot[0], a[4] - self.a_rot[1], a[5] - self.a_rot[2]]
        self.B = params.B

    def armature(self) -> list[float]:
        return [self.a_iso] * 3 + list(self.a_rot)

    def apply(self, d) -> None:
        qw, qx, qy, qz = d.qpos[3:7].tolist()
        vxw, vyw, vzw, p, q, r = d.qvel.tolist()
        ax_w, ay_w, az_w, dp, dq, dr = d.qacc.tolist()
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = quat_to_matrix(qw, qx, qy, qz)
        # body-frame velocity, current and (previous step's) acceleration: x_b = R^T x_w
        u = r00 * vxw + r10 * vyw + r20 * vzw
        v = r01 * vxw + r11 * vyw + r21 * vzw
        w = r02 * vxw + r12 * vyw + r22 * vzw
        cx, cy, cz = self.current
        ucb = r00 * cx + r10 * cy + r20 * cz
        vcb = r01 * cx + r11 * cy + r21 * cz
        wcb = r02 * cx + r12 * cy + r22 * cz
        du = r00 * ax_w + r10 * ay_w + r20 * az_w - (q * w - r * v)
        dv = r01 * ax_w + r11 * ay_w + r21 * az_w - (r * u - p * w)
        dw = r02 * ax_w + r12 * ay_w + r22 * az_w - (p * v - q * u)
        X, Y, Z, K, M, N = self.model.wrench(u - ucb, v - vcb, w - wcb, p, q, r, d.act.tolist())
        # added-mass inertia not carried by the armature: -M_A nu_r' + armature's share
        h = self.model
        res = self.res
        ocx, ocy, ocz = q * wcb - r * vcb, r * ucb - p * wcb, p * vcb - q * ucb  # omega x v_c
        ovx, ovy, ovz = q * w - r * v, r * u - p * w, p * v - q * u  # omega x v
        a = h.a
        ai = self.a_iso
        X += -res[0] * du - a[0] * ocx + ai * ovx
        Y += -res[1] * dv - h.a_vr * dr - a[1] * ocy + ai * ovy
        Z += -res[2] * dw - h.a_wq * dq - a[2] * ocz + ai * ovz
        K += -res[3] * dp
        M += -res[4] * dq - h.a_wq * (dw + ocz)
        N += -res[5] * dr - h.a_vr * (dv + ocy)
        f = d.qfrc_passive
        f[0] += r00 * X + r01 * Y + r02 * Z
        f[1] += r10 * X + r11 * Y + r12 * Z
        f[2] += r20 * X + r21 * Y + r22 * Z - self.B  # buoyancy at the CB, world up
        f[3] += K
        f[4] += M
        f[5] += N

    @contextlib.contextmanager
    def installed(self, data):
        """Apply this model's forces to `data` while inside; compile no model meanwhile."""
        key = data._address
        if key in _HANDLERS:
            raise RuntimeError("this MjData already has hydrodynamics installed")
        _HANDLERS[key] = self
        mujoco.set_mjcb_passive(_dispatch)
        try:
            yield self
        finally:
            del _HANDLERS[key]
            if not _HANDLERS:
                mujoco.set_mjcb_passive(None)
