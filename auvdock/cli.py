"""The `auvdock` command line: headless scenario runner.

    auvdock plan SCENARIO [--method idvd|idvd-rate|lglps7|lglps10] [--nodes N] [--out traj.json]
    auvdock compare SCENARIO [--nodes 15,25,50,75] [--repeat K] [--out compare.json]
    auvdock run SCENARIO [--method ...] [--seed S] [--rrd PATH] [--json PATH] [--no-record]
    auvdock montecarlo SCENARIO [--set start|dock|both|seeds] [--trials N] [--hydro F] [--seed S]
                       [--workers N] [--scheduler ADDR] [--out DIR] [--resume] [--record]
    auvdock replay PATH

Exit status: 0 success (a feasible plan; docked), 1 not (an infeasible plan; not docked,
or no plan to fly), 2 bad input (one line on stderr naming the file, the key and why;
nothing written).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from . import montecarlo
from .compare import CONVERGED, compare, compare_table
from .errors import InputError, OptionError, RunError
from .guidance import planners
from .guidance.planners import make_planner
from .guidance.propagate import propagate
from .scenarios import load_scenario
from .sim.vehicle import GROUPS


def write_json_atomic(path: str | Path, obj) -> None:
    """Write JSON through a temporary file and a rename: never a half-written file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(obj, f)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def check_writable(option: str, path) -> None:
    """Refuse an output path that cannot be written, before any work is done."""
    if path is None:
        return
    path = Path(path)
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if path.is_dir() or not os.access(parent, os.W_OK):
        raise OptionError(option, f"cannot write {path}")


def plan_report(name: str, traj, problem, setup_s: float) -> str:
    """The human-readable summary `auvdock plan` prints."""
    res = traj.bc_residuals(problem)
    _, err = propagate(traj, problem)
    lim = problem.limits
    peak = np.max(np.abs(traj.controls), axis=0)
    rows = [
        ("scenario", f"{name}   method {traj.method}   nodes {traj.nodes}"),
        ("J (Eq. 16)", f"{traj.J:.5f}"),
        ("CPU time", f"{traj.cpu_time_s * 1e3:.2f} ms solve   ({setup_s * 1e3:.2f} ms one-off set-up)"),
        ("arrival time", f"{traj.t[-1]:.4f} s   (T = {problem.T:g} s)"),
        (
            "max |Tu| |Tw| |Tr|",
            f"{peak[0]:.2f} N  {peak[1]:.2f} N  {peak[2]:.2f} N m   "
            f"(limits {lim.Tu_max:g}, {lim.Tw_max:g}, {lim.Tr_max:g})",
        ),
        (
            "max |r|",
            f"{math.degrees(np.max(np.abs(traj.states[:, 6]))):.2f} deg/s   (limit {math.degrees(lim.r_max):g})",
        ),
        (
            "BC residuals",
            f"states {max(res['state0'], res['statef']):.2e}   controls "
            f"{max(res['controls0'], res['controlsf']):.2e} N   arrival {res['arrival_time']:.2e} s",
        ),
        (
            "open loop (RK4)",
            f"drho {err.drho_m:.3f} m   dpsi {err.dpsi_deg:.3f} deg   "
            f"({'within' if err.docked else 'outside'} Eq. 67's 0.6 m / 9 deg)",
        ),
        ("status", traj.status),
    ]
    return "\n".join(f"{k:<20}{v}" for k, v in rows)


def cmd_plan(args) -> int:
    check_writable("--out", args.out)
    scenario = load_scenario(args.scenario)
    planner, setup_s = make_planner(args.method, args.nodes, scenario.problem, cold=args.cold)
    traj = planner.solve(scenario.problem)
    print(plan_report(scenario.name, traj, scenario.problem, setup_s))
    if args.out:
        out = traj.to_json(scenario.name)
        out["setup_cpu_time_s"] = setup_s
        write_json_atomic(args.out, out)
        print(f"{'written':<20}{args.out}")
    return 0 if traj.success else 1


def _int_list(text: str, name: str) -> list[int]:
    try:
        values = [int(v) for v in text.split(",") if v]
    except ValueError:
        raise OptionError(f"--{name}", f"needs comma-separated integers, got {text!r}") from None
    if not values or min(values) < 3:
        raise OptionError(f"--{name}", f"node counts must be >= 3, got {text!r}")
    return values


def cmd_compare(args) -> int:
    check_writable("--out", args.out)
    scenario = load_scenario(args.scenario)
    problem = scenario.problem
    node_counts = _int_list(args.nodes, "nodes")
    methods = [m for m in args.methods.split(",") if m]
    for m in methods:
        planners.spec(m, "--methods")
    if args.repeat < 1:
        raise OptionError("--repeat", f"must be >= 1, got {args.repeat}")
    rows = compare(problem, node_counts, methods, args.repeat)
    print(compare_table(rows, node_counts, methods))
    if args.out:
        write_json_atomic(args.out, {"scenario": scenario.name, "repeat": args.repeat, "rows": rows})
        print(f"written {args.out}")
    return 0 if all(r["status"] in CONVERGED for r in rows) else 1


def _uncertainty(text: str) -> dict:
    out = {}
    for item in filter(None, text.split(",")):
        group, _, value = item.partition("=")
        if group not in GROUPS:
            raise OptionError("--uncertainty", f"unknown coefficient group {group!r} (have: {', '.join(GROUPS)})")
        try:
            out[group] = float(value)
        except ValueError:
            raise OptionError("--uncertainty", f"{group} needs a number, got {value!r}") from None
        if not out[group] > 0:
            raise OptionError("--uncertainty", f"{group} factor must be > 0, got {value}")
    return out


def run_report(result) -> str:
    rows = [
        ("scenario", f"{result.scenario}   method {result.method}"),
        ("docked (Eq. 67)", "yes" if result.docked else "NO"),
        ("delta rho", f"{result.drho_m:.3f} m   (tolerance 0.6 m)"),
        ("delta psi", f"{result.dpsi_deg:.2f} deg   (tolerance 9 deg)"),
        ("ended", f"{result.ended} at t = {result.t_final_s:.2f} s: {result.message}"),
        ("min clearance", "no no-fly zones" if math.isinf(result.min_clearance_m) else f"{result.min_clearance_m:.2f} m"),
        ("max |thrust|", f"{result.max_abs_thrust:.2f} N   (saturated {100 * result.saturation_fraction:.2f}% of the run)"),
        ("max roll, pitch", f"{result.max_roll_deg:.2f} deg, {result.max_pitch_deg:.2f} deg"),
        ("control energy", f"{result.control_energy:.0f} N^2 s"),
        ("plans", f"{1 + result.replans}, CPU {', '.join(f'{1e3 * t:.1f} ms' for t in result.plan_cpu_time_s)}"),
        *[("plan kept", s) for s in result.plan_status if "previous plan kept" in s],
        ("recording", result.rrd or "off"),
    ]
    return "\n".join(f"{k:<20}{v}" for k, v in rows)


def cmd_run(args) -> int:
    from .recording import write_recording
    from .sim.estimator import EstimatorNoise
    from .sim.simulation import RunConfig, run

    check_writable("--json", args.json)
    check_writable("--rrd", args.rrd)
    scenario = load_scenario(args.scenario)
    planners.spec(args.method)
    cfg = RunConfig(
        method=args.method,
        nodes=args.nodes,
        seed=args.seed,
        noise=EstimatorNoise.none() if args.noise == "none" else EstimatorNoise.from_table(scenario.data["estimator"]),
        uncertainty=_uncertainty(args.uncertainty),
        thrust_mode=args.thrust_mode,
    )
    observers = []
    if args.pace is not None and args.connect is None:
        raise OptionError("--pace", "paces the live stream: give --connect too")
    if args.pace is not None and not (math.isfinite(args.pace) and args.pace > 0):
        raise OptionError("--pace", f"must be a finite factor > 0, got {args.pace}")
    if args.connect is not None:
        from .live import LiveStream, viewer_url

        observers.append(LiveStream(viewer_url(args.connect), scenario, args.pace))
    try:
        result, log = run(scenario, cfg, observers=observers)
    except RunError as err:
        print(f"auvdock: {scenario.path}: {err}", file=sys.stderr)
        return 1
    if not args.no_record:
        rrd = args.rrd or Path("runs") / f"{scenario.name}_{time.strftime('%Y%m%d-%H%M%S')}_s{args.seed}.rrd"
        result.rrd = str(write_recording(rrd, scenario, result, log))
    print(run_report(result))
    if args.json:
        write_json_atomic(args.json, result.to_json())
    return 0 if result.docked else 1


def cmd_replay(args) -> int:
    path = Path(args.path)
    if not path.is_file():
        raise OptionError(str(path), "no such recording")
    viewer = shutil.which("rerun")
    if viewer is None:
        print(f"auvdock: the Rerun viewer is not installed; `pip install rerun-sdk`, then `rerun {path}`", file=sys.stderr)
        return 1
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) and sys.platform.startswith("linux"):
        print(
            f"auvdock: no display here; copy {path} to a machine with one and run `rerun {path}` "
            f"(or `rerun --serve-web {path}` here and open the printed address in a browser)",
            file=sys.stderr,
        )
        return 1
    return subprocess.call([viewer, str(path)])


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="auvdock", description="AUV docking SITL simulator")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan a reference trajectory for a scenario")
    p.add_argument("scenario", help="built-in scenario name (e.g. offline) or path to a TOML file")
    p.add_argument("--method", default="idvd", help=f"trajectory generator ({', '.join(planners.names())})")
    p.add_argument("--nodes", type=int, default=50, help="number of nodes N (default 50)")
    p.add_argument("--cold", action="store_true", help="LGLPS: straight-line initial guess instead of IDVD's solution")
    p.add_argument("--out", help="write the trajectory JSON here")
    p.set_defaults(func=cmd_plan)
    p = sub.add_parser("compare", help="every method at every node count: the paper's Table 1")
    p.add_argument("scenario", help="built-in scenario name (e.g. offline) or path to a TOML file")
    p.add_argument("--nodes", default="15,25,50,75", help="comma-separated node counts")
    p.add_argument("--methods", default=",".join(planners.names()), help="comma-separated methods")
    p.add_argument("--repeat", type=int, default=5, help="solves per cell (median CPU time)")
    p.add_argument("--out", help="write the comparison JSON here")
    p.set_defaults(func=cmd_compare)
    p = sub.add_parser("run", help="closed-loop docking run on the 6-DOF vehicle, recorded to Rerun")
    p.add_argument("scenario", help="built-in scenario name (e.g. offline) or path to a TOML file")
    p.add_argument("--method", default="idvd", help=f"trajectory generator ({', '.join(planners.names())})")
    p.add_argument("--nodes", type=int, default=50, help="number of plan nodes N (default 50)")
    p.add_argument("--seed", type=int, default=0, help="seed of the estimator noise")
    p.add_argument("--noise", choices=("default", "none"), default="default", help="estimator noise: the scenario's [estimator] table (or the defaults), or none")
    p.add_argument("--uncertainty", default="", help="coefficient group scale factors, e.g. quadratic_damping=1.1,added_mass=0.9")
    p.add_argument("--thrust-mode", choices=("force", "speed"), default="force", help="thrusters commanded by force or propeller speed")
    p.add_argument("--rrd", help="recording path (default runs/<scenario>_<time>_s<seed>.rrd)")
    p.add_argument("--no-record", action="store_true", help="no Rerun recording")
    p.add_argument("--json", help="write the result JSON here")
    p.add_argument(
        "--connect",
        nargs="?",
        const="127.0.0.1:9876",
        metavar="ADDR",
        help="stream each control tick to a running Rerun viewer at HOST:PORT (default 127.0.0.1:9876) while it flies",
    )
    p.add_argument("--pace", type=float, help="with --connect: simulated seconds per wall second (default: as fast as it runs)")
    p.set_defaults(func=cmd_run)
    montecarlo.add_parser(sub)
    p = sub.add_parser("replay", help="open a recording in the Rerun viewer")
    p.add_argument("path")
    p.set_defaults(func=cmd_replay)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except InputError as err:
        print(f"auvdock: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
