"""Scenario TOML files (models/scenarios/ or a path) into a validated `Scenario`.

A scenario is a built-in name (a file in models/scenarios/) or a path. Every key is
checked against the schema below: unknown keys, missing fields, wrong types and
non-finite numbers raise `ScenarioError`, whose message is one line naming the file,
the key and why. Degrees appear only in keys ending in `_deg` (rates in deg/s).

Every input is bounded before any work (`RANGES`, with their reasons; docs/cli.md lists
them): the file (a regular UTF-8 file of at most 1 MiB), the arrival time (`T_MAX_S`,
which sets a run's memory), every number, the number of no-fly zones, and the start's
distance from the dock. Values that contradict each other (a start inside a no-fly zone,
initial controls past their limits, ...) are refused too.

One module (over 400 lines) because a scenario's schema, its ranges and every rule that
reads them are one contract with docs/scenarios.md and docs/cli.md: a key's checks are
read in one place (the current's table, a model of its own, is auvdock/current_table.py).
"""

from __future__ import annotations

import functools
import math
import re
import tomllib
from collections.abc import Collection, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .current_table import KEYS as CURRENT_KEYS
from .current_table import RANGES as CURRENT_RANGES
from .current_table import check_speed, current_spec, current_table
from .errors import ScenarioError
from .guidance.problem import Limits, Obstacle, Problem, ProblemError, ReducedModel
from .models import models_dir, table
from .sim.dock import DS_FILE, FUNNEL_KEYS, TOLERANCE, Dock, Funnel, FunnelError
from .sim.faults import Fault, FaultError, check_fault
from .sim.hazards import SHAPES, Hazard, make_hazard, size_keys
from .sim.hull import TRACKING_ALLOWANCE, cross_radius, planner_margin
from .sim.navigation import NavigationDrift
from .sim.noise import EstimatorNoise
from .sim.scenario import MonteCarloRanges, ReplanPolicy, Scenario
from .sim.sonar_model import SonarModel
from .sim.terminal import TerminalConfig
from .sim.usbl import USBL_ERRORS, UsblModel
from .sim.vehicle import DEFAULT_VEHICLE, builtin_vehicles, load_vehicle

REQUIRED = object()
_USBL = UsblModel()
_REPLAN = ReplanPolicy()
_MOVED = {"usbl.min_remaining_s": "replan.min_remaining_s", "usbl.replan_budget_s": "replan.cpu_deadline_s"}
_SONAR = SonarModel()
MAX_RAYS = 16_384  # a ping's rays: 1024 by default; mj_multiRay takes about 0.09 us a ray, per ping

MAX_FILE_BYTES = 1 << 20  # the built-in scenarios are under 2 kB; 100 no-fly zones are 6 kB
MAX_KEY_PARTS = 16
MAX_ITEMS = 10_000
"""The cheap scan before the TOML parser (`_prescan`): a key or table header has at most
MAX_KEY_PARTS dotted parts, and a file at most MAX_ITEMS keys, table headers and array
items. Python's tomllib is quadratic in a key's parts (a 60,000-part key of 120 kB took
53 s of CPU) and slow on hundreds of thousands of items; within these caps any file of
MAX_FILE_BYTES parses in well under a second. The built-in scenarios have keys of 1 part
(headers of 1) and under 60 items; 100 no-fly zones are about 500."""
MAX_OBSTACLES = 100
"""The online scenario has 6. Each zone adds N path constraints to LGLPS's NLP and a
penalty term to IDVD's; with 100 (measured, offline at 50 nodes) IDVD solves in about
1.5 s, LGLPS's set-up takes 1.5 s and a run 3 s of CPU."""

T_MAX_S = 3600.0
"""The longest arrival time. A run logs every control step (50 a second) at about 3 kB
of memory each and 0.66 kB of recording, and `plan`'s open-loop check integrates at
0.01 s. Measured: an hour (180 000 control steps) peaks at 0.66 GB and 24 s of CPU for
a run (0.14 GB at 120 s), 0.3 GB for a plan; its recording would be about 120 MB. The
paper's approaches last 120 s."""
RUN_BYTES_PER_S = 50 * 3_000  # a run's log memory per second of T (see T_MAX_S)

_HAZARD_SIZES = ("radius", "length", "width", "height", "thickness")
_POSITION = (-1e5, 1e5, "m", "100 km: beyond any USBL's range and an hour's approach")
_DAMPING = (-1e6, 0.0, "", "a drag coefficient opposes the motion (Eqs. 3-4)")
RANGES: dict[str, tuple] = {
    # name (obstacles[i].x as obstacles.x): (lo, hi, unit, reason); checked after the
    # specific checks (> 0, below the seabed, above the current), whose messages say more
    "T": (1.0, T_MAX_S, "s", "a run needs 50 control steps at least"),  # above: the memory it would need
    **{f"{end}.{k}": _POSITION for end in ("start", "dock", "obstacles") for k in ("x", "y", "z")},
    **{f"{end}.psi_deg": (-360.0, 360.0, "deg", "") for end in ("start", "dock")},
    **{f"{end}.u": (0.0, 10.0, "m/s", "4x the fastest vehicle of this class") for end in ("start", "dock")},
    "start.w": (-10.0, 10.0, "m/s", ""),
    "start.r_deg": (-360.0, 360.0, "deg/s", ""),
    **{f"current.{k}": (-10.0, 10.0, "m/s", "") for k in ("x", "y")},
    **{f"limits.{k}": (0.0, 1e4, "N", "") for k in ("Tu_max", "Tw_max", "Tr_max")},
    "limits.r_max_deg": (0.0, 360.0, "deg/s", ""),
    "limits.dT_max": (0.0, 1e4, "N/s", ""),
    "model.m": (1.0, 1e6, "kg", "no vehicle a docking station catches is lighter"),
    "model.Iz": (0.01, 1e6, "kg m^2", "a 1 kg hull 0.3 m long has about 0.01 kg m^2"),
    **{f"model.{k}": _DAMPING for k in ("Xu", "Xuu", "Zw", "Zww", "Nr", "Nrr")},
    "vehicle.tracking_allowance": (0.0, 10.0, "m", ""),
    "sonar.rate_hz": (0.0, 50.0, "Hz", "one ping per control tick at most"),
    "sonar.range": (0.0, 500.0, "m", "the longest-range imaging sonars reach a few hundred metres"),
    "sonar.range_sigma": (0.0, 10.0, "m", ""),
    **{f"sonar.{k}": (1.0, 1024.0, "", f"at most {MAX_RAYS} rays a ping") for k in ("beams_h", "beams_v")},
    "usbl.period_s": (1.0, T_MAX_S, "s", "each fix re-plans"),
    "usbl.sigma_coeff": (0.0, 1.0, "1/m^2", ""),
    "replan.slice_evaluations": (1, 100_000, "", "planner evaluations per control tick"),
    "replan.max_evaluations": (1, 1_000_000, "", "planner evaluations per re-plan"),
    "replan.cpu_deadline_s": (0.0, 60.0, "s", "CPU time a re-plan may take"),
    "usbl.range_sigma": (0.0, 1.0, "", "a share of the slant range"),
    "usbl.bearing_sigma_deg": (0.0, 90.0, "deg", ""),
    "usbl.jitter_s": (0.0, T_MAX_S, "s", ""),
    "usbl.sound_speed": (1.0, 1e5, "m/s", "about 1500 in sea water"),
    "usbl.processing_delay_s": (0.0, T_MAX_S, "s", ""),
    "usbl.max_range": (0.0, 1e5, "m", ""),
    "usbl.dropout": (0.0, 1.0, "", "a probability"),
    "usbl.outlier": (0.0, 1.0, "", "a probability"),
    "usbl.outlier_range": (0.0, 1e4, "m", ""),
    "usbl.outlier_bearing_deg": (0.0, 180.0, "deg", ""),
    "usbl.gate": (0.0, 1e6, "", "a chi-square value of 3 degrees of freedom"),
    "usbl.prior_sigma": (0.0, 1e4, "m", ""),
    "usbl.replan_shift": (0.0, 1e4, "m", ""),
    "usbl.replan_sharpen": (0.0, 1.0, "", "a share of the plan's sigma"),
    "usbl.retries": (0.0, 10.0, "", "re-interrogations per scheduled ping"),
    **{f"estimator.{k}": (0.0, 100.0, "m", "") for k in ("position", "depth", "position_bias")},
    "estimator.velocity": (0.0, 10.0, "m/s", ""),
    **{f"estimator.{k}": (0.0, 180.0, "deg", "") for k in ("attitude_deg", "heading_deg", "heading_bias_deg")},
    "estimator.rate_deg": (0.0, 360.0, "deg/s", ""),
    "estimator.correlation_time_s": (0.0, T_MAX_S, "s", ""),
    "obstacles.radius": (0.0, 1e4, "m", ""),
    "navigation.drift": (0.0, 10.0, "m/sqrt(m)", "0.05 is 0.5% of 100 m"),
    "navigation.dvl_max_altitude": (0.0, math.inf, "m", ""),
    **{f"dvl_outages.{k}": (0.0, T_MAX_S, "s", "") for k in ("start_s", "end_s")},
    "faults.thrust": (-1e4, 1e4, "N", ""),
    "faults.angle_deg": (-180.0, 180.0, "deg", ""),
    **{f"hazards.{k}": _POSITION for k in ("x", "y", "z")},
    **{f"hazards.{k}": (0.0, 1e3, "m", "a hazard larger than a kilometre is charted") for k in _HAZARD_SIZES},
    **{f"hazards.{k}": (-360.0, 360.0, "deg", "") for k in ("yaw_deg", "pitch_deg")},
    **{f"montecarlo.{k}": (0.0, 1e5, "m", "") for k in ("x", "y", "z")},
    "montecarlo.psi_deg": (0.0, 180.0, "deg", ""),
    "montecarlo.current_speed": (0.0, 10.0, "m/s", ""),
    "montecarlo.current_direction_deg": (0.0, 180.0, "deg", ""),
    **CURRENT_RANGES,
    **{f"funnel.{k}": (0.0, 100.0, "m", "") for k in FUNNEL_KEYS},
    "terminal.approach_speed": (0.0, 5.0, "m/s", "2x the fastest docking approach of this class"),
    "terminal.timeout_s": (0.0, T_MAX_S, "s", ""),
    "terminal.abort_m": (0.0, 100.0, "m", ""),
}


_NUM = float
_STATE = {"x": REQUIRED, "y": REQUIRED, "z": REQUIRED, "psi_deg": REQUIRED, "u": REQUIRED}
SCHEMA: dict[str, Any] = {
    "T": REQUIRED,
    "start": {**_STATE, "w": 0.0, "r_deg": 0.0, "Tu": None, "Tw": None, "Tr": None},
    "dock": dict(_STATE),
    "current": CURRENT_KEYS,  # auvdock/current_table.py reads the table (a model and its keys)
    "limits": {
        "Tu_max": 20.0,
        "Tw_max": 20.0,
        "Tr_max": 20.0,
        "r_max_deg": 15.0,
        "z_max": math.inf,
        "dT_max": 0.5,
    },
    "model": None,  # the defaults are models/reduced_model.toml (see _schema)
    # tracking_allowance: m the closed loop may stray from the plan; the no-fly-zone margin
    # is the vehicle's bounding sphere (sim/hull.py) plus this
    "vehicle": {"tracking_allowance": TRACKING_ALLOWANCE, "model": DEFAULT_VEHICLE},
    "seabed": {"depth": math.inf},
    # error: Eq. (68)'s one delta for all three coordinates ("scalar") or one per axis
    "usbl": {  # the defaults are sim/usbl.py's UsblModel's
        "period_s": _USBL.period,
        "sigma_coeff": _USBL.sigma_coeff,
        "error": _USBL.error,
        # the sensor (sim/usbl.py) and the DS filter (guidance/ds_filter.py); docs/scenarios.md
        "range_sigma": _USBL.range_sigma,
        "bearing_sigma_deg": math.degrees(_USBL.bearing_sigma),
        "jitter_s": _USBL.jitter,
        "latency": _USBL.latency,
        "sound_speed": _USBL.sound_speed,
        "processing_delay_s": _USBL.processing_delay,
        "max_range": _USBL.max_range,
        "dropout": _USBL.dropout,
        "outlier": _USBL.outlier,
        "outlier_range": _USBL.outlier_range,
        "outlier_bearing_deg": math.degrees(_USBL.outlier_bearing),
        "line_of_sight": _USBL.line_of_sight,
        "zones_opaque": _USBL.zones_opaque,
        "prior_sigma": _USBL.prior_sigma,
        "gate": _USBL.gate,
        "replan_shift": _USBL.replan_shift,
        "replan_sharpen": _USBL.replan_sharpen,
        "retries": _USBL.retries,
        "seek": _USBL.seek,
    },
    # how re-plans are made (sim/plan_manager.py): work per control tick and per re-plan in
    # planner evaluations (host-independent), no re-plan in the final min_remaining_s, and an
    # optional CPU-time deadline per re-plan (the outcome then depends on the host)
    "replan": {
        "slice_evaluations": _REPLAN.slice_evaluations,
        "max_evaluations": _REPLAN.max_evaluations,
        "min_remaining_s": _REPLAN.min_remaining,
        "cpu_deadline_s": None,
    },
    # the DVL's bottom lock and the dead reckoning without it (sim/navigation.py)
    "navigation": {"dvl_max_altitude": math.inf, "drift": NavigationDrift.drift},
    "dvl_outages": [{"start_s": REQUIRED, "end_s": REQUIRED}],
    # the forward-looking sonar (sim/sonar.py); the table's presence fits one
    "sonar": {
        "rate_hz": _SONAR.rate,
        "range": _SONAR.range,
        "hfov_deg": math.degrees(_SONAR.hfov),
        "vfov_deg": math.degrees(_SONAR.vfov),
        "beams_h": float(_SONAR.beams_h),
        "beams_v": float(_SONAR.beams_v),
        "range_sigma": _SONAR.range_sigma,
        "p_detect": _SONAR.p_detect,
    },
    # one-sigma estimator noise and biases; absent keys keep sim/estimator.py's defaults
    "estimator": {
        k: None
        for k in (
            "position",
            "depth",
            "attitude_deg",
            "heading_deg",
            "velocity",
            "rate_deg",
            "position_bias",
            "heading_bias_deg",
            "correlation_time_s",
        )
    },
    "obstacles": [{"x": REQUIRED, "y": REQUIRED, "z": REQUIRED, "radius": REQUIRED}],
    # actuator faults (sim/faults.py): kind "dead" (a thruster) or "stuck" (at thrust N, or a fin at angle_deg)
    "faults": [{"actuator": "", "kind": "", "t_s": REQUIRED, "thrust": None, "angle_deg": None}],
    # uncharted hazards (sim/hazards.py): shape one of SHAPES, the size keys of its shape
    "hazards": [{"shape": "", "x": REQUIRED, "y": REQUIRED, "z": REQUIRED, **dict.fromkeys(_HAZARD_SIZES), "yaw_deg": 0.0, "pitch_deg": None}],
    # `auvdock montecarlo`: half-widths of the uniform draws about the nominal start or dock
    # pose (the paper's Sec. 5.2: +-5 m, +-5 m, +-2 m, +-20 deg)
    "montecarlo": MonteCarloRanges().as_dict(),
    # the dock's dimensions and the terminal phase after T: absent keys keep
    # models/docking_station.toml's (sim/dock.py, sim/terminal.py)
    "funnel": dict.fromkeys(FUNNEL_KEYS),
    "terminal": {"approach_speed": None, "timeout_s": None, "abort_m": None},
}


def builtin_scenarios() -> list[str]:
    return sorted(p.stem for p in (models_dir() / "scenarios").glob("*.toml"))


def _short(value, limit: int = 60) -> str:
    """repr(value), cut to `limit` characters: a message stays one readable line."""
    text = repr(value) if not isinstance(value, str) else value
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _exact(value: float) -> str:
    """`value` short (`:g`) when that reads back as the same number, else in full (a
    message comparing 30.000001 with 30 must not print both as 30)."""
    short = f"{value:g}"
    return short if float(short) == value else repr(value)


def _number(file: str, key: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(file, key, f"must be a number, got {type(value).__name__} {_short(value)}")
    try:
        value = float(value)
    except OverflowError:
        raise ScenarioError(file, key, f"is out of range (an integer of {len(str(value))} digits)") from None
    if math.isnan(value):
        raise ScenarioError(file, key, "is NaN")
    return value


def _table(file: str, prefix: str, spec: dict, data) -> dict:
    if not isinstance(data, dict):
        raise ScenarioError(file, prefix, f"must be a table, got {type(data).__name__}")
    for key in data:
        if key not in spec:
            raise ScenarioError(file, f"{prefix}.{_short(key)}", f"unknown key (allowed: {', '.join(spec)})")
    out = {}
    for key, default in spec.items():
        name = f"{prefix}.{key}"
        if key not in data:
            if default is REQUIRED:
                raise ScenarioError(file, name, "missing")
            out[key] = default
        elif isinstance(default, bool):
            if not isinstance(data[key], bool):
                raise ScenarioError(file, name, f"must be true or false, got {type(data[key]).__name__} {_short(data[key])}")
            out[key] = data[key]
        elif isinstance(default, str):
            if not isinstance(data[key], str):
                raise ScenarioError(file, name, f"must be a string, got {type(data[key]).__name__} {_short(data[key])}")
            out[key] = data[key]
        else:
            out[key] = _number(file, name, data[key])
            if not math.isfinite(out[key]) and not (key in ("z_max", "depth", "dvl_max_altitude") and out[key] == math.inf):
                raise ScenarioError(file, name, f"must be finite, got {out[key]}")
    return out


def _schema() -> dict:
    """SCHEMA with the reduced model's defaults read from models/reduced_model.toml."""
    file = str(models_dir() / "reduced_model.toml")
    defaults = table("reduced_model.toml")
    names = list(ReducedModel.__dataclass_fields__)
    if sorted(defaults) != sorted(names):
        raise ScenarioError(file, "model", f"needs exactly the keys {', '.join(names)}")
    return {**SCHEMA, "model": {name: _number(file, name, defaults[name]) for name in names}}


def _validate(file: str, data: dict) -> dict:
    schema = _schema()
    for key in data:
        if key not in schema:
            raise ScenarioError(file, _short(key), f"unknown key (allowed: {', '.join(schema)})")
    out: dict[str, Any] = {}
    for key, spec in schema.items():
        if spec is REQUIRED:
            if key not in data:
                raise ScenarioError(file, key, "missing")
            out[key] = _number(file, key, data[key])
        elif isinstance(spec, list):
            items = data.get(key, [])
            if not isinstance(items, list):
                raise ScenarioError(file, key, f"must be an array of tables ([[{key}]])")
            if len(items) > MAX_OBSTACLES:
                what = "no-fly zones" if key == "obstacles" else key
                raise ScenarioError(file, key, f"at most {MAX_OBSTACLES} {what}, got {len(items)}")
            out[key] = [_table(file, f"{key}[{i}]", spec[0], item) for i, item in enumerate(items)]
        elif key == "current":
            out[key] = current_table(file, data.get(key, {}))
        else:
            out[key] = _table(file, key, spec, data.get(key, {}))
    return out


def _problem(d: dict, current: tuple[float, float]) -> Problem:
    """The TPBVP of the validated tables, posed with `current` (the current's nominal value
    at the start; the paper's Sec. 2.2 asks a constant current's components to stay below
    the start and arrival surge speeds)."""
    s, k = d["start"], d["dock"]
    # the paper's condition on its constant current; a varying one is posed with what the
    # guidance sees of it, and only its top speed is bounded (auvdock/current_table.py)
    c = max(abs(d["current"]["x"]), abs(d["current"]["y"])) if d["current"]["model"] == "constant" else 0.0
    for key, u in (("x0.u", s["u"]), ("xf.u", k["u"])):
        if u <= c:
            why = f"must exceed |current.x| and |current.y| ({c:g} m/s, Sec. 2.2)" if c > 0 else "must be > 0 (the vehicle moves forward)"
            raise ProblemError(key, f"surge speed u = {u:g} m/s {why}")
    rad = math.radians
    controls = (s["Tu"], s["Tw"], s["Tr"])
    if any(c is None for c in controls) and any(c is not None for c in controls):
        raise ProblemError("start.Tu", "give all three initial controls Tu, Tw, Tr or none")
    lim = d["limits"]
    for name in ("Tu_max", "Tw_max", "Tr_max", "r_max_deg", "z_max", "dT_max"):
        if not lim[name] > 0:
            raise ProblemError(f"limits.{name}", f"must be > 0, got {lim[name]}")
    model = d["model"]
    for name in ("m", "Iz"):
        if not model[name] > 0:
            raise ProblemError(f"model.{name}", f"must be > 0, got {model[name]}")
    allowance = d["vehicle"]["tracking_allowance"]
    if not allowance >= 0:
        raise ProblemError("vehicle.tracking_allowance", f"must be >= 0, got {allowance}")
    _check_surge(ReducedModel(**model), lim["Tu_max"], k["u"])
    return Problem(
        x0=(s["x"], s["y"], s["z"], rad(s["psi_deg"]), s["u"], s["w"], rad(s["r_deg"])),
        xf=(k["x"], k["y"], k["z"], rad(k["psi_deg"]), k["u"], 0.0, 0.0),
        T=d["T"],
        current=current,
        model=ReducedModel(**model),
        limits=Limits(
            Tu_max=lim["Tu_max"],
            Tw_max=lim["Tw_max"],
            Tr_max=lim["Tr_max"],
            r_max=rad(lim["r_max_deg"]),
            z_max=lim["z_max"] if math.isfinite(lim["z_max"]) else d["seabed"]["depth"],
            dT_max=lim["dT_max"],
        ),
        obstacles=tuple(Obstacle((o["x"], o["y"], o["z"]), o["radius"]) for o in d["obstacles"]),
        T0=None if controls[0] is None else controls,
        vehicle_radius=planner_margin(d["vehicle"]["model"], allowance),
    )


def _check_surge(model: ReducedModel, Tu_max: float, u: float) -> None:
    """Before the problem is posed (its top speed through the water, Eq. 3 at full thrust,
    would otherwise be blamed on the current): the surge has drag (Xu, Xuu not both 0: else
    no speed is steady and the top speed is unbounded), and limits.Tu_max is at least the
    surge drag at the dock's speed u_f (Eq. 3 with u' = 0; the drag grows with u, so this is
    a top speed of at least u_f): with less, the surge equation only decelerates at u_f, so
    the vehicle could not hold the speed it arrives at (nor reach it from below). The
    paper's model at 0.4 m/s: 5.66 N of its 20 N."""
    if model.Xu == 0 and model.Xuu == 0:
        raise ProblemError("model.Xuu", "and model.Xu are both 0: the surge has no drag (Eq. 3), so no speed is steady at full thrust")
    drag = -model.drag(u, 0.0, 0.0)[0]
    if Tu_max < drag:
        why = f"{Tu_max:g} N is below the surge drag at dock.u = {u:g} m/s ({drag:.3g} N, Eq. 3): the vehicle could not hold its arrival speed"
        raise ProblemError("limits.Tu_max", why)


_KEY_NAMES = {"x0": "start", "xf": "dock"}


def _check_montecarlo(file: str, data: dict, given: bool) -> None:
    """[montecarlo] half-widths: >= 0, headings within a half turn, and, when the file gives
    the table, a depth range that keeps every drawn start and dock above the seabed (the
    defaults are never refused: each draw is checked when a campaign makes it)."""
    mc = data["montecarlo"]
    for key, value in mc.items():
        if value < 0:
            raise ScenarioError(file, f"montecarlo.{key}", f"must be >= 0, got {value}")
    if mc["psi_deg"] > 180.0:
        raise ScenarioError(file, "montecarlo.psi_deg", f"must be <= 180, got {mc['psi_deg']}")
    for end in ("start", "dock") if given else ():
        if not data[end]["z"] + mc["z"] < data["seabed"]["depth"]:
            deepest = f"{end} z = {data[end]['z']} m + {mc['z']} m"
            raise ScenarioError(file, "montecarlo.z", f"draws reach the seabed: {deepest} >= seabed.depth = {data['seabed']['depth']} m")


_STRING_OR_COMMENT = re.compile(r'''"""[\s\S]*?(?:"""|\Z)|\'\'\'[\s\S]*?(?:\'\'\'|\Z)|"(?:[^"\\\n]|\\.)*"?|'[^'\n]*'?|#[^\n]*''')
_NUMBER = re.compile(r"(?<![\w.])[+-]?\d[\d_]*\.\d[\d_]*(?:[eE][+-]?\d[\d_]*)?(?![\w.])")
_HEADER = re.compile(r"^[ \t]*\[", re.M)


def _prescan(file: str, text: str) -> None:
    """Refuse, in time linear in the text, what would make the TOML parser slow: a key or
    header of more than MAX_KEY_PARTS parts, more than MAX_ITEMS keys, headers and array
    items. Strings and comments are blanked first (each match ends at its closing quote,
    the end of its line or of the text: no backtracking), then decimal numbers; every dot
    left separates the parts of a key (a key lies on one line), every `=` is a key, every
    `,` an item, every line opening with `[` a header. It over-counts at worst (a string
    it closes earlier than TOML would), so a file it passes parses within the caps."""
    bare = _NUMBER.sub("0", _STRING_OR_COMMENT.sub('""', text))
    dots = max(line.count(".") for line in bare.split("\n"))
    if dots >= MAX_KEY_PARTS:
        raise ScenarioError(file, "toml", f"a key or table header with more than {MAX_KEY_PARTS} dotted parts ({dots} dots on one line)")
    items = bare.count("=") + bare.count(",") + len(_HEADER.findall(bare))
    if items > MAX_ITEMS:
        raise ScenarioError(file, "toml", f"{items} keys, tables and array items (at most {MAX_ITEMS}): not a scenario file")


def _read(file: str, path: Path) -> str:
    """The text of a regular UTF-8 file of at most MAX_FILE_BYTES."""
    try:
        if path.is_dir():
            raise ScenarioError(file, "scenario", "is a folder, not a scenario file")
        if path.exists() and not path.is_file():
            raise ScenarioError(file, "scenario", "is not a regular file")
        with path.open("rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise ScenarioError(file, "scenario", "file not found") from None
    except OSError as err:
        raise ScenarioError(file, "scenario", f"cannot read it: {err.strerror or err}") from None
    if len(data) > MAX_FILE_BYTES:
        raise ScenarioError(file, "scenario", f"larger than {MAX_FILE_BYTES >> 20} MiB: not a scenario file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ScenarioError(file, "scenario", f"not UTF-8 text (byte {err.start}): a binary file?") from None


def _parse(file: str, text: str) -> dict:
    if text.startswith("\ufeff"):  # Windows editors write one; TOML's reader takes none
        raise ScenarioError(file, "toml", "the file starts with a byte-order mark (BOM): save it as UTF-8 without BOM")
    _prescan(file, text)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(file, "toml", str(err).splitlines()[0]) from None
    except ValueError as err:  # tomllib's int() of more than 4300 digits
        raise ScenarioError(file, "toml", f"a value the parser cannot convert ({_short(str(err), 80)})") from None
    except RecursionError:
        raise ScenarioError(file, "toml", "nested too deeply") from None


def _numbers(data: dict):
    """(name, range key, value) of every number in the validated tables."""
    for key, value in data.items():
        if isinstance(value, float):
            yield key, key, value
        elif isinstance(value, dict):
            for k, v in value.items():
                yield f"{key}.{k}", f"{key}.{k}", v
        elif isinstance(value, list):
            for i, item in enumerate(value):
                for k, v in item.items():
                    yield f"{key}[{i}].{k}", f"{key}.{k}", v


OPEN_BELOW = frozenset(
    {
        *(f"limits.{k}" for k in ("Tu_max", "Tw_max", "Tr_max", "r_max_deg", "dT_max")),
        "start.u",  # the surge speeds: above each current component's magnitude (Sec. 2.2)
        "dock.u",
        *(f"sonar.{k}" for k in ("rate_hz", "range")),
        *(f"usbl.{k}" for k in ("sigma_coeff", "max_range", "gate", "prior_sigma", "replan_sharpen")),
        "replan.cpu_deadline_s",
        "obstacles.radius",
        *(f"hazards.{k}" for k in _HAZARD_SIZES),
        *(f"current.{k}" for k in ("time_constant_s", "period_s", "exponent", "roughness")),
        *(f"funnel.{k}" for k in FUNNEL_KEYS),
        *(f"terminal.{k}" for k in ("approach_speed", "timeout_s", "abort_m")),
    }
)
"""The RANGES keys whose lower bound is itself refused (a length, a rate, a limit must be
> 0): their range is (lo, hi]. The specific checks (`must be > 0`) come first; this keeps
the range's message and docs/cli.md true at the bound (tests/app/test_docs.py)."""


def _bound(v: float) -> str:
    return f"{v:g}".replace("e+0", "e").replace("e+", "e")


def range_text(key: str) -> str:
    """A key's range as the loader's message and the docs write it: `[1, 3600] s`, `(0, 1e4] N`."""
    lo, hi, unit, _ = RANGES[key]
    return f"{'(' if key in OPEN_BELOW else '['}{_bound(lo)}, {_bound(hi)}]{' ' + unit if unit else ''}"


def _check_ranges(file: str, data: dict) -> None:
    for name, key, value in _numbers(data):
        if value is None or key not in RANGES:
            continue
        lo, hi, _, reason = RANGES[key]
        if (lo < value if key in OPEN_BELOW else lo <= value) and value <= hi:
            continue
        why = f"must lie in {range_text(key)}, got {value:g}"
        if key == "T" and value > hi:
            why += f" (a run logs about {RUN_BYTES_PER_S / 1e3:g} kB a second: T = {value:g} s would need {value * RUN_BYTES_PER_S / 1e9:.3g} GB)"
        elif reason:
            why += f" ({reason})"
        raise ScenarioError(file, name, why)


MIN_TIME_CONSTANT_S = 0.02
"""A guidance model's linear time constants (m/|Xu|, m/|Zw|, Iz/|Nr|) are at least one
control period of the 50 Hz loop: a faster vehicle is not one a plan at this rate can
describe, and `plan`'s open-loop check (RK4 at 0.01 s) would diverge. The paper's model:
2.3 s, 0.46 s, 0.50 s."""


def _check_time_constants(file: str, model: ReducedModel) -> None:
    for inertia, name in (("m", "Xu"), ("m", "Zw"), ("Iz", "Nr")):
        drag = getattr(model, name)
        if drag < 0 and getattr(model, inertia) / -drag < MIN_TIME_CONSTANT_S:
            tau = getattr(model, inertia) / -drag
            why = f"{inertia}/|{name}| = {tau:.3g} s, shorter than one control period ({MIN_TIME_CONSTANT_S:g} s): not a vehicle's guidance model"
            raise ScenarioError(file, f"model.{name}", why)


def _check_consistency(file: str, problem: Problem) -> None:
    """Values that are each in range but contradict each other."""
    _check_time_constants(file, problem.model)
    gap = math.dist(problem.x0[:3], problem.xf[:3])
    if gap <= TOLERANCE.position_m:
        raise ScenarioError(file, "dock", f"lies {gap:.3g} m from the start, within Eq. (67)'s {TOLERANCE.position_m:g} m: nothing to plan")
    if problem.T0 is not None:
        for name, value, limit in zip(("Tu", "Tw", "Tr"), problem.T0, problem.limits.T_max, strict=True):
            if abs(value) > limit:
                raise ScenarioError(file, f"start.{name}", f"|{value:g}| N exceeds limits.{name}_max = {limit:g} N")


def _sonar(file: str, raw: dict, data: dict) -> SonarModel | None:
    """[sonar], when the file gives it: a field of view in (0, 360] deg horizontally and
    (0, 180] vertically, whole beam counts, a detection probability in (0, 1]."""
    if "sonar" not in raw:
        return None
    s = data["sonar"]
    for key, top in (("hfov_deg", 360.0), ("vfov_deg", 180.0)):
        if not 0 < s[key] <= top:
            raise ScenarioError(file, f"sonar.{key}", f"must lie in (0, {top:g}] deg, got {s[key]:g}")
    for key in ("rate_hz", "range"):
        if not s[key] > 0:
            raise ScenarioError(file, f"sonar.{key}", f"must be > 0, got {s[key]:g}")
    if not 0 < s["p_detect"] <= 1:
        raise ScenarioError(file, "sonar.p_detect", f"must lie in (0, 1], got {s['p_detect']:g}")
    for key in ("beams_h", "beams_v"):
        if s[key] != int(s[key]) or s[key] < 1:
            raise ScenarioError(file, f"sonar.{key}", f"must be a whole number >= 1, got {s[key]:g}")
    _check_ranges(file, {"sonar": {k: s[k] for k in ("beams_h", "beams_v")}})  # each count's own range before their product
    if s["beams_h"] * s["beams_v"] > MAX_RAYS:
        raise ScenarioError(file, "sonar.beams_v", f"beams_h x beams_v = {s['beams_h'] * s['beams_v']:g} rays, more than {MAX_RAYS}")
    rad = math.radians
    return SonarModel(s["rate_hz"], s["range"], rad(s["hfov_deg"]), rad(s["vfov_deg"]), int(s["beams_h"]), int(s["beams_v"]), s["range_sigma"], s["p_detect"])


def _hazard(file: str, name: str, h: dict) -> Hazard:
    """One [[hazards]] table: a known shape, exactly its size keys (each > 0)."""
    shape = h["shape"]
    if shape not in SHAPES:
        got = "missing" if shape == "" else f"got {_short(shape)!r}"
        raise ScenarioError(file, f"{name}.shape", f"must be one of {', '.join(SHAPES)}: {got}")
    keys = size_keys(shape)
    for key in _HAZARD_SIZES:
        value = h[key]
        if key in keys and value is None and not (shape == "sheet" and key == "thickness"):
            raise ScenarioError(file, f"{name}.{key}", f"missing (a {shape} takes {', '.join(keys)})")
        if key not in keys and value is not None:
            raise ScenarioError(file, f"{name}.{key}", f"a {shape} has no {key} (it takes {', '.join(keys)})")
        if value is not None and not value > 0:
            raise ScenarioError(file, f"{name}.{key}", f"must be > 0, got {value:g}")
    if h["pitch_deg"] is not None and shape != "capsule":
        raise ScenarioError(file, f"{name}.pitch_deg", f"only a capsule takes a pitch (a {shape} is level)")
    sizes = {k: h[k] for k in keys if h[k] is not None}
    return make_hazard(shape, (h["x"], h["y"], h["z"]), sizes, math.radians(h["yaw_deg"]), math.radians(h["pitch_deg"] or 0.0))


def _hazards(file: str, data: dict, problem: Problem, dock: Dock) -> tuple[Hazard, ...]:
    """The [[hazards]], each centred in the water (0 <= z <= seabed.depth), none overlapping
    the start or the docking station: each keeps the planner's margin (the vehicle's
    bounding sphere and tracking allowance) from the start's CG, and from the funnel's
    bounding capsule (mouth radius, mouth to tube end)."""
    margin = problem.vehicle_radius
    funnel = dock.to_world(np.outer(np.linspace(0.0, dock.funnel.length, 41), [1.0, 0.0, 0.0]))
    out = []
    seabed = data["seabed"]["depth"]
    for i, h in enumerate(data["hazards"]):
        if h["z"] < 0:
            raise ScenarioError(file, f"hazards[{i}].z", f"its centre is above the surface (z = {_exact(h['z'])} m; z is the depth, down)")
        if h["z"] > seabed:
            raise ScenarioError(file, f"hazards[{i}].z", f"its centre is below the seabed (z = {_exact(h['z'])} m, seabed.depth = {_exact(seabed)} m)")
        hazard = _hazard(file, f"hazards[{i}]", h)
        gap = float(hazard.distance(problem.x0[:3])[0])
        if gap < margin:
            raise ScenarioError(
                file, f"hazards[{i}]", f"overlaps the start: its surface is {gap:.3g} m from the CG, inside the vehicle's margin {margin:.3g} m"
            )
        gap = float(hazard.distance(funnel).min()) - dock.funnel.mouth_radius
        if gap < margin:
            raise ScenarioError(file, f"hazards[{i}]", f"overlaps the docking station: {gap:.3g} m from the funnel, within the vehicle's margin {margin:.3g} m")
        out.append(hazard)
    return tuple(out)


def _listens(u: dict) -> bool:
    return u["latency"] or u["retries"] > 0 or u["seek"]


_LISTEN = "latency = true, or retries > 0 or seek = true (the listen window)"


USBL_ONLY_WITH = {  # key: (whether the [usbl] table reads it, what it needs, the [usbl] keys that decides on)
    "range_sigma": (lambda u: u["error"] == "range_bearing", 'error = "range_bearing"', ("error",)),
    "bearing_sigma_deg": (lambda u: u["error"] == "range_bearing", 'error = "range_bearing"', ("error",)),
    "sigma_coeff": (
        lambda u: u["error"] != "range_bearing",
        'error = "scalar" or "per_axis" (range_bearing draws range_sigma and bearing_sigma_deg)',
        ("error",),
    ),
    "zones_opaque": (lambda u: u["line_of_sight"], "line_of_sight = true", ("line_of_sight",)),
    "outlier_range": (lambda u: u["outlier"] > 0, "outlier > 0 (the share of fixes that are outliers)", ("outlier",)),
    "outlier_bearing_deg": (lambda u: u["outlier"] > 0, "outlier > 0 (the share of fixes that are outliers)", ("outlier",)),
    # without latency they only size the listen window (sim/usbl.py), which only retries and seek use
    "sound_speed": (_listens, _LISTEN, ("latency", "retries", "seek")),
    "processing_delay_s": (_listens, _LISTEN, ("latency", "retries", "seek")),
}
DRIFT_READ_WITH = ("navigation.dvl_max_altitude", "seabed.depth")  # and [[dvl_outages]]


def _check_keys_read(file: str, raw: dict, data: dict, varied: Collection[str] = ()) -> None:
    """A key given where nothing reads it is refused, not ignored: one that only means
    something with another key set (USBL_ONLY_WITH; a dead thruster's thrust; a sphere's
    heading; the dead-reckoning drift of a DVL that never loses bottom lock). An upright
    capsule's yaw_deg is read (it turns the capsule about its own vertical axis, which
    moves no point of its surface; `--set hazards` draws one for every capsule). Not
    refused here: a key whose condition reads a key of `varied` (`load_scenario`'s)."""
    given: dict = raw.get("usbl") or {}  # the tables are validated: a table or absent
    for key, (read, needs, on) in USBL_ONLY_WITH.items():
        if key in given and not read(data["usbl"]) and not any(f"usbl.{k}" in varied for k in on):
            raise ScenarioError(file, f"usbl.{key}", f"is read only with {needs}; this file's USBL would ignore it: remove it")
    for i, (f, h) in enumerate(zip(raw.get("faults", []), data["faults"], strict=False)):
        if "thrust" in f and h["kind"] == "dead":
            raise ScenarioError(file, f"faults[{i}].thrust", 'a dead thruster gives no thrust: thrust is read only with kind = "stuck"')
    for i, (h, v) in enumerate(zip(raw.get("hazards", []), data["hazards"], strict=False)):
        if "yaw_deg" in h and v["shape"] == "sphere":
            raise ScenarioError(file, f"hazards[{i}].yaw_deg", "a sphere has no heading: yaw_deg is read only for a box, a capsule or a sheet")
    nav: dict = raw.get("navigation") or {}
    # the altitude is seabed.depth - z, at most seabed.depth in the water (z >= 0)
    loses_lock = data["navigation"]["dvl_max_altitude"] < data["seabed"]["depth"] or data["dvl_outages"] or any(k in varied for k in DRIFT_READ_WITH)
    if "drift" in nav and not loses_lock:
        why = "is read only when the DVL loses bottom lock (navigation.dvl_max_altitude below seabed.depth, or [[dvl_outages]]); here it never does: remove it"
        raise ScenarioError(file, "navigation.drift", why)


def _usbl_model(file: str, u: dict, T: float) -> UsblModel:
    """The [usbl] table (its numbers range-checked after) into the sensor's model."""
    for key in ("period_s", "sigma_coeff"):
        if not u[key] > 0:
            raise ScenarioError(file, f"usbl.{key}", f"must be > 0, got {u[key]}")
    if u["error"] not in USBL_ERRORS:
        raise ScenarioError(file, "usbl.error", f"must be one of {', '.join(USBL_ERRORS)}, got {u['error']!r}")
    for key in ("sound_speed", "max_range", "gate", "replan_sharpen", "prior_sigma"):
        if not u[key] > 0:
            raise ScenarioError(file, f"usbl.{key}", f"must be > 0, got {u[key]}")
    if isinstance(u["retries"], bool) or not isinstance(u["retries"], (int, float)) or not float(u["retries"]).is_integer():
        raise ScenarioError(file, "usbl.retries", f"must be a whole number of re-interrogations, got {u['retries']!r}")
    if not u["jitter_s"] < u["period_s"] / 2:
        raise ScenarioError(file, "usbl.jitter_s", f"must be below half of usbl.period_s ({u['period_s'] / 2:g} s): pings would swap, got {u['jitter_s']}")
    rad = math.radians
    return UsblModel(
        u["period_s"], u["sigma_coeff"], u["error"],
        range_sigma=u["range_sigma"], bearing_sigma=rad(u["bearing_sigma_deg"]), jitter=u["jitter_s"], latency=u["latency"],
        sound_speed=u["sound_speed"], processing_delay=u["processing_delay_s"], max_range=u["max_range"], dropout=u["dropout"],
        outlier=u["outlier"], outlier_range=u["outlier_range"], outlier_bearing=rad(u["outlier_bearing_deg"]),
        line_of_sight=u["line_of_sight"], zones_opaque=u["zones_opaque"],
        prior_sigma=u["prior_sigma"], gate=u["gate"], replan_shift=u["replan_shift"], replan_sharpen=u["replan_sharpen"],
        retries=int(u["retries"]), seek=u["seek"],
    )  # fmt: skip


def _navigation(file: str, data: dict, T: float) -> NavigationDrift:
    """[navigation] and [[dvl_outages]]: each outage inside [0, T], its start before its end."""
    outages = []
    for i, o in enumerate(data["dvl_outages"]):
        if not 0.0 <= o["start_s"] < o["end_s"] <= T:
            raise ScenarioError(file, f"dvl_outages[{i}]", f"must have 0 <= start_s < end_s <= T = {T:g} s, got {o['start_s']:g} and {o['end_s']:g}")
        outages.append((o["start_s"], o["end_s"]))
    nav = data["navigation"]
    return NavigationDrift(nav["dvl_max_altitude"], nav["drift"], tuple(outages))


def _faults(file: str, data: dict, vehicle: str, T: float) -> tuple[Fault, ...]:
    """The [[faults]]: each names an actuator the vehicle has, a kind that fits it and a time in [0, T]."""
    if not data["faults"]:
        return ()  # no vehicle table to read (a campaign validates thousands of scenarios)
    params = load_vehicle(vehicle)
    thrusters = {t.name: t.max for t in params.thrusters}
    out = []
    for i, f in enumerate(data["faults"]):
        name = f"faults[{i}]"
        for key in ("actuator", "kind"):
            if f[key] == "":
                raise ScenarioError(file, f"{name}.{key}", "missing")
        fin = f["actuator"] in params.fins.names
        wrong, right = ("thrust", "angle_deg") if fin else ("angle_deg", "thrust")
        if f[wrong] is not None:
            raise ScenarioError(file, f"{name}.{wrong}", f"{f['actuator']} is {'a fin' if fin else 'a thruster'}: give {right}")
        if f["kind"] == "stuck" and f[right] is None:
            raise ScenarioError(file, f"{name}.{right}", "missing (a stuck actuator is held at it)")
        value = math.radians(f["angle_deg"]) if fin and f["angle_deg"] is not None else (f["thrust"] or 0.0)
        fault = Fault(f["actuator"], f["kind"], f["t_s"], value)
        try:
            check_fault(fault, thrusters, params.fins.names, params.fins.max, T)
        except FaultError as err:
            raise ScenarioError(file, name, str(err)) from None
        out.append(fault)
    return tuple(out)


def scenario_path(name_or_path: str | Path) -> Path:
    """The file of a built-in name (`offline`) or a path, as given.

    The rule: a string that is a built-in's name is the built-in, whatever the working
    folder holds (a folder or file named `offline` there does not shadow it: write
    `./offline` to read that); any other string is a path, and a bare word that names
    no file is looked up among the built-ins (`no such built-in` when it is not one)."""
    path = Path(name_or_path)
    if isinstance(name_or_path, str) and name_or_path in builtin_scenarios():
        path = models_dir() / "scenarios" / f"{name_or_path}.toml"
    elif not path.suffix and not path.exists():
        path = models_dir() / "scenarios" / f"{name_or_path}.toml"
        if not path.exists():
            raise ScenarioError(str(name_or_path), "scenario", f"no such built-in (have: {', '.join(builtin_scenarios())})")
    return path


def read_tables(name_or_path: str | Path) -> tuple[Path, str, dict]:
    """A scenario file's path, text and TOML tables (not yet validated), read under the bounds."""
    path = scenario_path(name_or_path)
    text = _read(str(path), path)
    return path, text, _parse(str(path), text)


def load_scenario(source: str | Path | Mapping[str, Any], name: str | None = None, varied: Collection[str] = ()) -> Scenario:
    """Read and validate a scenario: a built-in name (`offline`), a path to a TOML file, or
    the tables themselves (a dict as `tomllib` gives it; `name` names it in errors and
    results, default "scenario"). Tables are validated exactly as a file's are. `varied`:
    dotted keys a campaign sets anew in every trial (its draws, its sweep): a key read only
    with one of them set otherwise (`usbl.outlier_range` with `usbl.outlier` drawn) is not
    refused in this file; each trial's scenario is validated with its own values."""
    if isinstance(source, Mapping):
        path, file, raw = None, name or "scenario", dict(source)
    else:
        path, _, raw = read_tables(source)
        file = str(path)
    return _scenario(file, path, name or (path.stem if path else file), raw, varied)


def _refuse_moved(file: str, raw: dict) -> None:
    """A key that moved to another table is named with its new place."""
    for old, new in _MOVED.items():
        section, _, key = old.partition(".")
        if isinstance(raw.get(section), dict) and key in raw[section]:
            raise ScenarioError(file, old, f"moved to [{new.partition('.')[0]}] {new.partition('.')[2]}")


def _scenario(file: str, path: Path | None, name: str, raw: dict, varied: Collection[str] = ()) -> Scenario:
    _refuse_moved(file, raw)
    data = _validate(file, raw)
    for end in ("start", "dock"):
        if not data["seabed"]["depth"] > data[end]["z"]:
            raise ScenarioError(file, "seabed.depth", f"must lie below the {end} (z = {data[end]['z']} m), got {data['seabed']['depth']}")
    vehicle = data["vehicle"]["model"]
    if vehicle not in builtin_vehicles():
        raise ScenarioError(file, "vehicle.model", f"no such vehicle (have: {', '.join(builtin_vehicles())})")
    spec = current_spec(file, path, data)
    try:
        problem = _problem(data, spec.nominal((data["start"]["x"], data["start"]["y"], data["start"]["z"])))
    except ProblemError as err:
        head, _, rest = err.key.partition(".")
        key = _KEY_NAMES.get(head, head) + ("." + rest if rest else "")
        raise ScenarioError(file, key, err.why) from None
    dock = Dock((problem.xf[0], problem.xf[1], problem.xf[2]), problem.xf[3], funnel=_funnel(file, data, vehicle))
    for i, ob in enumerate(problem.obstacles):
        if dock.distance_to_structure(ob.center) < ob.radius + problem.vehicle_radius:
            raise ScenarioError(file, f"obstacles[{i}]", "this no-fly zone overlaps the docking station's funnel")
    seabed = data["seabed"]["depth"]
    if problem.limits.z_max > seabed:
        raise ScenarioError(file, "limits.z_max", f"must not exceed seabed.depth = {seabed} m")
    for key, value in data["estimator"].items():
        if value is not None and value < 0:
            raise ScenarioError(file, f"estimator.{key}", f"must be >= 0, got {value}")
    _check_montecarlo(file, data, "montecarlo" in raw)
    _check_keys_read(file, raw, data, varied)
    usbl = _usbl_model(file, data["usbl"], problem.T) if "usbl" in raw else None
    replan = _replan(file, data["replan"], problem.T, "min_remaining_s" in (raw.get("replan") or {}))
    hazards = _hazards(file, data, problem, dock)
    sonar = _sonar(file, raw, data)
    _check_ranges(file, {k: v for k, v in data.items() if k in raw or k not in ("usbl", "sonar")})
    _check_consistency(file, problem)
    estimator, terminal = EstimatorNoise.from_table(data["estimator"]), _terminal(file, data)
    navigation = _navigation(file, data, problem.T)
    faults = _faults(file, data, vehicle, problem.T)
    check_speed(file, spec, problem.max_speed)
    return Scenario(
        name=name,
        path=path,
        problem=problem,
        data=data,
        dock=dock,
        seabed_depth=seabed,
        usbl=usbl,
        vehicle=vehicle,
        hazards=hazards,
        sonar=sonar,
        estimator=estimator,
        current=spec,
        navigation=navigation,
        montecarlo=MonteCarloRanges(**data["montecarlo"]),
        faults=faults,
        replan=replan,
        terminal=terminal,
    )


def _replan(file: str, r: dict, T: float, remaining_given: bool) -> ReplanPolicy:
    """The [replan] table (sim/plan_manager.py's ReplanPolicy); the default min_remaining_s
    is held below T (a scenario shorter than it re-plans in its first half)."""
    for key in ("slice_evaluations", "max_evaluations"):
        if not (r[key] >= 1 and float(r[key]).is_integer()):
            raise ScenarioError(file, f"replan.{key}", f"must be a whole number >= 1, got {r[key]}")
    remaining = r["min_remaining_s"] if remaining_given else min(r["min_remaining_s"], 0.5 * T)
    if not 0 <= remaining < T:
        raise ScenarioError(file, "replan.min_remaining_s", f"must lie in [0, T), got {remaining}")
    deadline = r["cpu_deadline_s"]
    if deadline is not None and not deadline > 0:
        raise ScenarioError(file, "replan.cpu_deadline_s", f"must be > 0, got {deadline}")
    return ReplanPolicy(int(r["slice_evaluations"]), int(r["max_evaluations"]), remaining, deadline)


def _funnel(file: str, data: dict, vehicle: str) -> Funnel:
    """docking_station.toml's funnel with the scenario's [funnel] dimensions, checked: every
    length > 0, the mouth wider than the tube, the latch inside the tube, the tube wider
    than the vehicle (hull and fins, sim/hull.py)."""
    try:
        base = Funnel.default()
    except FunnelError as err:
        raise ScenarioError(DS_FILE, err.key, err.why) from None
    given = {k: v for k, v in data["funnel"].items() if v is not None}
    try:
        funnel = base.with_dimensions(given)
        funnel.check_fits(_cross_radius(vehicle))
    except FunnelError as err:
        raise ScenarioError(file, f"funnel.{err.key}", err.why) from None
    return funnel


@functools.cache
def _cross_radius(vehicle: str) -> float:
    """The built-in vehicle's cross radius (sim/hull.py), read from its file once a process
    (package data): parsing it was two thirds of a scenario's validation, 1.8 ms of 2.9."""
    return cross_radius(load_vehicle(vehicle).mjcf)


def _terminal(file: str, data: dict) -> TerminalConfig:
    """[terminal]: the approach speed, timeout and abort distance, each > 0."""
    names = {"approach_speed": "approach_speed", "timeout_s": "timeout", "abort_m": "abort"}
    given = {}
    for key, field_name in names.items():
        value = data["terminal"][key]
        if value is None:
            continue
        if not value > 0:
            raise ScenarioError(file, f"terminal.{key}", f"must be > 0, got {value:g}")
        given[field_name] = value
    return TerminalConfig(**given)
