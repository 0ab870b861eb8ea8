"""The 6-DOF vehicle's parameters: remus100.toml's coefficients plus auv.xml's geometry.

`VehicleParams` is what the hydrodynamics (MuJoCo callback) and the reference ODE both
read. Hydrodynamic uncertainty (the Monte Carlo's 10%) is one scale factor per
coefficient group, `VehicleParams.scaled({"quadratic_damping": 1.1, ...})`.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..models import models_dir

G = 9.81
HULL_RADIUS = 0.095  # m, the cylinder of auv.xml (a test checks the two agree)
HULL_HALF_LENGTH = 0.665  # m, nose tip at +0.67, propeller hub at -0.66
THRUSTERS = ("prop", "lat_fore", "lat_aft", "vert_fore", "vert_aft")
FINS = ("fin_top", "fin_bottom", "fin_port", "fin_stbd")
GROUPS = {
    "added_mass": ("Xudot", "Yvdot", "Yrdot", "Zwdot", "Zqdot", "Kpdot", "Mwdot", "Mqdot", "Nvdot", "Nrdot"),
    "linear_damping": ("Xu", "Yv", "Zw", "Kp", "Mq", "Nr"),
    "quadratic_damping": ("Xuu", "Yvv", "Yrr", "Zww", "Zqq", "Kpp", "Mww", "Mqq", "Nvv", "Nrr"),
    "body_lift": ("Yuvl", "Zuwl", "Muwl", "Nuvl"),
    "fin_lift": ("Yuudr",),
}


class VehicleError(ValueError):
    """A bad vehicle table value; message `file: key: why`."""


@dataclass(frozen=True)
class Geometry:
    """Positions (n, 3) and unit axes (n, 3) of the thrusters and fins in the body frame."""

    thruster_pos: tuple
    thruster_axis: tuple
    fin_pos: tuple
    fin_axis: tuple


@dataclass(frozen=True)
class VehicleParams:
    """Mass properties, hydrodynamic coefficients (literature names) and actuator data."""

    rho: float
    m: float
    rg: tuple[float, float, float]
    I_cg: tuple[float, float, float]
    B_minus_W: float
    coef: dict = field(repr=False)  # every [added_mass] ... [fin_lift] coefficient by name
    fins: dict = field(repr=False)  # stall, max, tau, rate (radians)
    propeller: dict = field(repr=False)
    thrusters: dict = field(repr=False)
    geometry: Geometry | None = field(default=None, repr=False)

    @property
    def W(self) -> float:
        return self.m * G

    @property
    def B(self) -> float:
        return self.W + self.B_minus_W

    def added_mass_matrix(self) -> np.ndarray:
        """A = -[M_A derivatives] (6x6, positive definite), Fossen's M_A."""
        c = self.coef
        A = np.zeros((6, 6))
        for i, name in enumerate(("Xudot", "Yvdot", "Zwdot", "Kpdot", "Mqdot", "Nrdot")):
            A[i, i] = -c[name]
        A[1, 5], A[5, 1] = -c["Yrdot"], -c["Nvdot"]
        A[2, 4], A[4, 2] = -c["Zqdot"], -c["Mwdot"]
        return A

    def rigid_body_matrix(self) -> np.ndarray:
        """M_RB about the CB origin with the CG at rg (Fossen Eq. 3.44)."""
        m = self.m
        rx, ry, rz = self.rg
        S = np.array([[0, -rz, ry], [rz, 0, -rx], [-ry, rx, 0]])
        I_o = np.diag(self.I_cg) - m * S @ S
        return np.block([[m * np.eye(3), -m * S], [m * S, I_o]])

    def scaled(self, factors: dict[str, float]) -> "VehicleParams":
        """A copy with each named coefficient group multiplied by its factor."""
        coef = dict(self.coef)
        for group, k in factors.items():
            if group not in GROUPS:
                raise ValueError(f"unknown coefficient group {group!r} (have: {', '.join(GROUPS)})")
            for name in GROUPS[group]:
                coef[name] *= k
        return replace(self, coef=coef)

    def with_geometry(self, model) -> "VehicleParams":
        """Read the thruster and fin sites (position, z axis) from a compiled MjModel."""
        import mujoco

        def sites(names):
            pos, axis = [], []
            for name in names:
                i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
                if i < 0:
                    raise VehicleError(f"auv.xml: site {name}: missing")
                R = np.zeros(9)
                mujoco.mju_quat2Mat(R, model.site_quat[i])
                pos.append(tuple(float(v) for v in model.site_pos[i]))
                axis.append(tuple(float(v) for v in R.reshape(3, 3)[:, 2]))
            return tuple(pos), tuple(axis)

        tp, ta = sites(THRUSTERS)
        fp, fa = sites(FINS)
        return replace(self, geometry=Geometry(tp, ta, fp, fa))


_SECTIONS = ("mass", "added_mass", "linear_damping", "quadratic_damping", "body_lift", "fins", "propeller", "thrusters")


def load_vehicle(path: str | Path | None = None, linear_damping: bool | None = None) -> VehicleParams:
    """Read remus100.toml (or another table of the same keys) into VehicleParams.

    `linear_damping` overrides the table's [linear_damping].enabled switch.
    """
    path = Path(path) if path is not None else models_dir() / "remus100.toml"
    file = str(path)
    data = tomllib.loads(path.read_text())
    for sec in _SECTIONS:
        if sec not in data:
            raise VehicleError(f"{file}: {sec}: missing section")

    def num(sec, key):
        if key not in data[sec]:
            raise VehicleError(f"{file}: {sec}.{key}: missing")
        v = data[sec][key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise VehicleError(f"{file}: {sec}.{key}: must be a finite number, got {v!r}")
        return float(v)

    mass = data["mass"]
    for key in ("m", "Ixx", "Iyy", "Izz", "rho"):
        if not num("mass", key) > 0:
            raise VehicleError(f"{file}: mass.{key}: must be > 0, got {mass[key]}")
    coef = {}
    for group, names in GROUPS.items():
        sec = "fins" if group == "fin_lift" else group
        for name in names:
            coef[name] = num(sec, name)
    enabled = data["linear_damping"].get("enabled", True) if linear_damping is None else linear_damping
    if not enabled:
        for name in GROUPS["linear_damping"]:
            coef[name] = 0.0
    fins = {
        "stall": math.radians(num("fins", "stall_deg")),
        "max": math.radians(num("fins", "max_deg")),
        "tau": num("fins", "tau"),
        "rate": math.radians(num("fins", "rate_deg")),
    }
    thr = {k: num("thrusters", k) for k in data["thrusters"]}
    for k, v in thr.items():
        if not v > 0:
            raise VehicleError(f"{file}: thrusters.{k}: must be > 0, got {v}")
    return VehicleParams(
        rho=num("mass", "rho"),
        m=num("mass", "m"),
        rg=(num("mass", "xg"), num("mass", "yg"), num("mass", "zg")),
        I_cg=(num("mass", "Ixx"), num("mass", "Iyy"), num("mass", "Izz")),
        B_minus_W=num("mass", "B_minus_W"),
        coef=coef,
        fins=fins,
        propeller={"Tnn": num("propeller", "Tnn"), "Qnn": num("propeller", "Qnn")},
        thrusters=thr,
    )
