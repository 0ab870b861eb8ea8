"""`auvdock plan` (one reference trajectory, its figures and Table 2's open-loop check) and
`auvdock compare` (every method at every node count: the paper's Table 1)."""

from __future__ import annotations

import contextlib
import math
import sys

from .cli_options import outputs
from .errors import PlanError, fields_as_options
from .files import check_writable, not_the_scenario, write_json_atomic, write_result
from .terminal import shortened as _short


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
    not_the_scenario(scenario.path, *outputs(args))
    with fields_as_options():  # method -> --method, nodes -> --nodes, cold -> --cold
        planner, setup_s = make_planner(args.method, args.nodes, scenario.problem, cold=args.cold)
    with np_errors():
        traj = planner.solve(scenario.problem)
    err = open_loop(traj, scenario.problem)
    bad = nonfinite(traj, err)
    if bad:
        traj = dataclasses.replace(traj, success=False, status=f"infeasible: not finite: {', '.join(bad)} ({traj.status})")
    fault = write_result(args.out, {**traj.to_json(scenario.name), "setup_cpu_time_s": setup_s}) if args.out else None
    print(plan_report(scenario.name, traj, scenario.problem, setup_s, scenario.dock.tolerance, err))
    if fault is not None:
        raise fault
    if args.out:
        print(f"{'written':<20}{args.out}")
    if not traj.success:
        raise PlanError(f"{scenario.name}: {traj.method} at {traj.nodes} nodes found no feasible plan: {_short(traj.status, 120)}")
    return 0


def cmd_compare(args) -> int:
    from .compare import compare, compare_table
    from .guidance import planners
    from .scenarios import load_scenario

    check_writable("--out", args.out)
    scenario = load_scenario(args.scenario)
    not_the_scenario(scenario.path, *outputs(args))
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
