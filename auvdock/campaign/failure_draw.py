"""The `usbl` and `faults` sets of trials: sensors and actuators that fail (sim/usbl.py,
sim/faults.py), drawn per trial.

- `usbl` (code 8; the scenario needs a `[usbl]` table): the probability that a ping is lost
  drawn from U(0, 0.3) and that a fix is an outlier from U(0, 0.1) (0 to 1.5 and 2 times
  the online-harsh scenario's 20% and 5%), written into the trial's `[usbl]`.
- `faults` (code 7): one actuator fault per trial: the actuator uniform over the
  vehicle's tunnel thrusters and fins (not the main propeller, without which no plan
  reaches the dock at all), a tunnel thruster dead, a fin stuck at U(-10, 10) deg (half
  its travel), from t uniform in [0.1 T, 0.75 T].
Trial k draws from numpy.random.default_rng([seed, code, k]) after the coefficient factors.
"""

from __future__ import annotations

import numpy as np

from ..errors import FieldError
from ..sim.vehicle import load_vehicle
from .draws import Campaign, DrawSet, register

DROPOUT_MAX, OUTLIER_MAX = 0.3, 0.1
FIN_STUCK_MAX_DEG = 10.0


def draw_usbl(rng: np.random.Generator, tables: dict, c: Campaign) -> dict:
    """The trial's tables with drawn dropout and outlier probabilities."""
    if "usbl" not in tables:
        raise FieldError("Campaign", "set", "the usbl set draws the USBL's dropouts and outliers: the scenario needs a [usbl] table")
    usbl = {**tables["usbl"], "dropout": float(rng.uniform(0.0, DROPOUT_MAX)), "outlier": float(rng.uniform(0.0, OUTLIER_MAX))}
    return {**tables, "usbl": usbl}


def draw_fault(rng: np.random.Generator, tables: dict, c: Campaign) -> dict:
    """The trial's tables with one more [[faults]] entry."""
    params = load_vehicle(tables.get("vehicle", {}).get("model", "remus100"))
    main = max(params.thrusters, key=lambda t: t.max).name  # the main propeller: the strongest
    choices = [t.name for t in params.thrusters if t.name != main] + list(params.fins.names)
    name = choices[int(rng.integers(len(choices)))]
    T = float(tables["T"])
    fault = {"actuator": name, "t_s": float(rng.uniform(0.1 * T, 0.75 * T))}
    if name in params.fins.names:
        fault.update(kind="stuck", angle_deg=float(rng.uniform(-FIN_STUCK_MAX_DEG, FIN_STUCK_MAX_DEG)))
    else:
        fault["kind"] = "dead"
    return {**tables, "faults": [*tables.get("faults", []), fault]}


register(
    DrawSet(
        "usbl",
        8,
        "the USBL's dropout and outlier probabilities drawn per trial",
        draw_usbl,
        "[usbl] dropout, outlier",
        hydro=0.0,
        columns=("usbl.dropout", "usbl.outlier"),
    )
)
register(DrawSet("faults", 7, "one actuator fault per trial: a tunnel thruster dead or a fin stuck, at a drawn time", draw_fault, "[[faults]]", hydro=0.0))
