"""The `auvdock` command line: headless scenario runner.

    auvdock plan SCENARIO [--method idvd] [--nodes N] [--out traj.json]

Exit status: 0 success, 1 the solve did not reach a feasible solution, 2 bad input
(one line on stderr naming the file, the key and why; nothing written).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ..guidance.idvd import IDVD
from ..guidance.propagate import propagate
from .scenario import ScenarioError, load_scenario


class UsageError(ValueError):
    """Bad command-line input: reported on one line, exit status 2."""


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


def planner(method: str, nodes: int):
    """The set-up (one-off) part of a generator; returns (solve(problem, warm=None), setup_s)."""
    start = time.perf_counter()
    if method == "idvd":
        gen = IDVD(nodes)
        solve = gen.solve
    else:
        raise UsageError(f"--method: unknown method {method!r} (have: idvd)")
    return solve, time.perf_counter() - start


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
    scenario = load_scenario(args.scenario)
    if args.nodes < 3:
        raise UsageError(f"--nodes: must be >= 3, got {args.nodes}")
    solve, setup_s = planner(args.method, args.nodes)
    traj = solve(scenario.problem)
    print(plan_report(scenario.name, traj, scenario.problem, setup_s))
    if args.out:
        out = traj.to_json(scenario.name)
        out["setup_time_s"] = setup_s
        write_json_atomic(args.out, out)
        print(f"{'written':<20}{args.out}")
    return 0 if traj.success else 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="auvdock", description="AUV docking SITL simulator")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan a reference trajectory for a scenario")
    p.add_argument("scenario", help="built-in scenario name (e.g. offline) or path to a TOML file")
    p.add_argument("--method", default="idvd", help="trajectory generator (idvd)")
    p.add_argument("--nodes", type=int, default=50, help="number of nodes N (default 50)")
    p.add_argument("--out", help="write the trajectory JSON here")
    p.set_defaults(func=cmd_plan)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ScenarioError, UsageError) as err:
        print(f"auvdock: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
