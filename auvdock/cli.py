"""The `auvdock` command line: headless scenario runner.

    auvdock plan SCENARIO [--method idvd|idvd-rate|lglps7|lglps10|baseline] [--nodes N] [--cold] [--out traj.json]
    auvdock compare SCENARIO [--nodes 15,25,50,75] [--methods ...] [--repeat K] [--out compare.json]
    auvdock run SCENARIO [--method ...] [--seed S] [--rrd PATH | --no-record] [--json PATH]
    auvdock montecarlo SCENARIO [--set start|dock|both|seeds|...] [--trials N] [--hydro F] [--seed S]
                       [--workers N] [--scheduler ADDR] [--out DIR] [--resume] [--record]
                       [--method M] [--sweep KEY=START:STOP:COUNT [--sweep KEY2=...]]
    auvdock benchmark [--planners idvd,baseline,...] [--suite quick|full] [--seeds K] [--conditions ...]
                      [--workers N | --scheduler ADDR] [--out DIR] [--resume]
    auvdock reproduce [--out DIR] [--quick] [--workers N] [--seed S] [--figure N]
    auvdock replay PATH
    auvdock SUBCOMMAND ... --debug      (anywhere on the line: tracebacks on)

The rule, in one place (`main`), for every subcommand (one added later included):
- exit 0: success (a feasible plan; docked);
- exit 1: a valid request that did not succeed (an infeasible plan, a run that did not
  dock, an output that failed after the work): one line on stderr saying what happened;
- exit 2: bad input, refused before any work: one line naming the file or the option,
  the key and why; nothing written;
- exit 130: Ctrl-C, one line, whenever it comes (the heavy imports happen inside `main`);
  SIGTERM 143 and SIGHUP 129 the same way (auvdock/terminal.py);
- exit 141: stdout closed early (a pipe's reader left); the work ran to its end, every
  result file is written before anything is printed (a full stdout: exit 1);
- anything unexpected: one line "auvdock: internal error: ..." and exit 1.
No traceback reaches the terminal unless `--debug` asks for it. A subcommand returns 0,
or raises: `InputError` for exit 2, any other `AuvdockError` (or an `OSError` of a write)
for exit 1. Python's and MuJoCo's warnings never reach the terminal: `run` keeps them in
its result, `--debug` shows the others. docs/cli.md lists the limits and the cases.

This module imports only the standard library and auvdock.errors at load time: numpy,
the planners, MuJoCo and Rerun are imported by the subcommand that needs them.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import math
import os
import shutil
import signal
import sys
import time
import traceback
import warnings
from pathlib import Path

from .errors import AuvdockError, InputError, OptionError, PlanError, RunError, fields_as_options
from .files import check_writable, not_the_scenario, reserve, write_json_atomic
from .seeds import SEED_LIMIT, SEED_RANGE
from .terminal import Guarded, Signals, standard_streams

OUTPUTS = (("--out", "out"), ("--json", "json"), ("--rrd", "rrd"))  # the output options a command may have

__all__ = ["build_parser", "check_writable", "main", "write_json_atomic"]

FACTOR_RANGE = (0.5, 2.0)
"""--uncertainty factors. A decision: a factor of two either way is model uncertainty;
past it a scaled coefficient set describes another vehicle, for which the sliding-mode
gains were not tuned. Measured on the offline scenario: every group flies to T at 0.5
and at 2 (all dock but linear_damping at both ends); nor do added mass at 10 or the dampings at 5 diverge."""
_CALLER_ENV = frozenset(os.environ)  # the variables the caller set (main adds RUST_LOG)
MAX_REPEAT = 100  # compare: solves per cell
MAX_NODE_COUNTS = 20  # compare: node counts in one table


# ---------------------------------------------------------------- the rule
def say(message: str) -> None:
    """One line on stderr, prefixed like every message of the command line."""
    print(f"auvdock: {message}", file=sys.stderr, flush=True)


def _one_line(err: BaseException) -> str:
    text = " ".join(str(err).split())
    return text if len(text) <= 300 else text[:297] + "..."


def _failed(code: int, message: str, debug: bool) -> int:
    if debug:
        traceback.print_exc()
    say(message)
    return code


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand under the rule of the module docstring; returns the exit status."""
    as_program = argv is None
    Signals.seen = None
    handled = Signals.install() if as_program else []
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    argv = [a for a in argv if a != "--debug"]
    if as_program:
        standard_streams()
        if not debug:  # "Exception ignored in ..." (a finaliser a signal cut short) stays off the terminal
            sys.unraisablehook = lambda unraisable: None
    if not debug:
        os.environ.setdefault("RUST_LOG", "off")  # Rerun's own log lines (a viewer that went away) stay off the terminal
    streams = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = out, _ = Guarded(sys.stdout, 1), Guarded(sys.stderr, 2)
    try:
        status = _run(argv, debug)
        out.flush()
        return _output_fault(out.fault, status)
    finally:
        sys.stdout, sys.stderr = streams
        for sig in handled:
            # the result is out: a signal while the interpreter shuts down (Rerun's and
            # MuJoCo's clean-up) ends the process (status 128 + N), not in a traceback
            signal.signal(sig, signal.SIG_DFL)


def _output_fault(fault: BaseException | None, status: int) -> int:
    """A run that succeeded but could not print all of its output: 141 for a reader that
    left (a closed pipe, as a shell reports SIGPIPE), 1 for another fault (a full device);
    one line. The work ran to its end and every file it writes is written."""
    if fault is None or status != 0:
        return status
    if isinstance(fault, BrokenPipeError):
        return _failed(141, "output closed early (broken pipe); the command ran to its end and wrote its files", False)
    reason = fault.strerror if isinstance(fault, OSError) and fault.strerror else _one_line(fault)
    return _failed(1, f"cannot write to stdout ({reason}); the command ran to its end and wrote its files", False)


def _run(argv: list[str], debug: bool) -> int:
    try:
        with warnings.catch_warnings():
            if not debug:
                warnings.simplefilter("ignore")
            args = build_parser().parse_args(argv)
            status = args.func(args)
        return _failed(*Signals.stopped(None), debug) if Signals.seen and status != 128 + Signals.seen else status
    except KeyboardInterrupt as err:
        return _failed(*Signals.stopped(err), debug)
    except InputError as err:
        return _failed(2, str(err), debug)
    except AuvdockError as err:
        return _failed(1, str(err), debug)
    except OSError as err:
        where = f"{err.filename}: " if err.filename else ""
        return _failed(1, f"{where}{err.strerror or _one_line(err)}", debug)
    except SystemExit as err:  # argparse's --help
        return err.code if isinstance(err.code, int) else 1
    except Exception as err:
        if Signals.seen:
            return _failed(*Signals.stopped(err), debug)
        return _failed(1, f"internal error: {type(err).__name__}: {_one_line(err)} (run with --debug for the traceback)", debug)


def _planner_names() -> str:
    from .guidance import planners

    return ", ".join(planners.names())


def _set_names() -> str:
    from .campaign.draws import set_names

    return ", ".join(set_names())


LATER = {"{methods}": _planner_names, "{sets}": _set_names}
"""Placeholders of a help text filled in when that help is shown: the parser itself
imports no planner and no campaign (`auvdock --help` and a refused flag stay fast)."""


class _Help(argparse.ArgumentDefaultsHelpFormatter):
    """Shows an option's default unless it is empty (None, False, "") or the help says it;
    fills in the LATER placeholders."""

    def _get_help_string(self, action):
        text = action.help or ""
        for key, fill in LATER.items():
            if key in text:
                text = text.replace(key, fill())
        if action.default in (None, False, "") or "default" in text:
            return text
        return super()._get_help_string(argparse.Action(action.option_strings, action.dest, default=action.default, help=text))


class _Parser(argparse.ArgumentParser):
    """argparse with the rule: a usage error is one line and exit 2 (not usage + error),
    and every subcommand's --help shows the defaults."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _Help)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        raise OptionError(self.prog.removeprefix("auvdock").strip(), message)


# ---------------------------------------------------------------- option values
def _short(text: str, limit: int = 40) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _integer_in(lo: int, end: int, shown: str):
    """An argparse type: an integer in [lo, end), `shown` being that range as printed."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"needs an integer in {shown}, got {_short(text)!r}") from None
        if not lo <= value < end:
            raise argparse.ArgumentTypeError(f"must lie in {shown}, got {_short(text)}")
        return value

    return parse


_seed = _integer_in(0, SEED_LIMIT, SEED_RANGE)  # auvdock/seeds.py: the one rule
_repeat = _integer_in(1, MAX_REPEAT + 1, f"[1, {MAX_REPEAT}]")


PACE_RANGE = (0.1, 100.0)
"""--pace: simulated seconds per wall second. A decision: from a tenth of real time (the
120 s offline approach in 20 minutes of slow motion) to a hundred times faster (a run
seldom goes faster than that on one core); beyond, a run would take hours or not be paced."""


def _pace(text: str) -> float:
    lo, hi = PACE_RANGE
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"needs a number in [{lo:g}, {hi:g}], got {_short(text)!r}") from None
    if not lo <= value <= hi:  # NaN fails too
        raise argparse.ArgumentTypeError(f"must lie in [{lo:g}, {hi:g}] (simulated seconds per wall second), got {_short(text)}")
    return value


def _items(text: str) -> list[str]:
    """Comma-separated items: none empty, none repeated, at least one."""
    items = [v.strip() for v in text.split(",")]
    if not any(items):
        raise argparse.ArgumentTypeError(f"needs at least one value, got {_short(text)!r}")
    if "" in items:
        raise argparse.ArgumentTypeError(f"has an empty item: {_short(text)!r}")
    repeated = sorted({v for v in items if items.count(v) > 1})
    if repeated:
        raise argparse.ArgumentTypeError(f"repeats {_short(', '.join(repeated))}")
    return items


def _node_counts(text: str) -> list[int]:
    try:
        values = [int(v) for v in _items(text)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"needs comma-separated integers, got {_short(text)!r}") from None
    if len(values) > MAX_NODE_COUNTS or len(set(values)) < len(values):
        raise argparse.ArgumentTypeError(f"needs at most {MAX_NODE_COUNTS} different node counts, got {_short(text)!r}")
    return values


def _methods(text: str) -> list[str]:
    from .guidance import planners

    names = _items(text)
    unknown = [m for m in names if m not in planners.names()]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown method {_short(unknown[0])!r} (have: {', '.join(planners.names())})")
    return names


def _uncertainty(text: str) -> dict[str, float]:
    """`group=factor,...`: known groups, each once, factors finite in FACTOR_RANGE."""
    from .sim.vehicle import GROUPS

    lo, hi = FACTOR_RANGE
    out: dict[str, float] = {}
    for item in filter(None, (v.strip() for v in text.split(","))):
        group, _, value = item.partition("=")
        if group not in GROUPS:
            raise argparse.ArgumentTypeError(f"unknown coefficient group {_short(group)!r} (have: {', '.join(GROUPS)})")
        if group in out:
            raise argparse.ArgumentTypeError(f"{group} given twice")
        try:
            factor = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{group} needs a number, got {_short(value)!r}") from None
        if not (math.isfinite(factor) and lo <= factor <= hi):
            raise argparse.ArgumentTypeError(f"{group} factor must lie in [{lo:g}, {hi:g}], got {_short(value)}")
        out[group] = factor
    return out


# ---------------------------------------------------------------- plan
def open_loop(traj, problem):
    """Table 2's open-loop check of a plan (guidance/propagate.py), or None when its
    integration breaks down (a math domain error, an overflow: the plan is not finite)."""
    from .guidance.propagate import propagate

    try:
        with np_errors():
            return propagate(traj, problem)[1]
    except (ValueError, OverflowError):  # math.cos(inf), a float overflow: a diverged integration
        return None


@contextlib.contextmanager
def np_errors():
    import numpy as np

    with np.errstate(all="ignore"):
        yield


def nonfinite(traj, err) -> list[str]:
    """The figures of a plan that are not finite numbers (any one makes it infeasible)."""
    import numpy as np

    arrays = {"t": traj.t, "states": traj.states, "controls": traj.controls, "J": traj.J}
    bad = [name for name, value in arrays.items() if not np.all(np.isfinite(np.asarray(value, dtype=float)))]
    if err is None:
        return [*bad, "open loop (diverged)"]
    return bad + [name for name in ("drho_m", "dpsi_deg") if not math.isfinite(getattr(err, name))]


def plan_report(name: str, traj, problem, setup_s: float, tolerance, err=None) -> str:
    """The human-readable summary `auvdock plan` prints (`err`: its open-loop check, made
    here when not given)."""
    import numpy as np

    err = open_loop(traj, problem) if err is None else err
    res = traj.bc_residuals(problem)
    lim = problem.limits
    peak = np.max(np.abs(traj.controls), axis=0)
    open_loop_line = (
        "diverged"
        if err is None
        else f"drho {err.drho_m:.3f} m   dpsi {err.dpsi_deg:.3f} deg   ({'within' if err.within(tolerance) else 'outside'} Eq. 67's {tolerance})"
    )
    rows = [
        ("scenario", f"{name}   method {traj.method}   nodes {traj.nodes}"),
        ("J (Eq. 16)", f"{traj.J:.5f}"),
        ("CPU time", f"{traj.cpu_time_s * 1e3:.2f} ms solve   ({setup_s * 1e3:.2f} ms one-off set-up)"),
        ("arrival time", f"{traj.t[-1]:.4f} s   (T = {problem.T:g} s)"),
        (
            "max |Tu| |Tw| |Tr|",
            f"{peak[0]:.2f} N  {peak[1]:.2f} N  {peak[2]:.2f} N m   (limits {lim.Tu_max:g}, {lim.Tw_max:g}, {lim.Tr_max:g})",
        ),
        (
            "max |r|",
            f"{math.degrees(np.max(np.abs(traj.states[:, 6]))):.2f} deg/s   (limit {math.degrees(lim.r_max):g})",
        ),
        (
            "BC residuals",
            f"states {max(res['state0'], res['statef']):.2e}   controls {max(res['controls0'], res['controlsf']):.2e} N   arrival {res['arrival_time']:.2e} s"
            + (f"   ({traj.extras['control_bcs']})" if "control_bcs" in traj.extras else ""),
        ),
        ("open loop (RK4)", open_loop_line),
        ("status", traj.status),
    ]
    return "\n".join(f"{k:<20}{v}" for k, v in rows)


def cmd_plan(args) -> int:
    import dataclasses

    from .guidance.planners import make_planner
    from .scenarios import load_scenario

    check_writable("--out", args.out)
    scenario = load_scenario(args.scenario)
    not_the_scenario(scenario.path, *((o, getattr(args, k, None)) for o, k in OUTPUTS))
    with fields_as_options():  # method -> --method, nodes -> --nodes, cold -> --cold
        planner, setup_s = make_planner(args.method, args.nodes, scenario.problem, cold=args.cold)
    with np_errors():
        traj = planner.solve(scenario.problem)
    err = open_loop(traj, scenario.problem)
    bad = nonfinite(traj, err)
    if bad:
        traj = dataclasses.replace(traj, success=False, status=f"infeasible: not finite: {', '.join(bad)} ({traj.status})")
    fault = _write_result(args.out, {**traj.to_json(scenario.name), "setup_cpu_time_s": setup_s}) if args.out else None
    print(plan_report(scenario.name, traj, scenario.problem, setup_s, scenario.dock.tolerance, err))
    if fault is not None:
        raise fault
    if args.out:
        print(f"{'written':<20}{args.out}")
    if not traj.success:
        raise PlanError(f"{scenario.name}: {traj.method} at {traj.nodes} nodes found no feasible plan: {_short(traj.status, 120)}")
    return 0


# ---------------------------------------------------------------- compare
def cmd_compare(args) -> int:
    from .compare import compare, compare_table
    from .guidance import planners
    from .scenarios import load_scenario

    check_writable("--out", args.out)
    scenario = load_scenario(args.scenario)
    not_the_scenario(scenario.path, *((o, getattr(args, k, None)) for o, k in OUTPUTS))
    args.methods = args.methods or list(planners.names())
    with fields_as_options({"method": "--methods"}):
        for m in args.methods:
            for n in args.nodes:
                guess = planners.check_nodes(m, n).guess
                if guess:
                    planners.check_nodes(guess, n)
    rows = compare(scenario.problem, args.nodes, args.methods, args.repeat, progress=lambda line: print(f"compare: {line}", file=sys.stderr, flush=True))
    if args.out:
        write_json_atomic(args.out, {"scenario": scenario.name, "repeat": args.repeat, "rows": rows})  # before any output
    print(compare_table(rows, args.nodes, args.methods))
    if args.out:
        print(f"written {args.out}")
    bad = [f"{r['method']}@{r['nodes']}" for r in rows if not r["converged"]]
    if bad:
        raise PlanError(f"{scenario.name}: {len(bad)} of {len(rows)} cells did not converge: {_short(', '.join(bad), 200)}")
    return 0


# ---------------------------------------------------------------- run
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
        ("plans", f"{1 + result.replans}, CPU {', '.join(f'{1e3 * t:.1f} ms' for t in result.plan_cpu_time_s)}"),
        *[("plan not flown", p["status"]) for p in result.plans if not p["flown"]],  # the plan in force stayed (its status says why)
        *[("plan relaxed", _relaxed(p)) for p in result.plans if p["flown"] and p["relaxation"] != "none"],
        *([("hazards", _hazard_line(result))] if result.hazard_clearance_m else []),
        *([("hazard hold", f"t = {a:.1f} to {'T' if b is None else f'{b:.1f}'} s") for a, b in result.hazard_holds]),
        *[("fault", _fault_line(f)) for f in result.faults],
        *([("fault verdict", result.fault_verdict)] if result.fault_verdict else []),
        *([("warnings", f"{len(notes)} (in the result JSON), the first: {_short(notes[0], 100)}")] if notes else []),
    ]
    return "\n".join(f"{k:<20}{v}" for k, v in rows)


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
    not_the_scenario(scenario.path, *((o, getattr(args, k, None)) for o, k in OUTPUTS))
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
        fault = _write_result(args.json, {**result.to_json(), "warnings": notes}) if args.json else None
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
        raise RunError(f"{scenario.name}: not docked: {what}" + (f"; {lost}" if lost else ""))
    if lost:
        say(lost)
    return 0


def _write_result(path, obj) -> OSError | None:
    """Write a result file before anything is printed; a fault (a full disk) is returned,
    to be raised after the output: the printed table is then the only copy of the result."""
    try:
        write_json_atomic(path, obj)
    except OSError as err:
        return OSError(err.errno, f"{err.strerror or err}; the result is printed above", err.filename)
    return None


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
        return f"recording {target} not written ({_one_line(err)}); {kept}"
    print(f"{'recording':<20}{target}")
    if json_path:
        write_json_atomic(json_path, {**result.to_json(), "warnings": notes})
    return None


# ---------------------------------------------------------------- replay
def cmd_replay(args) -> int:
    from .recording import MAGIC

    path = Path(args.path)
    if path.is_dir():
        raise OptionError(str(path), "is a folder, not a recording")
    if not path.is_file():
        raise OptionError(str(path), "no such recording")
    try:
        with path.open("rb") as f:
            head = f.read(len(MAGIC))
    except OSError as err:
        raise OptionError(str(path), f"cannot read it: {err.strerror or err}") from None
    if head != MAGIC:
        raise OptionError(str(path), "not a Rerun recording (an .rrd file begins with the bytes RRF)")
    viewer = shutil.which("rerun")
    if viewer is None:
        raise AuvdockError(f"the Rerun viewer is not installed; `pip install rerun-sdk`, then `rerun {path}`")
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) and sys.platform.startswith("linux"):
        raise AuvdockError(
            f"no display here; copy {path} to a machine with one and run `rerun {path}` "
            f"(or `rerun --serve-web {path}` here and open the printed address in a browser)"
        )
    import subprocess

    env = dict(os.environ)
    if env.get("RUST_LOG") == "off" and "RUST_LOG" not in _CALLER_ENV:
        del env["RUST_LOG"]  # the viewer's own log is the user's to see
    code = subprocess.call([viewer, "--", str(path)], env=env)  # `--`: a file named like an option is still a file
    if code != 0:
        why = f"was stopped by signal {-code}" if code < 0 else f"exited with status {code}"
        raise AuvdockError(f"the Rerun viewer {why} (its own messages are above)")
    return 0


# ---------------------------------------------------------------- the parser
def _add_run(sub) -> None:
    p = sub.add_parser(
        "run",
        help="closed-loop docking run on the 6-DOF vehicle, recorded to Rerun",
        description="Fly one closed-loop docking run; the result table (and JSON) comes before the recording.",
    )
    p.add_argument("scenario", help="built-in scenario name (e.g. offline) or path to a TOML file")
    p.add_argument("--method", default="idvd", help="trajectory generator ({methods})")
    p.add_argument("--nodes", type=int, default=50, help="number of plan nodes N")
    p.add_argument("--seed", type=_seed, default=0, help="seed of the estimator noise (and the USBL fixes), 0 <= S < 2**63 (default: 0)")
    p.add_argument(
        "--noise", choices=("default", "none"), default="default", help="estimator noise: the scenario's [estimator] table (or the defaults), or none"
    )
    lo, hi = FACTOR_RANGE
    p.add_argument(
        "--uncertainty", type=_uncertainty, default="", help=f"coefficient group scale factors in [{lo:g}, {hi:g}], e.g. quadratic_damping=1.1,added_mass=0.9"
    )
    p.add_argument("--thrust-mode", choices=("force", "speed"), default="force", help="thrusters commanded by force or propeller speed")
    p.add_argument(
        "--fault",
        action="append",
        default=[],
        help="an actuator fault, ACTUATOR:dead@T or ACTUATOR:stuck=VALUE@T (N, or deg for a fin), e.g. lat_fore:dead@30; repeatable",
    )
    p.add_argument("--rrd", help="recording path (default: a new runs/<scenario>_<time>_s<seed>.rrd)")
    p.add_argument("--no-record", action="store_true", help="no Rerun recording")
    p.add_argument("--json", help="write the result JSON here")
    p.add_argument(
        "--connect",
        nargs="?",
        const="127.0.0.1:9876",
        metavar="ADDR",
        help="stream each control tick to a running Rerun viewer at HOST:PORT (default 127.0.0.1:9876) while it flies",
    )
    p.add_argument("--pace", type=_pace, help="with --connect: simulated seconds per wall second (default: as fast as it runs)")
    p.set_defaults(func=cmd_run)


def _command(module: str, name: str):
    """A subcommand's function, imported when the subcommand runs (not when the parser is built)."""

    def run(args) -> int:
        return getattr(importlib.import_module(module, __package__), name)(args)

    return run


def _add_plan_and_compare(sub) -> None:
    p = sub.add_parser("plan", help="plan a reference trajectory for a scenario", description="Plan one reference trajectory and print its figures.")
    p.add_argument("scenario", help="built-in scenario name (e.g. offline) or path to a TOML file")
    p.add_argument("--method", default="idvd", help="trajectory generator ({methods})")
    p.add_argument("--nodes", type=int, default=50, help="number of nodes N (each method's range: docs/cli.md)")
    p.add_argument("--cold", action="store_true", help="LGLPS: straight-line initial guess instead of IDVD's solution")
    p.add_argument("--out", help="write the trajectory JSON here")
    p.set_defaults(func=cmd_plan)
    p = sub.add_parser(
        "compare",
        help="every method at every node count: the paper's Table 1",
        description="Solve every method at every node count (progress on stderr, one line per cell) and print the paper's Table 1.",
    )
    p.add_argument("scenario", help="built-in scenario name (e.g. offline) or path to a TOML file")
    p.add_argument("--nodes", type=_node_counts, default="15,25,50,75", help=f"comma-separated node counts (at most {MAX_NODE_COUNTS})")
    p.add_argument("--methods", type=_methods, help="comma-separated methods (default: every registered one: {methods})")
    p.add_argument("--repeat", type=_repeat, default=5, help=f"solves per cell, 1 to {MAX_REPEAT} (the median CPU time is reported)")
    p.add_argument("--out", help="write the comparison JSON here")
    p.set_defaults(func=cmd_compare)


def _add_montecarlo(sub) -> None:
    p = sub.add_parser("montecarlo", help="Monte Carlo campaign of SITL runs on Dask (the paper's Sec. 5.2, Fig. 21)")
    p.add_argument("scenario", help="built-in scenario name (e.g. offline) or path to a TOML file")
    sets = (
        "start / dock: the paper's two sets; both: 2 x N trials; seeds: only the run's seed varies; currents: the current's "
        "mean speed and direction drawn ([montecarlo] current_speed, current_direction_deg) and the seed; "
        "every set: {sets} (default: seeds for a scenario with [usbl], else both)"
    )
    p.add_argument("--set", help=sets)
    p.add_argument("--trials", type=int, default=200, help="trials per set (default 200)")
    p.add_argument("--hydro", type=float, help="coefficient groups drawn from U(1 - F, 1 + F) (default 0.1; 0 with --set seeds)")
    p.add_argument("--seed", type=_seed, default=0, help="campaign seed, 0 <= S < 2**63 (default 0); trial k runs with seed S + k")
    p.add_argument("--workers", type=int, help="local worker processes (default: the number of cores)")
    p.add_argument("--scheduler", help="tcp://HOST:PORT of a running `dask scheduler` (or DASK_SCHEDULER_ADDRESS)")
    p.add_argument("--out", help="results directory (default montecarlo/<scenario>_<set>_n<N>_s<seed>)")
    p.add_argument("--resume", action="store_true", help="skip the trials already in DIR/trials.jsonl")
    p.add_argument("--report", action="store_true", help="write the report (figures included) of the trials already in DIR; run none")
    p.add_argument("--record", action="store_true", help="also write each trial's recording, DIR/rrd/trial_NNNN.rrd")
    p.add_argument("--method", default="idvd", help="the planner every trial flies ({methods})")
    p.add_argument(
        "--sweep",
        action="append",
        default=[],
        metavar="KEY=START:STOP:COUNT",
        help="an operating envelope: --trials seeds at each of COUNT (2-100) values of a numeric scenario key, e.g. current.x=0:0.3:8; "
        "once or twice (a heatmap)",
    )
    p.set_defaults(func=_command(".montecarlo", "cmd_montecarlo"))


def _add_benchmark(sub) -> None:
    p = sub.add_parser(
        "benchmark",
        help="the docking benchmark: every planner on a fixed, versioned suite of hard conditions, scored side by side",
        description="Fly every planner named on every condition of the suite (one campaign each) and write DIR/benchmark.md, "
        "DIR/scores.parquet, DIR/scores.json and the plots.",
    )
    p.add_argument("--planners", type=_items, help="comma-separated planners (default: every registered one that can fly)")
    p.add_argument("--suite", choices=("quick", "full"), default="quick", help="quick: 10 seeds per condition; full: 200")
    p.add_argument("--seeds", type=int, help="seeds per condition (default: the suite's)")
    p.add_argument("--conditions", type=_items, help="comma-separated conditions of the suite (default: every one)")
    p.add_argument("--workers", type=int, help="local worker processes (default: the number of cores)")
    p.add_argument("--scheduler", help="tcp://HOST:PORT of a running `dask scheduler` (or DASK_SCHEDULER_ADDRESS)")
    p.add_argument("--out", help="results directory (default benchmark/<suite>_v<version>_n<seeds>)")
    p.add_argument("--resume", action="store_true", help="keep the trials already in DIR's campaigns")
    p.add_argument("--campaign-figures", action="store_true", help="also each campaign's figures and campaign.rrd (with --resume: of a finished benchmark)")
    p.set_defaults(func=_command(".benchmark.command", "cmd_benchmark"))


def _add_reproduce(sub) -> None:
    description = (
        "Run the paper's evaluation end to end and write DIR/report.md: every table beside the paper's (its figure, ours, "
        "their ratio or difference, what differs and why) and the figures as PNG, each with the command that regenerates it alone."
    )
    p = sub.add_parser("reproduce", help="the paper's tables and figures, ours beside them: DIR/report.md", description=description)
    p.add_argument("--out", default="report", help="folder for report.md, report.json, the figures and the campaigns' folders (default report/)")
    p.add_argument("--quick", action="store_true", help="one solve per Table 1 cell and a few trials per campaign (about two minutes)")
    p.add_argument("--tiny", action="store_true", help=argparse.SUPPRESS)  # the test's sizes: not a reproduction
    workers = "campaign worker processes (default: the number of cores, or the cluster at DASK_SCHEDULER_ADDRESS when it is set)"
    p.add_argument("--workers", type=int, help=workers)
    seed = "seed of the estimator noise, the USBL fixes and the campaigns' draws, 0 <= S < 2**63 (default 0)"
    p.add_argument("--seed", type=_seed, default=0, help=seed)
    p.add_argument("--figure", type=int, help="regenerate this one figure (the paper's number) into --out, nothing else")
    p.set_defaults(func=_command(".reproduce", "cmd_reproduce"))


def build_parser() -> argparse.ArgumentParser:
    """Every subcommand's options; nothing but argparse is imported to build it."""
    parser = _Parser(
        prog="auvdock", description="AUV docking SITL simulator. Exit status: 0 success, 1 not (an infeasible plan, not docked), 2 bad input, 130 interrupted."
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks (accepted anywhere on the command line)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="{plan,compare,run,montecarlo,benchmark,reproduce,replay}")
    _add_plan_and_compare(sub)
    _add_run(sub)
    _add_montecarlo(sub)
    _add_benchmark(sub)
    _add_reproduce(sub)
    p = sub.add_parser(
        "replay", help="open a recording in the Rerun viewer", description="Open a recording (.rrd, written by `auvdock run`) in the Rerun viewer."
    )
    p.add_argument("path", help="the .rrd file")
    p.set_defaults(func=cmd_replay)
    return parser


if __name__ == "__main__":
    sys.exit(main())
