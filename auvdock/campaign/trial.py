"""One trial, as a worker runs it: the trial's scenario loaded from its tables (no file),
the `auvdock run` configuration, the row of results and the extras (the path kept for
the plan view and campaign.rrd, the recording's bytes with `record`).

The controller and planner are those of `auvdock run` (the campaign's planner, IDVD by
default, N = 50, the scenario's estimator noise); the uncertainty is in the simulated vehicle only. Any exception is the
trial's failure, recorded in its row: the campaign goes on.
"""

from __future__ import annotations

import json
import os
import time

import numpy as np

from ..scenarios import load_scenario
from .draws import PLAN_NODES, Trial
from .failure_counts import fault_columns, usbl_columns

PATH_STEP_S = 0.5  # the trial paths kept for the plan view and campaign.rrd
RESULT_COLUMNS = (
    "status", "error", "docked", "drho_m", "dpsi_deg", "ended", "message", "t_final_s", "plans",
    "plan_cpu_first_s", "plan_cpu_max_s", "replans", "min_clearance_m", "max_abs_thrust",
    "saturation_fraction", "fin_saturation_fraction", "control_energy", "dock_contacts",
    "outcome", "captured", "capture_time_s", "latch_speed_m_s", "first_contact_speed_m_s",
    "first_contact_angle_deg", "peak_contact_force_N", "contact_time_s", "max_penetration_m",
)  # fmt: skip


def one_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0] if text else ''}"


def failed_row(trial: Trial, err: BaseException) -> dict:
    """The row of a trial that did not run (it raised, or the engine lost it)."""
    return {**trial.columns(), **dict.fromkeys(RESULT_COLUMNS), "status": "failed", "error": one_line(err), "docked": False, "captured": False}


def import_sim() -> None:
    """Run on each worker (or once, in the local cluster's fork server:
    auvdock/campaign/preload.py) before any trial's clock starts: the simulator and the
    built-in planners imported, and numba's compiled routines loaded from its cache by a
    few control ticks of the offline scenario (0.3-0.4 s of CPU that a worker's first trial
    paid otherwise). The flight is a worker's own: it shares nothing with a trial but what
    every earlier trial on the worker leaves (imports, numba's loaded code). The planner
    registry is not read here (IDVD is built directly): a worker reads it, with its
    entry points, on the sys.path it is started with. Once a process: a worker forked from
    the warm server finds it done."""
    global _warm
    if _warm:
        return
    from ..guidance import baseline, idvd, lglps  # noqa: F401  (the built-in planners' modules)
    from ..sim.simulation import RunConfig, Simulation

    scenario = load_scenario("offline")
    sim = Simulation(scenario, RunConfig(noise=scenario.estimator, terminal=False), planner=idvd.IDVD(PLAN_NODES))
    for _ in range(WARM_TICKS):
        sim.step()
    _warm = True


_warm = False  # this process has flown the warm-up (or was forked from one that had)


WARM_TICKS = 5  # enough to call every compiled routine of an offline flight once


def run_trial(trial: Trial) -> tuple[dict, dict]:
    """Run one trial: (its row, extras: the path every PATH_STEP_S and the recording's bytes)."""
    from ..sim.simulation import RunConfig, run

    wall0, cpu0 = time.perf_counter(), time.process_time()
    _announce(trial)
    row = {**trial.columns(), **dict.fromkeys(RESULT_COLUMNS)}
    extras: dict = {}
    try:
        scenario = load_scenario(trial.tables, trial.scenario_name)
        result, log = run(
            scenario, RunConfig(method=trial.method, nodes=PLAN_NODES, seed=trial.seed, noise=scenario.estimator, uncertainty=dict(trial.factors))
        )
        row.update(_result_columns(result))
        stride = max(1, round(PATH_STEP_S / float(log.t[1] - log.t[0]))) if len(log.t) > 1 else 1
        extras["path"] = np.round(np.vstack([log.position[::stride], log.position[-1:]]), 3).tolist()
        if trial.record:
            from ..recording import recording_bytes

            extras["rrd"] = recording_bytes(scenario, result, log)
    except Exception as err:  # a trial that raises is recorded as failed; the campaign goes on
        row.update(status="failed", error=one_line(err), docked=False, captured=False)
    row.update(wall_time_s=time.perf_counter() - wall0, cpu_time_s=time.process_time() - cpu0, worker=_worker_name())
    return row, extras


def _result_columns(result) -> dict:
    j = result.to_json()
    cpu = result.plan_cpu_time_s
    out = {k: j[k] for k in RESULT_COLUMNS if k in j}
    hazards = _hazard_columns(result) if result.hazard_clearance_m else {}
    return {
        **out,
        **hazards,
        **usbl_columns(result),
        **fault_columns(result),
        "status": "ok",
        "plans": len(cpu),
        "plan_cpu_first_s": cpu[0],
        "plan_cpu_max_s": max(cpu),
        "replan_cpu_s": list(cpu[1:]),  # each re-plan's solve (process time)
    }


def _hazard_columns(result) -> dict:
    """A run with uncharted hazards: what the sonar saw, the re-plans it caused and how close
    the hull came (sim/lookout.py)."""
    latency = [v for v in result.hazard_replan_latency_s if v is not None]
    cpu = [p["cpu_time_s"] for p in result.plans if "hazard" in str(p.get("cause", "")).split("+")]
    return {
        "hazards": len(result.hazard_clearance_m),
        "hazards_seen": len(result.hazards_detected),
        "zones": len(result.zones_made),
        "hazard_clearance_min_m": min(result.hazard_clearance_m),
        "hazard_replans": result.replans_by_cause.get("hazard", 0),
        "hazard_replans_unanswered": len(result.hazard_replan_latency_s) - len(latency),
        "hazard_latency_max_s": max(latency, default=None),
        "hazard_latencies_s": json.dumps(latency),
        "hazard_replan_cpu_s": json.dumps(cpu),
        "hazard_holds": len(result.hazard_holds),
        "fallback": result.fallback,
    }


STARTED = "auvdock-trial-started"  # the event topic a trial's start is announced on


def _announce(trial: Trial) -> None:
    """Tell the campaign (through the Dask scheduler's event log) that this trial started
    here: a trial started twice was retried after its worker was lost."""
    try:
        from distributed import get_worker

        worker = get_worker()
    except (ImportError, ValueError):  # not on a Dask worker (a trial run in-process)
        return
    worker.log_event(STARTED, {"trial": trial.trial, "worker": worker.address})


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"pid {os.getpid()}"
