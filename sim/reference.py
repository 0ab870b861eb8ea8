"""Independent reference for the MuJoCo vehicle: the same equations as an ODE with the
full M = M_RB + M_A inverted directly, integrated by scipy's solve_ivp.

    (M_RB + M_A) nu' = tau_h(nu_r, act) + g(eta) - c_RB(nu) - M_A [omega x v_c - R^T c_dot; 0] + m_f [R^T Dc/Dt; 0]

Fossen's form in a current that varies (sim/hydrodynamics.py derives it): v_c = R^T c
the current at the CB in the body frame, nu_r = [v - v_c; omega - R^T curl(c) / 2],
c_dot = dc/dt + J v_o the water's rate along the path, Dc/Dt = dc/dt + J c its own
acceleration (Froude-Krylov, m_f = B / g).
It shares with the simulator only the velocity-dependent force routine
(`HydroModel.wrench`: C_A, damping, lift, fins, thrust); the rigid-body dynamics, the
restoring forces, the added-mass inertia and the actuator lags are its own.
State: position (3, world NED), quaternion (4), body velocity nu (6), actuator states (9).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from .current import CurrentField, constant_field
from .hydrodynamics import HydroModel
from .vehicle import G, VehicleParams
from .world import euler_to_quat


def _skew(a):
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def _rot(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


class ReferenceVehicle:
    """The 6-DOF vehicle as an ODE. `taus` and `limits` are the actuators' lags and ranges."""

    def __init__(self, params: VehicleParams, current: CurrentField | tuple = (0.0, 0.0, 0.0), thrust_mode="force", taus=None, limits=None):
        self.params = params
        self.hydro = HydroModel(params, thrust_mode)
        self.field = current if isinstance(current, CurrentField) else constant_field(current)
        self.M = params.rigid_body_matrix() + params.added_mass_matrix()
        self.A = params.added_mass_matrix()
        self.Minv = np.linalg.inv(self.M)
        self.rg = np.array(params.rg)
        S = _skew(self.rg)
        self.I_o = np.diag(params.I_cg) - params.m * S @ S
        self.taus = np.asarray(taus, dtype=float)
        self.limits = np.asarray(limits, dtype=float)

    def rhs(self, t, x, ctrl_at):
        P = self.params
        q = x[3:7]
        R = _rot(q)
        v, om = x[7:10], x[10:13]
        act = x[13:22]
        water = self.field.sample(t, x[:3])
        c, J = water[:3], water[6:].reshape(3, 3)
        c_dot = water[3:6] + J @ (R @ v)  # along the path
        Dc = water[3:6] + J @ c  # the water's own acceleration
        spin = 0.5 * np.array([J[2, 1] - J[1, 2], J[0, 2] - J[2, 0], J[1, 0] - J[0, 1]])
        vcb = R.T @ c
        nu_r = np.concatenate([v - vcb, om - R.T @ spin])
        tau = np.array(self.hydro.wrench(*nu_r, act))
        # restoring: weight at the CG, buoyancy at the CB (origin)
        Fw = R.T @ np.array([0.0, 0.0, P.W])
        Fb = R.T @ np.array([0.0, 0.0, -P.B])
        tau[:3] += Fw + Fb
        tau[3:] += np.cross(self.rg, Fw)
        # rigid-body Coriolis and centripetal terms about an origin off the CG
        m = P.m
        tau[:3] -= m * (np.cross(om, v) + np.cross(om, np.cross(om, self.rg)))
        tau[3:] -= np.cross(om, self.I_o @ om) + m * np.cross(self.rg, np.cross(om, v))
        # M_A nu_r' = M_A nu' + M_A [omega x v_c - R^T c_dot; 0]; Froude-Krylov at the CB
        tau -= self.A @ np.concatenate([np.cross(om, vcb) - R.T @ c_dot, np.zeros(3)])
        tau[:3] += P.B / G * (R.T @ Dc)
        dnu = self.Minv @ tau
        dpos = R @ v
        w_, x_, y_, z_ = q
        p, qq, r = om
        dq = 0.5 * np.array([-x_ * p - y_ * qq - z_ * r, w_ * p + y_ * r - z_ * qq, w_ * qq + z_ * p - x_ * r, w_ * r + x_ * qq - y_ * p])
        cmd = np.clip(ctrl_at(t), -self.limits, self.limits)
        dact = (cmd - act) / self.taus
        return np.concatenate([dpos, dq, dnu, dact])

    def simulate(self, position, euler, nu, ctrl_at, t_end, rtol=1e-8, atol=1e-9, t_eval=None):
        """Integrate from a state (nu relative to the water); returns scipy's solution."""
        q = euler_to_quat(*euler)
        R = _rot(q)
        v = np.asarray(nu[:3], dtype=float) + R.T @ self.field.velocity(0.0, position)
        x0 = np.concatenate([position, q, v, nu[3:6], np.zeros(9)])
        return solve_ivp(lambda t, x: self.rhs(t, x, ctrl_at), (0.0, t_end), x0, rtol=rtol, atol=atol, t_eval=t_eval, method="RK45")


def reference_for(world) -> ReferenceVehicle:
    """The reference vehicle with the same parameters, current and actuator data as a World."""
    m = world.model
    names = world.params.actuator_names
    taus = [m.actuator(n).dynprm[0] for n in names]
    limits = [m.actuator(n).ctrlrange[1] for n in names]
    return ReferenceVehicle(world.params, world.field, world.thrust_mode, taus, limits)
