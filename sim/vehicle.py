"""A vehicle as data: its coefficient table (TOML) and its geometry (MJCF), read into
`VehicleParams` for the hydrodynamics (MuJoCo callback), the reference ODE, the
actuators and the controller's model.

A vehicle lives in models/vehicles/<name>/: `<name>.toml`, whose `[vehicle].mjcf` names
the MJCF beside it. The table names the thrusters (in groups of identical ones) and the
fins by their MJCF actuators; each acts at its actuator's site along the site's z axis.
Every value has one source: the table gives the mass properties, the coefficients and
the actuator data (sim/world.py writes the mass and the actuators' lags and ranges into
the compiled model), the MJCF gives the geometry (read by `with_geometry`: positions,
axes, and the hull's length and radius from its group-1 geoms) and the timestep. The
actuators' order is the MJCF's, thrusters first, then fins.

Hydrodynamic uncertainty (the Monte Carlo's 10%) is one scale factor per coefficient
group, `VehicleParams.scaled({"quadratic_damping": 1.1, ...})`.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..models import models_dir

G = 9.81
DEFAULT_VEHICLE = "remus100"
HULL_GROUP = 1  # MJCF geom group of the hull (appendages such as fins are in another)
GROUPS = {
    "added_mass": ("Xudot", "Yvdot", "Yrdot", "Zwdot", "Zqdot", "Kpdot", "Mwdot", "Mqdot", "Nvdot", "Nrdot"),
    "linear_damping": ("Xu", "Yv", "Zw", "Kp", "Mq", "Nr"),
    "quadratic_damping": ("Xuu", "Yvv", "Yrr", "Zww", "Zqq", "Kpp", "Mww", "Mqq", "Nvv", "Nrr"),
    "body_lift": ("Yuvl", "Zuwl", "Muwl", "Nuvl"),
    "fin_lift": ("Yuudr",),
}


class VehicleError(ValueError):
    """A bad vehicle table or model; message `file: key: why`."""


@dataclass(frozen=True)
class Thruster:
    """One thruster: force limit, first-order lag, slew limit, thrust and torque coefficients."""

    name: str  # its MJCF actuator (acting at a site)
    max: float  # N
    tau: float  # s
    rate: float  # N/s
    kT: float  # N s^2: thrust kT n|n|, n the shaft speed (rad/s)
    kQ: float = 0.0  # N m s^2: reaction torque kQ n|n| about the thruster's axis
    kTa: float = 0.0  # N s^2/m: thrust lost per advance speed, T = kT n|n| - kTa |n| u_a (0: none)


@dataclass(frozen=True)
class FinSet:
    """The fins (their MJCF actuators) and their servo data, radians."""

    names: tuple[str, ...]
    stall: float  # effective angle of attack where lift stops growing
    max: float  # servo travel
    tau: float  # s, servo time constant
    rate: float  # rad/s, servo slew limit


@dataclass(frozen=True)
class Geometry:
    """From the MJCF: positions (n, 3) and unit axes (n, 3) of the thrusters and fins in
    the body frame (in the order of `VehicleParams.thrusters` and `fins.names`), and the
    hull's radius and half length."""

    thruster_pos: tuple
    thruster_axis: tuple
    fin_pos: tuple
    fin_axis: tuple
    hull_radius: float
    hull_half_length: float


@dataclass(frozen=True)
class VehicleParams:
    """Mass properties, hydrodynamic coefficients (literature names) and actuator data."""

    name: str
    mjcf: Path
    rho: float
    m: float
    rg: tuple[float, float, float]
    I_cg: tuple[float, float, float]
    B_minus_W: float
    coef: dict = field(repr=False)  # every [added_mass] ... [fin_lift] coefficient by name
    fins: FinSet = field(repr=False)
    thrusters: tuple[Thruster, ...] = field(repr=False)
    source: Path | None = field(default=None, repr=False)  # the table read (its nominal values)
    geometry: Geometry | None = field(default=None, repr=False)
    nominal_coef: dict | None = field(default=None, repr=False)  # the table's coefficients, when these are scaled

    def nominal(self) -> VehicleParams:
        """These parameters with the table's own (unscaled) coefficients: what a controller
        designed for this vehicle knows of it."""
        return self if self.nominal_coef is None else replace(self, coef=dict(self.nominal_coef), nominal_coef=None)

    @property
    def W(self) -> float:
        return self.m * G

    @property
    def B(self) -> float:
        return self.W + self.B_minus_W

    @property
    def thruster_names(self) -> tuple[str, ...]:
        return tuple(t.name for t in self.thrusters)

    @property
    def actuator_names(self) -> tuple[str, ...]:
        """Every actuator in the MJCF's order: the thrusters, then the fins."""
        return self.thruster_names + self.fins.names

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

    def scaled(self, factors: dict[str, float]) -> VehicleParams:
        """A copy with each named coefficient group multiplied by its factor."""
        coef = dict(self.coef)
        for group, k in factors.items():
            if group not in GROUPS:
                raise ValueError(f"unknown coefficient group {group!r} (have: {', '.join(GROUPS)})")
            for name in GROUPS[group]:
                coef[name] *= k
        return replace(self, coef=coef, nominal_coef=self.coef if self.nominal_coef is None else self.nominal_coef)

    def with_geometry(self, model) -> VehicleParams:
        """The thrusters and fins in the compiled MjModel's actuator order, with their sites'
        positions and z axes, and the hull's dimensions from its geoms."""
        names = [model.actuator(i).name for i in range(model.nu)]
        ours = {t.name: t for t in self.thrusters}
        expected = set(ours) | set(self.fins.names)
        if set(names) != expected or len(names) != len(expected):
            raise VehicleError(f"{self.mjcf}: actuators: {', '.join(names)} do not match the table's thrusters and fins ({', '.join(sorted(expected))})")
        n = len(ours)
        if set(names[:n]) != set(ours):
            raise VehicleError(f"{self.mjcf}: actuators: the thrusters ({', '.join(ours)}) must precede the fins")
        pos, axis = _actuator_frames(model, self.mjcf)
        geometry = Geometry(
            thruster_pos=tuple(pos[:n]),
            thruster_axis=tuple(axis[:n]),
            fin_pos=tuple(pos[n:]),
            fin_axis=tuple(axis[n:]),
            **_hull_dimensions(model, self.mjcf),
        )
        return replace(
            self,
            thrusters=tuple(ours[name] for name in names[:n]),
            fins=replace(self.fins, names=tuple(names[n:])),
            geometry=geometry,
        )


def _actuator_frames(model, file) -> tuple[list, list]:
    """Position and z axis (body frame) of each actuator's site."""
    import mujoco

    pos, axis = [], []
    R = np.zeros(9)
    for i in range(model.nu):
        if model.actuator_trntype[i] != mujoco.mjtTrn.mjTRN_SITE:
            raise VehicleError(f"{file}: actuator {model.actuator(i).name}: must act at a site")
        s = model.actuator_trnid[i, 0]
        mujoco.mju_quat2Mat(R, model.site_quat[s])
        pos.append(tuple(float(v) for v in model.site_pos[s]))
        axis.append(tuple(_snap(float(v)) for v in R.reshape(3, 3)[:, 2]))
    return pos, axis


def _snap(c: float) -> float:
    """An axis component within 1e-12 of 0 or +-1 is that (the rounding of a site's Euler angles)."""
    for exact in (0.0, 1.0, -1.0):
        if abs(c - exact) < 1e-12:
            return exact
    return c


def geom_points(model, g: int) -> np.ndarray:
    """Points of geom g in its body's frame that bound it: a mesh's vertices, or the corners
    of a primitive's bounding box."""
    import mujoco

    if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
        m = model.geom_dataid[g]
        local = model.mesh_vert[model.mesh_vertadr[m] : model.mesh_vertadr[m] + model.mesh_vertnum[m]]
    else:
        c, h = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        local = c + h * np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)])
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.geom_quat[g])
    return local @ R.reshape(3, 3).T + model.geom_pos[g]


def _hull_dimensions(model, file) -> dict:
    """Radius (largest |y| or |z|) and half length (half the x extent) of the body "auv"'s
    group-1 geoms (`geom_points`)."""
    body = model.body("auv").id
    points = [geom_points(model, g) for g in range(model.ngeom) if model.geom_bodyid[g] == body and model.geom_group[g] == HULL_GROUP]
    if not points:
        raise VehicleError(f"{file}: body auv: no hull geoms (group {HULL_GROUP})")
    p = np.vstack(points)
    return {
        "hull_radius": float(np.max(np.abs(p[:, 1:]))),
        "hull_half_length": float(0.5 * (p[:, 0].max() - p[:, 0].min())),
    }


def vehicle_table(vehicle: str | Path) -> Path:
    """The coefficient table of a built-in vehicle (a name in models/vehicles/) or a path."""
    path = Path(vehicle)
    if path.suffix == ".toml":
        return path
    path = models_dir() / "vehicles" / str(vehicle) / f"{vehicle}.toml"
    if not path.is_file():
        raise VehicleError(f"{vehicle}: vehicle: no such built-in (have: {', '.join(builtin_vehicles())})")
    return path


def builtin_vehicles() -> list[str]:
    return sorted(p.parent.name for p in (models_dir() / "vehicles").glob("*/*.toml") if p.stem == p.parent.name)


_SECTIONS = ("vehicle", "mass", "added_mass", "linear_damping", "quadratic_damping", "body_lift", "fins", "thrusters")


class _Table:
    """Typed look-ups into one TOML table, errors as `file: key: why`."""

    def __init__(self, path: Path):
        self.file = str(path)
        try:
            self.data = tomllib.loads(path.read_text())
        except FileNotFoundError:
            raise VehicleError(f"{self.file}: vehicle: file not found") from None
        except tomllib.TOMLDecodeError as err:
            raise VehicleError(f"{self.file}: toml: {str(err).splitlines()[0]}") from None
        for sec in _SECTIONS:
            if not isinstance(self.data.get(sec), dict):
                raise VehicleError(f"{self.file}: {sec}: missing section")

    def num(self, sec: dict, key: str, where: str, default: float | None = None) -> float:
        if key not in sec:
            if default is not None:
                return default
            raise VehicleError(f"{self.file}: {where}.{key}: missing")
        v = sec[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise VehicleError(f"{self.file}: {where}.{key}: must be a finite number, got {v!r}")
        return float(v)

    def positive(self, sec: dict, key: str, where: str) -> float:
        v = self.num(sec, key, where)
        if not v > 0:
            raise VehicleError(f"{self.file}: {where}.{key}: must be > 0, got {v}")
        return v

    def names(self, sec: dict, where: str) -> tuple[str, ...]:
        v = sec.get("actuators")
        if not isinstance(v, list) or not v or not all(isinstance(s, str) for s in v):
            raise VehicleError(f"{self.file}: {where}.actuators: must be a non-empty list of MJCF actuator names")
        return tuple(v)


def _thrusters(tab: _Table) -> tuple[Thruster, ...]:
    out = []
    for group, sec in tab.data["thrusters"].items():
        where = f"thrusters.{group}"
        if not isinstance(sec, dict):
            raise VehicleError(f"{tab.file}: {where}: must be a table of identical thrusters")
        data = {k: tab.positive(sec, k, where) for k in ("max", "tau", "rate", "kT")}
        kQ = tab.num(sec, "kQ", where, default=0.0)
        out += [Thruster(name, kQ=kQ, kTa=_advance(tab, sec, where, data["kT"]), **data) for name in tab.names(sec, where)]
    if not out:
        raise VehicleError(f"{tab.file}: thrusters: no thruster groups")
    return tuple(out)


def _advance(tab: _Table, sec: dict, where: str, kT: float) -> float:
    """kTa of T = kT n|n| - kTa |n| u_a from a K_T(J) falling linearly to zero at J0, with
    J = 2 pi (1 - w) u_a / (|n| D) (n in rad/s, D the diameter, w the wake fraction):
    kTa = kT 2 pi (1 - w) / (J0 D). A group without J0 has no advance-speed loss."""
    if "J0" not in sec:
        return 0.0
    J0, D = tab.positive(sec, "J0", where), tab.positive(sec, "diameter", where)
    wake = tab.num(sec, "wake_fraction", where, default=0.0)
    if not 0.0 <= wake < 1.0:
        raise VehicleError(f"{tab.file}: {where}.wake_fraction: must lie in [0, 1), got {wake}")
    return kT * 2.0 * math.pi * (1.0 - wake) / (J0 * D)


def load_vehicle(vehicle: str | Path = DEFAULT_VEHICLE, linear_damping: bool | None = None) -> VehicleParams:
    """Read a vehicle's table (a built-in name, or a path to its TOML) into VehicleParams.

    `linear_damping` overrides the table's [linear_damping].enabled switch.
    """
    path = vehicle_table(vehicle)
    tab = _Table(path)
    data = tab.data
    mjcf = data["vehicle"].get("mjcf")
    if not isinstance(mjcf, str) or not (path.parent / mjcf).is_file():
        raise VehicleError(f"{tab.file}: vehicle.mjcf: must name an MJCF file beside the table, got {mjcf!r}")
    mass = data["mass"]
    for key in ("m", "Ixx", "Iyy", "Izz", "rho"):
        tab.positive(mass, key, "mass")
    coef = {}
    for group, names in GROUPS.items():
        sec = "fins" if group == "fin_lift" else group
        for name in names:
            coef[name] = tab.num(data[sec], name, sec)
    enabled = data["linear_damping"].get("enabled", True) if linear_damping is None else linear_damping
    if not enabled:
        for name in GROUPS["linear_damping"]:
            coef[name] = 0.0
    f = data["fins"]
    fins = FinSet(
        names=tab.names(f, "fins"),
        stall=math.radians(tab.positive(f, "stall_deg", "fins")),
        max=math.radians(tab.positive(f, "max_deg", "fins")),
        tau=tab.positive(f, "tau", "fins"),
        rate=math.radians(tab.positive(f, "rate_deg", "fins")),
    )
    return VehicleParams(
        name=path.stem,
        mjcf=path.parent / mjcf,
        rho=tab.num(mass, "rho", "mass"),
        m=tab.num(mass, "m", "mass"),
        rg=(tab.num(mass, "xg", "mass"), tab.num(mass, "yg", "mass"), tab.num(mass, "zg", "mass")),
        I_cg=(tab.num(mass, "Ixx", "mass"), tab.num(mass, "Iyy", "mass"), tab.num(mass, "Izz", "mass")),
        B_minus_W=tab.num(mass, "B_minus_W", "mass"),
        coef=coef,
        fins=fins,
        thrusters=_thrusters(tab),
        source=path,
    )
