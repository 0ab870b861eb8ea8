"""A scenario's `[current]` table into a validated `CurrentSpec` (sim/current.py).

Every key is documented in docs/scenarios.md (unit, default, range). A key that does not
belong to the chosen model is refused, as is anything that cannot be flown: a negative
sigma or time constant, a profile whose depths are not increasing, a grid file that is
missing, not rectangular, not finite or not covering the route (the start, the DS and
the box between them), and a current whose speed reaches the vehicle's maximum speed
through the water (the problem cannot be posed). Errors are `ScenarioError`s, one line
naming the file, the key and why.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import ScenarioError

if TYPE_CHECKING:
    from .sim.current import CurrentSpec

# every key with its default (None: derived, see docs/scenarios.md)
SCHEMA = {
    "model": "constant",
    "x": 0.0,
    "y": 0.0,
    "sigma": None,
    "direction_sigma_deg": None,
    "time_constant_s": 60.0,
    "min_speed": 0.0,
    "max_speed": None,
    "law": "table",
    "exponent": 1.0 / 7.0,
    "roughness": 0.01,
    "amplitude": 0.0,
    "axis_deg": None,
    "period_s": 44712.0,
    "phase_deg": 0.0,
    "file": "",
}
KEYS = {**SCHEMA, "known": None, "profile": None}  # every key of the table
_GM = ("sigma", "direction_sigma_deg", "time_constant_s", "min_speed", "max_speed")
MODEL_KEYS = {
    "constant": ("x", "y"),
    "gauss_markov": ("x", "y", *_GM),
    "stratified": ("x", "y", "profile", "law", "exponent", "roughness", "sigma", "time_constant_s"),
    "tidal": ("x", "y", "amplitude", "axis_deg", "period_s", "phase_deg"),
    "grid": ("file",),
}
RANGES = {
    **{f"current.{k}": (0.0, 10.0, "m/s", "") for k in ("sigma", "min_speed", "max_speed", "amplitude")},
    "current.direction_sigma_deg": (0.0, 180.0, "deg", ""),
    "current.time_constant_s": (0.0, 1e7, "s", ""),
    "current.period_s": (0.0, 1e7, "s", ""),
    **{f"current.{k}": (-360.0, 360.0, "deg", "") for k in ("axis_deg", "phase_deg")},
    "current.exponent": (0.0, 10.0, "", ""),
    "current.roughness": (0.0, 100.0, "m", ""),
}


def current_table(file: str, raw) -> dict:
    """The [current] table's values with their defaults (the scalars checked as every
    other table's; `known` and `profile` here)."""
    from .scenarios import _number, _short, _table
    from .sim.current import MODELS

    if not isinstance(raw, dict):
        raise ScenarioError(file, "current", f"must be a table, got {type(raw).__name__}")
    rest = {k: v for k, v in raw.items() if k not in ("known", "profile")}
    out = _table(file, "current", KEYS, rest)
    known = raw.get("known")
    if known is not None and not isinstance(known, bool):
        raise ScenarioError(file, "current.known", f"must be true or false, got {_short(known)}")
    out["known"] = known
    profile = raw.get("profile")
    if profile is not None:
        if not isinstance(profile, list) or len(profile) < 2:
            raise ScenarioError(file, "current.profile", "must be an array of at least 2 rows [depth, north, east]")
        rows = []
        for i, row in enumerate(profile):
            if not isinstance(row, list) or len(row) != 3:
                raise ScenarioError(file, f"current.profile[{i}]", f"must be [depth, north, east], got {_short(row)}")
            rows.append(tuple(_number(file, f"current.profile[{i}]", v) for v in row))
            if not all(math.isfinite(v) for v in rows[-1]):
                raise ScenarioError(file, f"current.profile[{i}]", f"must be finite, got {_short(row)}")
        out["profile"] = tuple(rows)
    model = out["model"]
    if model not in MODELS:
        raise ScenarioError(file, "current.model", f"unknown model {_short(model)} (have: {', '.join(MODELS)})")
    allowed = (*MODEL_KEYS[model], "model", "known")
    for key in raw:
        if key not in allowed:
            raise ScenarioError(file, f"current.{_short(key)}", f"does not apply to model {model} (its keys: {', '.join(allowed)})")
    return out


def _positive(file: str, c: dict, key: str, strict: bool) -> None:
    v = c[key]
    if v is not None and not (v > 0 if strict else v >= 0):
        raise ScenarioError(file, f"current.{key}", f"must be {'>' if strict else '>='} 0, got {v:g}")


def current_spec(file: str, path: Path | None, data: dict) -> CurrentSpec:
    """The validated [current] of a scenario (`data` the loader's validated tables;
    relative grid files are read beside the scenario file, or from the working folder
    for tables handed in without a file)."""
    from .sim.current import CurrentSpec

    c = data["current"]
    model = c["model"]
    for key in ("sigma", "direction_sigma_deg", "min_speed", "max_speed", "amplitude"):
        _positive(file, c, key, strict=False)
    for key in ("time_constant_s", "period_s", "exponent", "roughness"):
        _positive(file, c, key, strict=True)
    sigma = c["sigma"] if c["sigma"] is not None else (0.1 if model == "gauss_markov" else 0.0)
    mean = (c["x"], c["y"])
    kw: dict = {}
    if model == "gauss_markov":
        lo, hi = c["min_speed"], c["max_speed"]
        speed = math.hypot(*mean)
        if hi is not None and not hi > lo:
            raise ScenarioError(file, "current.max_speed", f"must exceed current.min_speed = {lo:g} m/s, got {hi:g}")
        if speed < lo or (hi is not None and speed > hi):
            raise ScenarioError(file, "current.x", f"the mean speed {speed:.3g} m/s lies outside [min_speed, max_speed]")
        if speed == 0 and c["direction_sigma_deg"] is None:
            raise ScenarioError(file, "current.direction_sigma_deg", "needed when the mean current is zero (its default is sigma / |mean|)")
        dsig = None if c["direction_sigma_deg"] is None else math.radians(c["direction_sigma_deg"])
        kw = dict(direction_sigma=dsig, min_speed=lo, max_speed=hi)
    elif model == "stratified":
        kw = _stratified(file, c, data)
    elif model == "tidal":
        axis = None if c["axis_deg"] is None else math.radians(c["axis_deg"])
        kw = dict(amplitude=c["amplitude"], axis=axis, period=c["period_s"], phase=math.radians(c["phase_deg"]))
    elif model == "grid":
        kw = dict(grid=_grid(file, path, c, data))
    known = c["known"] if c["known"] is not None else model == "constant"
    return CurrentSpec(model=model, mean=mean, known=known, sigma=sigma, time_constant=c["time_constant_s"], **kw)


def _stratified(file: str, c: dict, data: dict) -> dict:
    from .sim.current import LAWS

    law = c["law"]
    if law not in LAWS:
        raise ScenarioError(file, "current.law", f"must be one of {', '.join(LAWS)}, got {law!r}")
    seabed = data["seabed"]["depth"]
    if law == "table":
        rows = c["profile"]
        if rows is None:
            raise ScenarioError(file, "current.profile", "missing: a stratified current needs a profile table, or a law")
        for i in range(1, len(rows)):
            if not rows[i][0] > rows[i - 1][0]:
                raise ScenarioError(file, f"current.profile[{i}]", f"depths must increase: {rows[i][0]:g} m after {rows[i - 1][0]:g} m")
        return dict(profile=rows)
    if c["profile"] is not None:
        raise ScenarioError(file, "current.profile", f"give a profile table or law = {law!r}, not both")
    if not math.isfinite(seabed):
        raise ScenarioError(file, "current.law", f"the {law} law decays to the seabed: seabed.depth is needed")
    if law == "log" and not c["roughness"] < seabed:
        raise ScenarioError(file, "current.roughness", f"must be below seabed.depth = {seabed:g} m, got {c['roughness']:g}")
    return dict(law=law, exponent=c["exponent"], roughness=c["roughness"], seabed=seabed)


def anchored(tables: dict, folder: Path) -> dict:
    """The tables with a relative `[current] file` made absolute against `folder` (the
    scenario file's): tables handed on without their file (a campaign's trials, written to
    and read from another folder) then read the grid the file meant, not one in the
    working folder."""
    current = tables.get("current")
    if not isinstance(current, dict) or not isinstance(current.get("file"), str) or not current["file"]:
        return tables
    if Path(current["file"]).is_absolute():
        return tables
    return {**tables, "current": {**current, "file": str((folder / current["file"]).resolve())}}


def _grid(file: str, path: Path | None, c: dict, data: dict) -> tuple:
    from .sim.current import grid_covers, read_grid

    name = c["file"]
    if not name:
        raise ScenarioError(file, "current.file", "missing: a grid current needs its CSV file")
    grid_path = Path(name) if Path(name).is_absolute() or path is None else path.parent / name
    try:
        grid = read_grid(grid_path)
    except FileNotFoundError:
        raise ScenarioError(file, "current.file", f"{grid_path}: file not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ScenarioError(file, "current.file", f"{grid_path}: cannot read it: {getattr(err, 'strerror', None) or err}") from None
    except ValueError as err:
        raise ScenarioError(file, "current.file", f"{grid_path}: {_byte_order_mark(grid_path) or err}") from None
    s, k = data["start"], data["dock"]
    start, dock = (s["x"], s["y"], s["z"]), (k["x"], k["y"], k["z"])
    for what, point in (("the start", start), ("the DS", dock)):
        if not grid_covers(grid, point, point):
            raise ScenarioError(file, "current.file", f"{grid_path}: does not cover {what} {_point(point)}")
    lo, hi = [min(a, b) for a, b in zip(start, dock, strict=True)], [max(a, b) for a, b in zip(start, dock, strict=True)]
    if not grid_covers(grid, lo, hi):
        raise ScenarioError(file, "current.file", f"{grid_path}: does not cover the box between the start and the DS, {_point(lo)} to {_point(hi)}")
    return grid


def _byte_order_mark(path: Path) -> str:
    """What to say of a grid refused because it starts with a UTF-8 byte-order mark (Excel's
    "CSV UTF-8" writes one: its header then reads "\\ufeffx, y, ..."), else "". Refused, as
    a scenario file's is (auvdock/scenarios.py), not skipped: the simulator reads the file too."""
    try:
        with open(path, "rb") as f:
            head = f.read(3)
    except OSError:
        return ""
    return "the file starts with a byte-order mark (BOM): save it as CSV (UTF-8) without BOM" if head == b"\xef\xbb\xbf" else ""


def _point(p) -> str:
    return "(" + ", ".join(f"{v:g}" for v in p) + ") m"


def check_speed(file: str, spec: CurrentSpec, max_speed: float) -> None:
    """Refuse a current whose speed can reach the vehicle's maximum speed through the water."""
    fastest = spec.max_speed_bound()
    if fastest >= max_speed:
        key = {"gauss_markov": "current.max_speed", "stratified": "current.profile", "grid": "current.file"}.get(spec.model, "current.x")
        raise ScenarioError(
            file, key, f"the current reaches {fastest:.3g} m/s, at or above the vehicle's {max_speed:.3g} m/s through the water: the problem cannot be posed"
        )
