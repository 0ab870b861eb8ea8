"""`auvdock compare`: every trajectory generator at every node count on one problem, the
paper's Table 1 (CPU time, with the ratio to IDVD) and Fig. 16 (J), plus the BC errors and
the open-loop propagation errors of Table 2. CPU time (time.process_time) is each solve
alone, the median of `repeat` solves, the methods taking turns in blocks; set-up CPU time
is recorded apart. LGLPS starts from the IDVD solution.

J is each method's own (IDVD: trapezoid over its nodes, Eq. 65; LGLPS: the LGL
quadrature, Eq. 35); `J_dense` is Eq. (16) for every method alike, on the PCHIP-
interpolated controls at 2001 even times, so methods and node counts compare fairly."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .guidance import planners
from .guidance.interpolate import resample
from .guidance.planners import make_planner
from .guidance.problem import performance_index
from .guidance.propagate import propagate

BLOCK = 5  # solves of one method back to back before the next method's turn


def compare(problem, node_counts, methods, repeat: int, progress: Callable[[str], None] | None = None) -> list[dict]:
    """Every method at every node count, `repeat` solves each. At each node count the
    methods take turns in blocks of BLOCK solves back to back (warm caches, as in a
    re-planning loop; one method's first solve after another's pays for the other's cache
    footprint), so that a drift of the host's speed meets every method alike.
    `progress(line)` hears of each cell as it is set up (its solves follow, in turns with
    the other methods at that node count)."""
    rows = []
    total, k = len(node_counts) * len(methods), 0
    for n in node_counts:
        built = {}
        guesses = {}
        for m in methods:
            k += 1
            if progress is not None:
                progress(f"[{k}/{total}] {m} at {n} nodes, {repeat} solve{'s' if repeat > 1 else ''}")
            built[m] = make_planner(m, n, problem)
            spec = planners.spec(m)
            guesses[m] = make_planner(spec.guess, n, problem)[0].solve(problem) if spec.guess else None
        times: dict[str, list[float]] = {m: [] for m in methods}
        last = {}
        while len(times[methods[-1]]) < repeat:
            for m in methods:
                for _ in range(min(BLOCK, repeat - len(times[m]))):
                    last[m] = built[m][0].solve(problem, guesses[m])
                    times[m].append(last[m].cpu_time_s)
        idvd_time = float(np.median(times["idvd"])) if "idvd" in times else None
        rows += [_row(m, n, last[m], times[m], built[m][1], idvd_time, problem) for m in methods]
    return rows


def _row(method: str, n: int, traj, times: list[float], setup_s: float, idvd_time: float | None, problem) -> dict:
    _, err = propagate(traj, problem)
    dense = resample(traj, 2001)
    res = traj.bc_residuals(problem)
    med = float(np.median(times))
    return {
        "method": method,
        "nodes": n,
        "cpu_time_s": med,
        "cpu_time_spread_s": float(np.percentile(times, 90) - np.percentile(times, 10)),
        "setup_cpu_time_s": setup_s,
        "J": traj.J,
        "J_dense": performance_index(dense.t, dense.controls, problem),
        "ratio_to_idvd": med / idvd_time if idvd_time else None,
        "bc_err_max": max(res["state0"], res["statef"]),
        "control_bc_err_max": max(res["controls0"], res["controlsf"]),
        "arrival_time_s": float(traj.t[-1]),
        "drho_m": err.drho_m,
        "dpsi_deg": err.dpsi_deg,
        "status": traj.status.split(";")[0],
        "converged": bool(traj.success),  # the planner's own verdict (IDVD: feasible; LGLPS: IPOPT converged)
    }


def compare_table(rows, node_counts, methods) -> str:
    """Table 1's layout: CPU time (ms) with the ratio to IDVD, then J and the open-loop errors."""
    cell = {(r["method"], r["nodes"]): r for r in rows}
    head = f"{'method':<11}" + "".join(f"{f'{n}-node':>20}" for n in node_counts)
    lines = ["CPU time, ms (ratio to IDVD)", head]
    for m in methods:
        parts = []
        for n in node_counts:
            r = cell[(m, n)]
            ratio = f" ({r['ratio_to_idvd']:.1f})" if r["ratio_to_idvd"] is not None and m != "idvd" else ""
            parts.append(f"{1e3 * r['cpu_time_s']:.1f}{ratio}".rjust(20))
        lines.append(f"{m:<11}" + "".join(parts))
    lines += ["", "J (Eq. 16, own quadrature) / J on a dense PCHIP grid", head]
    for m in methods:
        parts = [f"{cell[(m, n)]['J']:.4f}/{cell[(m, n)]['J_dense']:.4f}".rjust(20) for n in node_counts]
        lines.append(f"{m:<11}" + "".join(parts))
    lines += ["", "open-loop drho m / dpsi deg (Table 2)", head]
    for m in methods:
        parts = [f"{cell[(m, n)]['drho_m']:.2f}/{cell[(m, n)]['dpsi_deg']:.2f}".rjust(20) for n in node_counts]
        lines.append(f"{m:<11}" + "".join(parts))
    bad = [f"{r['method']}@{r['nodes']}: {r['status']}" for r in rows if not r["converged"]]
    if bad:
        lines.append("not converged: " + ", ".join(bad))
    return "\n".join(lines)
