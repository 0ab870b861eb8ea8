"""The scenario loader's ranges say what it does: every ranged key's message and both docs
(docs/cli.md, docs/scenarios.md) give the same interval, `(0, X]` exactly when 0 itself is
refused (a key's value at its lower bound is loaded, or refused naming that key)."""

import copy
import re
from pathlib import Path

import pytest

from auvdock.errors import ScenarioError
from auvdock.scenarios import OPEN_BELOW, RANGES, load_scenario, range_text, read_tables

ROOT = Path(__file__).resolve().parents[2]
OFFLINE = read_tables("offline")[2]
SPOT = {"x": 100.0, "y": 10.0, "z": 5.0}  # 64 m from the start, 90 m from the dock
HAZARD = {"radius": "sphere", "length": "box", "width": "box", "height": "box", "thickness": "sheet"}
SIZES = {"sphere": {"radius": 1.0}, "box": {"length": 3.0, "width": 2.0, "height": 2.0}, "sheet": {"length": 6.0, "height": 4.0, "thickness": 0.1}}
CURRENT = {"time_constant_s": "gauss_markov", "sigma": "gauss_markov", "min_speed": "gauss_markov", "direction_sigma_deg": "gauss_markov"}
CURRENT |= {"exponent": "stratified", "roughness": "stratified", "amplitude": "tidal", "period_s": "tidal", "axis_deg": "tidal", "phase_deg": "tidal"}
RELATIONAL = {  # refused at their lower bound by a rule that names another key's value, which their docs give
    "dvl_outages.end_s": "after start_s",
    "current.max_speed": "above min_speed",
}


def tables_with(key: str, value: float) -> tuple[dict, str]:
    """The offline scenario's tables with `key` set to `value` where the loader reads it (the
    tables the key needs added), and the key's name in a message."""
    table, _, name = key.partition(".")
    t = copy.deepcopy(OFFLINE)
    if not name:
        return {**t, key: value}, key
    if table == "hazards":
        shape = HAZARD.get(name, "box")
        t["hazards"] = [{"shape": shape, **SPOT, **SIZES[shape], name: value}]
        return t, f"hazards[0].{name}"
    if table == "obstacles":
        t["obstacles"] = [{**SPOT, "radius": 1.0, name: value}]
        return t, f"obstacles[0].{name}"
    if table == "dvl_outages":
        t["dvl_outages"] = [{"start_s": 0.0, "end_s": 20.0, name: value}]
        return t, f"dvl_outages[0].{name}"
    if table == "faults":
        fault = {"actuator": "fin_top", "angle_deg": value} if name == "angle_deg" else {"actuator": "lat_fore", "thrust": value}
        t["faults"] = [{**fault, "kind": "stuck", "t_s": 30.0}]
        return t, f"faults[0].{name}"
    given = dict(t.get(table, {}))
    if table == "current":
        given = {"model": CURRENT[name], "x": 0.25, "y": 0.25} if name in CURRENT else given
    if table == "usbl" and name in ("range_sigma", "bearing_sigma_deg"):
        given["error"] = "range_bearing"
    if table == "usbl" and name in ("outlier_range", "outlier_bearing_deg"):
        given["outlier"] = 0.05
    if table == "navigation":
        given["dvl_max_altitude"] = 20.0  # below the seabed (30 m): the DVL can lose lock, drift is read
    if table == "model":  # light linear drags: the time constants m/|Xu|, m/|Zw|, Iz/|Nr| stay above a control period
        given |= {"Xu": -0.01, "Zw": -0.01, "Nr": -0.01}
    t[table] = {**given, name: value}
    return t, key


@pytest.mark.parametrize("key", sorted(k for k, r in RANGES.items() if r[0] >= 0 and k not in RELATIONAL))
def test_a_value_at_the_lower_bound_is_refused_exactly_when_the_range_says_so(key):
    """At its lower bound a key of OPEN_BELOW (the range `(lo, hi]`) is refused naming it;
    any other key (`[lo, hi]`) is loaded."""
    tables, name = tables_with(key, RANGES[key][0])
    if key in OPEN_BELOW:
        with pytest.raises(ScenarioError, match=re.escape(f"ranges: {name}: ")):
            load_scenario(tables, "ranges")
    else:
        load_scenario(tables, "ranges")


def test_the_message_names_the_interval():
    tables, _ = tables_with("usbl.gate", 2e6)
    with pytest.raises(ScenarioError, match=re.escape("usbl.gate: must lie in (0, 1e6], got 2e+06")):
        load_scenario(tables, "ranges")
    tables, _ = tables_with("T", 0.5)
    with pytest.raises(ScenarioError, match=re.escape("T: must lie in [1, 3600] s, got 0.5")):
        load_scenario(tables, "ranges")


def _range_cells(doc: str, column: int) -> dict[str, str]:
    """key -> the range cell of the first table row of `doc` whose first cell names it."""
    cells: dict[str, str] = {}
    for line in (ROOT / "docs" / doc).read_text().splitlines():
        if line.startswith("| `"):
            row = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
            for key in re.findall(r"`([A-Za-z_.]+)`", row[0]):
                cells.setdefault(key, row[column])
    return cells


INTERVAL = re.compile(r"^(?:whole numbers? in )?([\[(][-0-9.e]+, [-0-9.einf]+[\])])")


@pytest.mark.parametrize("doc, column", [("cli.md", 1), ("scenarios.md", 3)])
def test_the_docs_give_the_loaders_ranges(doc, column):
    """Each ranged key's row gives the loader's interval, or a bound set by another key (named:
    a backticked key, a key's name, T), never a looser word ("> 0", "finite")."""
    cells = _range_cells(doc, column)
    wrong = {}
    for key in RANGES:
        cell = cells[key]
        interval = INTERVAL.match(cell)
        want = range_text(key)[: range_text(key).index("]") + 1]
        if interval is not None and interval.group(1) != want:
            wrong[key] = (cell, want)
        if interval is None and not re.search(r"`|_|\bT\b|vehicle's", cell):
            wrong[key] = (cell, want)
    assert not wrong, wrong
