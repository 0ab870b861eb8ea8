"""A planner's scores on one condition, from its campaign's rows (auvdock/campaign/trial.py).

- success: docked per Eq. (67) (the funnel's tolerances, models/docking_station.toml), as a
  rate with Wilson's 95% score interval (Wilson 1927: the interval that keeps its coverage
  at 0 or n successes, where the normal one collapses to a point);
- capture: the share of the runs with a terminal phase (sim/terminal.py: an `outcome`)
  that the funnel captured; None when no run had one;
- Delta-rho and Delta-psi at T: median and 95th percentile over the runs that ended with a
  figure (numpy's linear percentiles);
- control energy (integral of the squared thrusts, N^2 s) and thrust saturation (the
  largest share of control ticks a thruster spent at its limit): medians;
- plan CPU: the first plan's solve (process time), median and 99th percentile; re-plan
  CPU: every re-plan's solve pooled over the runs, median and 99th percentile;
- minimum clearance: the smallest over the runs of the hull's distance to a no-fly zone or
  an uncharted hazard (m; None when the condition has neither).
The CPU figures depend on the host; every other score is the same on every run of the
same seeds (TIMINGS lists the ones that are not).
"""

from __future__ import annotations

import math

import numpy as np

from ..stats import wilson

TIMINGS = ("plan_cpu_median_s", "plan_cpu_p99_s", "replan_cpu_median_s", "replan_cpu_p99_s")


def _finite(values) -> np.ndarray:
    return np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)


def _pct(values, q: float) -> float | None:
    v = _finite(values)
    return float(np.percentile(v, q)) if len(v) else None


def _clearance(row: dict) -> float | None:
    both = _finite([row.get("min_clearance_m"), row.get("hazard_clearance_min_m")])
    return float(both.min()) if len(both) else None


def score(rows: list[dict]) -> dict:
    """The scores of one planner on one condition (the module docstring)."""
    n = len(rows)
    docked = sum(bool(r["docked"]) for r in rows)
    lo, hi = wilson(docked, n)
    captures = [bool(r.get("captured")) for r in rows if r.get("outcome") is not None]  # runs with a terminal phase
    replans = [c for r in rows for c in (r.get("replan_cpu_s") or [])]
    clearances = _finite([_clearance(r) for r in rows])
    return {
        "runs": n,
        "docked": docked,
        "failed": sum(r["status"] == "failed" for r in rows),
        "success_rate": docked / n if n else None,
        "success_low": lo,
        "success_high": hi,
        "capture_rate": sum(bool(c) for c in captures) / len(captures) if captures else None,
        "drho_median_m": _pct([r["drho_m"] for r in rows], 50),
        "drho_p95_m": _pct([r["drho_m"] for r in rows], 95),
        "dpsi_median_deg": _pct([r["dpsi_deg"] for r in rows], 50),
        "dpsi_p95_deg": _pct([r["dpsi_deg"] for r in rows], 95),
        "control_energy_median": _pct([r["control_energy"] for r in rows], 50),
        "saturation_median": _pct([r["saturation_fraction"] for r in rows], 50),
        "plan_cpu_median_s": _pct([r["plan_cpu_first_s"] for r in rows], 50),
        "plan_cpu_p99_s": _pct([r["plan_cpu_first_s"] for r in rows], 99),
        "replan_cpu_median_s": _pct(replans, 50),
        "replan_cpu_p99_s": _pct(replans, 99),
        "replans": len(replans),
        "min_clearance_m": float(clearances.min()) if len(clearances) else None,
    }
