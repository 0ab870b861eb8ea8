"""Operating envelopes: a campaign over a grid of one or two scenario keys (the `sweep` set).

`auvdock montecarlo SCENARIO --sweep KEY=START:STOP:COUNT [--sweep KEY2=...] --trials K`
flies K seeds at every point of the grid: COUNT values from START to STOP (both included,
evenly spaced) of each key, every combination (the first key the slower). A key is a
scenario key written as in docs/scenarios.md, `table.key` (`current.x`, `usbl.sigma_coeff`,
`start.y`) or a top-level one (`T`) whose value is a number; a key of a table whose
presence changes what the scenario is ([usbl]: online; [sonar]) only if the scenario has
that table (a sweep never turns an offline scenario online).

Trial i of a sweep is grid point i // K with seed index i % K: the same K seeds (and, with
`hydro`, the same coefficient factors) at every point, common random numbers, so that the
difference between two points is the key's and not the draws'. Each point's scenario is
validated by the scenario loader before any trial runs (a value outside a key's range is
bad input). The operating point marked in the figures is the scenario's own value of each
key (for the built-in offline and online scenarios, the paper's).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..errors import FieldError

MAX_KEYS = 2
PRESENCE_TABLES = ("usbl", "sonar")  # tables whose presence makes the scenario another kind
COUNT_RANGE = (2, 100)


@dataclass(frozen=True)
class Axis:
    """One swept key: COUNT values from start to stop."""

    key: str
    start: float
    stop: float
    count: int

    @property
    def values(self) -> list[float]:
        return [float(v) for v in np.linspace(self.start, self.stop, self.count)]

    @property
    def column(self) -> str:
        return "sweep_" + self.key.replace(".", "_")

    def as_text(self) -> str:
        return f"{self.key}={self.start!r}:{self.stop!r}:{self.count}"


def parse_axis(text: str) -> Axis:
    """KEY=START:STOP:COUNT (FieldError `sweep` naming what is wrong)."""
    key, eq, rest = text.partition("=")
    parts = rest.split(":")
    if not eq or not key.strip() or len(parts) != 3:
        raise FieldError("campaign", "sweep", f"needs KEY=START:STOP:COUNT, got {text!r}")
    try:
        start, stop = float(parts[0]), float(parts[1])
        count = int(parts[2])
    except ValueError:
        raise FieldError("campaign", "sweep", f"needs numbers START:STOP and an integer COUNT, got {text!r}") from None
    if not (math.isfinite(start) and math.isfinite(stop)) or start == stop:
        raise FieldError("campaign", "sweep", f"needs finite START and STOP that differ, got {text!r}")
    lo, hi = COUNT_RANGE
    if not lo <= count <= hi:
        raise FieldError("campaign", "sweep", f"COUNT must lie in [{lo}, {hi}], got {count} in {text!r}")
    return Axis(key.strip(), start, stop, count)


def _split(key: str) -> tuple[str | None, str]:
    table, dot, name = key.partition(".")
    return (table, name) if dot else (None, key)


def nominal(tables: dict, key: str) -> float | None:
    """The scenario's own value of a swept key (its file's, else the schema's default)."""
    from ..scenarios import SCHEMA

    table, name = _split(key)
    where = tables if table is None else tables.get(table, {})
    schema = SCHEMA if table is None else SCHEMA.get(table)
    value = where.get(name, schema.get(name) if isinstance(schema, dict) else None)
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) else None


def check_axes(scenario: str, tables: dict, axes: tuple[Axis, ...]) -> None:
    """Refuse more than MAX_KEYS keys, a key twice, an unknown key or one that is not a number."""
    from ..scenarios import SCHEMA

    if len(axes) > MAX_KEYS:
        raise FieldError("campaign", "sweep", f"at most {MAX_KEYS} keys (a heatmap), got {len(axes)}")
    if len({a.key for a in axes}) < len(axes):
        raise FieldError("campaign", "sweep", f"sweeps {axes[0].key} twice")
    for a in axes:
        table, name = _split(a.key)
        schema = SCHEMA if table is None else SCHEMA.get(table)
        if not isinstance(schema, dict) or name not in schema or isinstance(schema.get(name), dict):
            raise FieldError("campaign", "sweep", f"{a.key} is not a key of a scenario (docs/scenarios.md lists them)")
        if table in PRESENCE_TABLES and table not in tables:
            raise FieldError("campaign", "sweep", f"{a.key}: {scenario} has no [{table}] table; sweep a key of a table it has")
        value = (tables if table is None else tables.get(table, {})).get(name, schema[name])
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
            raise FieldError("campaign", "sweep", f"{a.key} is not a number ({value!r} in {scenario})")


def points(axes: tuple[Axis, ...]) -> list[tuple[float, ...]]:
    """The grid's points, the first key the slower."""
    return list(itertools.product(*(a.values for a in axes)))


def point_values(axes: tuple[Axis, ...], point: int) -> tuple[float, ...]:
    """`points(axes)[point]` without building the grid (a campaign draws each of its up to
    10,000 trials' points: building the grid for each was quadratic, 29 s for 10,000)."""
    out = []
    for a in reversed(axes):  # the last key the faster
        point, i = divmod(point, a.count)
        out.append(a.values[i])
    return tuple(reversed(out))


def point_text(axes: tuple[Axis, ...], point: int) -> str:
    """`dock.y = 0.5, dock.x = 12.0` (floats as repr: exact)."""
    return ", ".join(f"{a.key} = {v!r}" for a, v in zip(axes, point_values(axes, point), strict=True))


def point_tables(tables: dict, axes: tuple[Axis, ...], point: int) -> dict:
    """A copy of `tables` with the keys at grid point `point`."""
    out = dict(tables)
    for a, v in zip(axes, point_values(axes, point), strict=True):
        table, name = _split(a.key)
        if table is None:
            out[name] = v
        else:
            out[table] = {**out.get(table, {}), name: v}
    return out
