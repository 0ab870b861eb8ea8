"""`auvdock run`: one closed-loop docking run, its table, its result JSON and its Rerun
recording (in that order: the result is out before the recording is written, and a
recording that fails costs the recording only), optionally streamed live to a viewer."""

from __future__ import annotations

import math
import shutil
import time
import warnings
from pathlib import Path

from .cli_options import outputs
from .errors import OptionError, RunError, fields_as_options
from .files import check_writable, not_the_scenario, reserve, write_json_atomic, write_result
from .terminal import one_line, say
from .terminal import shortened as _short


def _hazard_line(result) -> str:
    """Uncharted hazards (sim/lookout.py): seen, zones, re-plans, the hull's clearance to each."""
    seen = ", ".join(f"{d['range_m']:.0f} m at {d['t_s']:.1f} s" for d in result.hazards_detected) or "none seen"
    clear = ", ".join(f"{c:.2f}" for c in result.hazard_clearance_m)
    replans = result.replans_by_cause.get("hazard", 0)
    return f"{len(result.hazard_clearance_m)} ({seen}); {len(result.zones_made)} zones, {replans} hazard re-plans; clearance {clear} m"


def _fault_line(f: dict) -> str:
    value = f" at {f['angle_deg']:g} deg" if "angle_deg" in f else (f" at {f['thrust_n']:g} N" if "thrust_n" in f else "")
    left = ", ".join(f"{k.removesuffix('_max')} {v:.3g}" for k, v in f["limits_left"].items())
    return f"{f['actuator']} {f['kind']}{value} from t = {f['declared_t_s']:.2f} s (declared); plan limits left {left}"


def run_report(result, notes=(), tolerance=None) -> str:
    """The table `auvdock run` prints; `tolerance`: Eq. (67)'s, the scenario's Dock's (default: the built-in DS's)."""
    if tolerance is None:
        from .sim.dock import TOLERANCE as tolerance
    rows = [
        ("scenario", f"{result.scenario}   method {result.method}"),
        ("docked (Eq. 67)", "yes" if result.docked else "NO"),
        ("delta rho", f"{result.drho_m:.3f} m   (tolerance {tolerance.position_m:g} m)"),
        ("delta psi", f"{result.dpsi_deg:.2f} deg   (tolerance {tolerance.heading_deg:g} deg)"),
        ("ended", f"{result.ended} at t = {result.t_final_s:.2f} s: {result.message}"),
        *_capture_rows(result),
        ("min clearance", "no no-fly zones" if math.isinf(result.min_clearance_m) else f"{result.min_clearance_m:.2f} m"),
        ("max |thrust|", f"{result.max_abs_thrust:.2f} N   (saturated {100 * result.saturation_fraction:.2f}% of the run)"),
        ("max roll, pitch", f"{result.max_roll_deg:.2f} deg, {result.max_pitch_deg:.2f} deg"),
        ("control energy", f"{result.control_energy:.0f} N^2 s"),
        ("plans", f"{sum(p['flown'] for p in result.plans)} flown of {len(result.plans)} made, CPU {_ms(result.plan_cpu_time_s)}"),
        *([("held", result.fallback)] if result.fallback else []),  # the vehicle held instead of flying a plan
        *[("plan not flown", p["status"]) for p in result.plans if not p["flown"]],  # the plan in force stayed (its status says why)
        *[("plan relaxed", _relaxed(p)) for p in result.plans if p["flown"] and p["relaxation"] != "none"],
        *([("hazards", _hazard_line(result))] if result.hazard_clearance_m else []),
        *([("hazard hold", f"t = {a:.1f} to {'T' if b is None else f'{b:.1f}'} s") for a, b in result.hazard_holds]),
        *[("fault", _fault_line(f)) for f in result.faults],
        *([("fault verdict", result.fault_verdict)] if result.fault_verdict else []),
        *([("warnings", f"{len(notes)} (in the result JSON), the first: {_short(notes[0], 100)}")] if notes else []),
    ]
    return "\n".join(f"{k:<20}{v}" for k, v in rows)


def _ms(seconds) -> str:
    return ", ".join(f"{1e3 * t:.1f} ms" for t in seconds)


def _capture_rows(result) -> list[tuple[str, str]]:
    """The terminal phase's outcome and the dock contacts (sim/terminal.py, sim/contact.py)."""
    if result.outcome is None:
        return [("capture", "no terminal phase")] if result.ended == "arrival time" else []
    when = f"{result.capture_time_s:.2f} s after T at {result.latch_speed_m_s:.2f} m/s" if result.captured else result.outcome
    rows = [("captured", f"{'yes' if result.captured else 'NO'}   ({when})")]
    r = result
    if r.dock_contacts:
        rows += [
            ("first contact", f"t = {r.first_contact_t_s:.2f} s at {r.first_contact_speed_m_s:.2f} m/s, {r.first_contact_angle_deg:.1f} deg off the DS axis"),
            ("dock contacts", f"{r.dock_contacts}, {r.contact_time_s:.2f} s, peak {r.peak_contact_force_N:.0f} N, deepest {1e3 * r.max_penetration_m:.1f} mm"),
        ]
    else:
        rows.append(("dock contacts", "none"))
    return rows


def _relaxed(plan: dict) -> str:
    """One line on a plan flown with a relaxation (sim/plan_manager.py, guidance/relaxation.py)."""
    v = plan["violation"]
    zones = "clear of the zones" if v["clearance_m"] is None or v["clearance_m"] >= 0 else f"{-v['clearance_m']:.2f} m into a zone's margin"
    return (
        f"t = {plan['t']:.1f} s: {plan['relaxation']} (u_f {plan['final_speed']:.2f} m/s; controls {100 * v['controls']:.1f}%, "
        f"yaw rate {100 * v['yaw_rate']:.1f}% over their bounds; {zones})"
    )


def _recording_target(args, scenario) -> Path | None:
    """The recording's path, checked (and, for the default name, reserved) before any work."""
    if args.no_record:
        if args.rrd is not None:
            raise OptionError("--rrd", "contradicts --no-record: give one or the other")
        return None
    if args.rrd is not None:
        check_writable("--rrd", args.rrd)
        target = Path(args.rrd)
    else:
        target = Path("runs") / f"{scenario.name}_{time.strftime('%Y%m%d-%H%M%S')}_s{args.seed}.rrd"
    check_writable("--rrd", target)
    if args.json and Path(args.json).resolve() == target.resolve():
        raise OptionError("--json", f"is the recording's path too ({target})")
    from .recording import BYTES_PER_SECOND  # Rerun loads (or fails) before the run, not after

    need = scenario.problem.T * BYTES_PER_SECOND
    free = shutil.disk_usage(next(p for p in target.parents if p.exists())).free
    if need > free:
        raise OptionError("--rrd", f"the recording needs about {need / 1e6:.0f} MB, {target.parent} has {free / 1e6:.0f} MB free")
    return target if args.rrd is not None else reserve(target)


def _fly(scenario, cfg, observers) -> tuple:
    """One run, its Python and MuJoCo warnings collected (never printed)."""
    from .sim.simulation import run
    from .sim.world import MujocoWarnings

    notes: list[str] = []
    with warnings.catch_warnings(record=True) as caught, MujocoWarnings(notes):
        warnings.simplefilter("default")
        try:
            result, log = run(scenario, cfg, observers=observers)
        except RunError as err:
            raise RunError(f"{scenario.name}: {err}") from None
    notes += [f"{w.category.__name__}: {w.message}" for w in caught]
    return result, log, notes[:50]


def _with_faults(scenario, texts: list[str]):
    """The scenario with `--fault` specifications added to its [[faults]] (sim/faults.py)."""
    if not texts:
        return scenario
    from dataclasses import replace

    from .sim.faults import FaultError, check_fault, parse_fault
    from .sim.vehicle import load_vehicle

    params = load_vehicle(scenario.vehicle)
    faults = []
    for text in texts:
        try:
            fault = parse_fault(text, params.fins.names)
            check_fault(fault, {t.name: t.max for t in params.thrusters}, params.fins.names, params.fins.max, scenario.problem.T)
        except FaultError as err:
            raise OptionError("--fault", str(err)) from None
        faults.append(fault)
    return replace(scenario, faults=(*scenario.faults, *faults))


def cmd_run(args) -> int:
    from .guidance import planners
    from .scenarios import load_scenario

    with fields_as_options():
        planners.check_nodes(args.method, args.nodes)
    check_writable("--json", args.json)
    scenario = _with_faults(load_scenario(args.scenario), args.fault)
    not_the_scenario(scenario.path, *outputs(args))
    if args.pace is not None and args.connect is None:
        raise OptionError("--pace", "paces the live stream: give --connect too")
    url = None
    if args.connect is not None:
        from .live import probe_viewer, viewer_url

        url = viewer_url(args.connect)
        probe_viewer(url)  # a viewer that is not there is said before the run (and before runs/ is made)
    target = _recording_target(args, scenario)
    placeholder = target if target is not None and args.rrd is None else None
    kept = None
    try:
        result, log, notes, stream = _fly_run(args, scenario, url)
        fault = write_result(args.json, {**result.to_json(), "warnings": notes}) if args.json else None
        kept = f"the result is in {args.json}" if args.json and fault is None else None
        print(run_report(result, notes, scenario.dock.tolerance))
        if kept:
            print(f"{'result JSON':<20}{args.json}")
        lost = _record(target, scenario, result, log, args.json if kept else None, notes) if target else None
    except KeyboardInterrupt as err:
        if kept:
            err.add_note(kept)
        _release(placeholder)
        raise
    except BaseException:
        _release(placeholder)
        raise
    if not target:
        print(f"{'recording':<20}off")
    if fault is not None:
        raise fault
    lost = "; ".join(filter(None, (stream, lost)))
    if not result.docked:
        what = (
            result.message
            if result.ended != "arrival time"
            else f"delta rho {result.drho_m:.2f} m, delta psi {result.dpsi_deg:.1f} deg at T (Eq. 67: {scenario.dock.tolerance})"
        )
        held = f"; held: {result.fallback}" if result.fallback else ""
        raise RunError(f"{scenario.name}: not docked: {what}{held}" + (f"; {lost}" if lost else ""))
    if lost:
        say(lost)
    return 0


def _release(placeholder: Path | None) -> None:
    """Remove the reserved default recording name if nothing was written to it."""
    if placeholder is not None and placeholder.is_file() and not placeholder.is_symlink() and placeholder.stat().st_size == 0:
        placeholder.unlink()


def _fly_run(args, scenario, url: str | None) -> tuple:
    """The run of `auvdock run` (streamed live with --connect): result, log, warnings and
    what became of the live stream (None when there was none or it went through)."""
    from .sim.noise import EstimatorNoise
    from .sim.simulation import RunConfig

    noise = EstimatorNoise.none() if args.noise == "none" else scenario.estimator
    cfg = RunConfig(method=args.method, nodes=args.nodes, seed=args.seed, noise=noise, uncertainty=args.uncertainty, thrust_mode=args.thrust_mode)
    observers = []
    if url is not None:
        from .live import LiveStream

        observers.append(LiveStream(url, scenario, args.pace))
    result, log, notes = _fly(scenario, cfg, observers)
    lost = observers[0].lost if observers else None
    return result, log, notes, (f"live stream to {args.connect} lost ({lost}); the run went on and was recorded" if lost else None)


def _record(target: Path, scenario, result, log, json_path, notes) -> str | None:
    """Write the recording after the result; a failure costs the recording only (and says so)."""
    from .recording import write_recording

    result.rrd = str(target)
    try:
        write_recording(target, scenario, result, log)
    except Exception as err:
        result.rrd = None
        if target.exists() and target.stat().st_size == 0:
            target.unlink()
        kept = f"the result is in {json_path}" if json_path else "the result is printed above"
        return f"recording {target} not written ({one_line(err)}); {kept}"
    print(f"{'recording':<20}{target}")
    if json_path:
        write_json_atomic(json_path, {**result.to_json(), "warnings": notes})
    return None
