"""`auvdock reproduce`: the paper's evaluation end to end, every table beside the paper's.

    auvdock reproduce [--out DIR] [--quick] [--workers N] [--seed S] [--figure N]

writes DIR/report.md, the figures as PNG beside it (each captioned with the paper's figure
number and the command that regenerates it alone) and DIR/report.json (every table's
cells). Sections: Sec. 3.3 (the LGLPS benchmark, Figs. 4-10), Sec. 4/5.1 (IDVD beside
both LGLPS solutions, Figs. 11-15), Table 1 and Figs. 16-18 (`auvdock compare`), Table 2
(open-loop propagation, guidance/propagate.py), Table 3 and Figs. 19-20 (the closed-loop
SITL run), Fig. 21 (the Monte Carlo campaign, both sets, 10% hydrodynamics) and
Figs. 23-25 (one online realisation and the online campaign's success rate).

Sizes: the full run (the paper's 200 + 200 trials), `--quick` (one solve per Table 1
cell, a few trials; the same figures) and a test-only `--tiny` (two node counts, one
trial per set: a check that the pipeline works, not a reproduction; the report says so).
Numbers are deterministic for a seed; timings are not. The report's files are written to
a staging folder first and moved into DIR at the end, so a failure leaves them as they
were; the campaigns run through the campaign API (`auvdock.campaign.run_campaign`, what
`auvdock montecarlo` runs), each in its folder DIR/montecarlo-offline/ and
DIR/montecarlo-online/, written as its trials finish. A folder that holds the same campaign
(an earlier run of the same command, finished or interrupted) is resumed: its finished
trials are kept (the report says how many) and only the rest run; one that holds anything
else of a campaign's (another seed or size) is refused before any work: this command
never removes or replaces what it did not make.

The solve times are the planners' `cpu_time_s` (time.process_time of the solve alone, set-up
apart), as the paper's Table 1 is CPU time. Decision: that table prints no unit; we
read it as milliseconds (its Requirement 7: a fraction of a second) and compare ratios.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from .campaign import Campaign, CampaignResult, Existing, run_campaign
from .campaign.executor import check_workers, scheduler_address
from .campaign.store import Store
from .compare import compare
from .errors import OptionError, RunError, fields_as_options
from .files import check_writable
from .guidance.errata import IDVD_DECISIONS
from .guidance.lglps import lgl_nodes
from .guidance.planners import make_planner
from .guidance.propagate import propagate
from .guidance.trajectory import Trajectory
from .scenarios import load_scenario
from .sim.dock import TOLERANCE

NODES = 50  # the paper's Figs. 4-15, 19-20 and Table 3
METHODS = ("idvd", "idvd-rate", "lglps7", "lglps10")  # Table 1's (and the rate-bounded IDVD)
BENCHMARKS = ("idvd", "lglps7", "lglps10")  # Figs. 11-14 and Table 3


@dataclass(frozen=True)
class Sizes:
    name: str
    repeat: int  # solves per Table 1 cell (median time)
    node_counts: tuple[int, ...]
    trials: int  # Monte Carlo trials per set (start, dock)
    online_seeds: int  # online realisations for the success rate


SIZES = {
    "full": Sizes("full", 5, (15, 25, 50, 75), 200, 100),
    "quick": Sizes("quick", 1, (15, 25, 50, 75), 10, 6),
    "tiny": Sizes("tiny", 1, (15, 25), 1, 1),  # the test's; not a reproduction
}

# The paper's figures (Tables 1-3, Sec. 5.1-5.3)
PAPER_CPU = {"idvd": (3, 4, 7, 7), "lglps7": (4, 16, 94, 281), "lglps10": (7, 39, 330, 1016)}  # Table 1
PAPER_NODES = (15, 25, 50, 75)
PAPER_OPEN_LOOP = {15: (1.60, 3.80), 25: (0.90, 0.88), 50: (0.86, 0.16), 75: (0.38, 0.41)}  # Table 2
PAPER_SITL = {"idvd": (0.1, 1.1), "lglps7": (0.2, 8.2), "lglps10": (0.7, 0.5)}  # Table 3
PAPER_J_GAP = 0.24  # Sec. 5.1: IDVD's J about 24% above the 10-state LGLPS
PAPER_ONLINE_J = (0.26, 0.68, 0.85)  # Sec. 5.3: J of the first plan and of the two updates
PAPER_TRIALS = 200  # per set, all 400 docked (Sec. 5.2)
TABLE1_HEADER = [
    *("method", "N", "paper, ms", "ours, ms", "ours / paper", "paper, x IDVD", "ours, x IDVD", "ours / paper (x IDVD)"),
    *("J (own quadrature)", "J (dense PCHIP)", "status"),
]
TABLE3_HEADER = [
    *("method", "paper Delta rho, m", "ours, m", "ours / paper", "paper Delta psi, deg", "ours, deg", "ours / paper"),
    *("docked (Eq. 67)", "thruster saturation"),
]


# ---------------------------------------------------------------------- campaigns
def campaigns(sizes: Sizes, seed: int, out: Path) -> dict[str, Campaign]:
    """The report's two campaigns (validated: the seed rule, the scenarios), each in its own
    folder of `out`: Fig. 21's (offline, both sets) and the online seeds'."""
    return {
        "offline": Campaign.create("offline", "both", sizes.trials, seed, out=out / "montecarlo-offline"),
        "online": Campaign.create("online", "seeds", sizes.online_seeds, seed, out=out / "montecarlo-online"),
    }


def check_campaign_folders(campaigns: dict[str, Campaign]) -> None:
    """Refuse, before any work, a campaign folder that holds another campaign (reproduce
    resumes its own campaigns and never replaces anything else)."""
    for c in campaigns.values():
        Store(c, Existing.RESUME_OR_START, lock=False).close()


def campaign(c: Campaign, workers: int | None) -> CampaignResult:
    """Run (or resume) one of the report's campaigns through the campaign API; every trial
    is in the result, or this raises (Ctrl-C: KeyboardInterrupt; stopped early: RunError)."""
    result = run_campaign(c, workers=workers, existing=Existing.RESUME_OR_START, progress=sys.stdout)
    if result.stopped == "interrupted":
        raise KeyboardInterrupt
    if not result.complete or result.summary is None:
        raise RunError(f"the {c.scenario} campaign stopped with {len(result.rows)} of {result.trials} trials done (see {c.out}): {result.stopped}")
    return result


# ---------------------------------------------------------------------- the evaluation's data
@dataclass
class Context:
    """The evaluation's data, each piece computed once, when a section first asks for it."""

    sizes: Sizes
    seed: int
    workers: int | None  # None: the number of cores, or the cluster at DASK_SCHEDULER_ADDRESS
    campaigns: dict[str, Campaign]  # the campaigns write their folders in DIR as their trials finish
    timings: dict = field(default_factory=dict)  # piece -> (wall s, CPU s)
    _sitl: dict = field(default_factory=dict)

    def timed(self, name: str, compute):
        wall, cpu = time.perf_counter(), time.process_time()
        value = compute()
        self.timings[name] = (time.perf_counter() - wall, time.process_time() - cpu)
        return value

    @cached_property
    def offline(self):
        return load_scenario("offline")

    @cached_property
    def solutions(self) -> dict[str, Trajectory]:
        """The 50-node IDVD solution and both LGLPS solutions started from it (Fig. 7)."""

        def solve():
            problem = self.offline.problem
            out = {"idvd": make_planner("idvd", NODES, problem)[0].solve(problem)}
            for m in ("lglps7", "lglps10"):
                out[m] = make_planner(m, NODES, problem)[0].solve(problem, out["idvd"])
            return out

        return self.timed("50-node solutions (Figs. 4-15)", solve)

    @cached_property
    def benchmark(self) -> list[dict]:
        """`auvdock compare`'s rows: every method at every node count (Tables 1-2, Figs. 16-17)."""
        problem = self.offline.problem
        return self.timed("Table 1 (compare)", lambda: compare(problem, self.sizes.node_counts, METHODS, self.sizes.repeat))

    @cached_property
    def node_times(self) -> dict[tuple[str, int], np.ndarray]:
        """Fig. 18: IDVD's node times (even in the virtual arc) and the LGL nodes (Eq. 32)."""
        problem = self.offline.problem
        out = {}
        for n in self.sizes.node_counts:
            out[("idvd", n)] = make_planner("idvd", n, problem)[0].solve(problem).t
            out[("lglps7", n)] = 0.5 * problem.T * (lgl_nodes(n) + 1.0)
        return out

    def sitl(self, method: str) -> tuple:
        """(RunResult, RunLog) of the SITL run flying `method`'s 50-node reference (Table 3;
        Figs. 19-20 for IDVD): RunConfig's defaults and the seed."""
        from .sim.simulation import RunConfig, run

        if method not in self._sitl:
            self._sitl[method] = self.timed(f"Table 3 ({method} run)", lambda: run(self.offline, RunConfig(method=method, nodes=NODES, seed=self.seed)))
        return self._sitl[method]

    @cached_property
    def montecarlo(self) -> CampaignResult:
        """Fig. 21: both trial sets of the offline scenario, the paper's 10% hydrodynamic variation."""
        return self.timed("Fig. 21 (Monte Carlo)", lambda: campaign(self.campaigns["offline"], self.workers))

    @cached_property
    def online_campaign(self) -> CampaignResult:
        """The online scenario over the seeds seed .. seed + n - 1 (its success rate)."""
        return self.timed("online campaign", lambda: campaign(self.campaigns["online"], self.workers))

    @cached_property
    def online(self) -> tuple:
        """One online realisation (the seed): (result, log, [(t, plan flown)])."""
        return self.timed("Figs. 23-25 (online run)", lambda: online_realisation(load_scenario("online"), self.seed))


def online_realisation(scenario, seed: int) -> tuple:
    """One SITL run with every plan it flew: (RunResult, RunLog, [(t0, Trajectory)]); an
    observer of the simulation keeps each plan when it comes into force."""
    from .sim.simulation import RunConfig, run

    flown: list[Trajectory] = []

    def keep(sim) -> None:
        traj = sim.plans.current.traj
        if not flown or flown[-1] is not traj:
            flown.append(traj)

    result, log = run(scenario, RunConfig(seed=seed), observers=[keep])
    return result, log, [(t0, traj) for (t0, _), traj in zip(log.plans, flown, strict=True)]


def thruster_wrench(scenario, thrust: np.ndarray) -> np.ndarray:
    """(K, 3): surge force, heave force and yaw moment of the delivered thrusts (K, n), each
    a force along its axis at its site on the scenario's vehicle (control/allocation.py)."""
    from .control.allocation import wrench_columns
    from .sim.simulation import RunConfig, build_world

    g = build_world(scenario, RunConfig()).params.geometry
    assert g is not None  # a World reads its vehicle's geometry from the MJCF
    B = wrench_columns(g.thruster_pos, g.thruster_axis)[[0, 2, 5]]  # X, Z, N
    return np.asarray(thrust) @ B.T


# ---------------------------------------------------------------------- the report
def num(value, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    return f"{value:.{digits}f}"


def ratio(ours, paper) -> str:
    return "—" if ours is None or paper in (None, 0) else f"{ours / paper:.2f}"


def diff(ours, paper, digits: int = 2) -> str:
    return "—" if ours is None or paper is None else f"{ours - paper:+.{digits}f}"


class Writer:
    """Collects the report's markdown and tables and renders the wanted figures as PNG."""

    def __init__(self, folder: Path, want: set[int] | None, command: str):
        self.folder, self.want, self.command = folder, want, command
        self.tables_wanted = want is None  # --figure N draws its figure alone
        self.lines: list[str] = []
        self.tables: dict[str, dict] = {}
        self.figures: list[str] = []

    def text(self, *lines: str) -> None:
        self.lines += [*lines, ""]

    def figure(self, number: int, build) -> None:
        """Fig. `number` (the paper's numbering): build() -> a Figure or the path of a PNG, only when wanted."""
        if self.want is not None and number not in self.want:
            return
        from . import figures

        name = f"fig{number:02d}.png"
        made = build()
        if isinstance(made, Path):  # a figure another command drew (the campaign's Fig. 21)
            shutil.copyfile(made, self.folder / name)
        else:
            figures.save(made, self.folder / name)
        self.figures.append(name)
        again = f"{self.command} --figure {number}"
        self.text(f"![Fig. {number}]({name})", "", f"*Fig. {number} (the paper's Fig. {number}).* {CAPTIONS[number]} Regenerate alone: `{again}`")

    def table(self, key: str, title: str, header: list[str], rows: list[list], note: str) -> None:
        """A table with the paper's column(s), ours and their ratio or difference; `note` says why they differ."""
        cells = [[str(c) for c in row] for row in rows]
        self.tables[key] = {"title": title, "header": header, "rows": cells, "note": note}
        md = ["| " + " | ".join(header) + " |", "|" + "|".join("---" if i == 0 else "---:" for i in range(len(header))) + "|"]
        md += ["| " + " | ".join(row) + " |" for row in cells]
        self.text(f"**{title}**", "", *md, "", f"*What differs and why:* {note}")


def errata() -> list[str]:
    """The paper's errata and our decisions for IDVD (guidance/errata.py), as markdown bullets."""
    return [d.markdown() for d in IDVD_DECISIONS]


# ---------------------------------------------------------------------- sections
CAPTIONS = {  # the paper's figure number -> our caption (the command that regenerates it is added)
    4: (
        "The 7-state solution: 3D path with the current, u and w, yaw and yaw rate (bound r_max dashed), the controls (bound "
        "dashed): they jump at both ends (Eqs. 11-12 are not enforced)."
    ),
    5: ("Co-states of the 7-state solution: lambda_x, lambda_y, lambda_z should be constant (Eq. 18); lambda_r near 0 on the singular arc (Eq. 23)."),
    6: "Hamiltonian (17) of the 7-state solution (constant if optimal; dashed: its median).",
    7: ("Bird's view: the 10-state against the 7-state solution and the IDVD initial guess of both; right: the arrival, funnel to scale."),
    8: (
        "The 10-state solution: u and w, yaw, yaw rate; the control states T_u, T_w, T_r with the bounds (14) and BCs (11)-(12) "
        "met; the new controls v = dT/dt with the bounds (25), bang-singular-bang (Eq. 28)."
    ),
    9: "Co-states of the 10-state solution, with lambda_Tu, lambda_Tw, lambda_Tr of Eq. (27).",
    10: "Hamiltonian (26) of the 10-state solution.",
    11: "The 3D paths from the start to the DS: IDVD and both LGLPS solutions; funnel to scale, depth exaggerated.",
    12: "Surge and heave speeds, yaw and yaw rate (bound dashed) of each method: all BCs met; IDVD aligns with the DS at arrival.",
    13: "Controls of each method with the bounds (14) dashed.",
    14: "Second derivatives of the coordinates by Eq. (9) at the nodes: IDVD departs and arrives smoothly (Eqs. 9-10).",
    15: "IDVD's speed factor lambda = dtau/dt over the virtual arc, its derivative, and the mapping t(tau) between the domains.",
    16: "J (Eq. 16, on each method's PCHIP controls at 2001 even times, so methods compare alike) against the number of nodes.",
    17: "Median CPU time of the solve (of the repeats Table 1 states) against the number of nodes, log scale.",
    18: ("Where the nodes fall in time: the LGL nodes of both LGLPS formulations (Eq. 32) and IDVD's (even in the virtual arc, Eq. 60)."),
    19: (
        "The IDVD plan, its controls integrated open loop, and the SITL run on the 6-DOF vehicle: 3D, the arrival to scale with "
        "Eq. (67)'s 0.6 m circle, and the SITL's distance from the plan."
    ),
    20: (
        "The plan's controls against the SITL vehicle's delivered surge force, heave force and yaw moment (its five thrusters). "
        "They differ where the 6-DOF vehicle is not the guidance model: in heave it also holds its 3.3 N net buoyancy "
        "(models/vehicles/remus100/remus100.toml) and meets REMUS-100's own damping and 66 kg heave inertia (the plan's model: 30.5 kg); "
        "the ripple is the controller's answer to the estimator noise."
    ),
    21: ("Box plots per set of the final position and heading errors (Eq. 67's tolerances dashed) and of the first plan's solve time."),
    23: (
        "One online realisation: each plan flown from its update point (circles) towards the DS its USBL fix showed (triangles), "
        "the SITL path, the true DS and the no-fly zones (dashed: the planner's margin)."
    ),
    24: "Surge and heave speed, yaw and yaw rate of every plan of the realisation.",
    25: "Controls of every plan of the realisation, with the bounds (14) dashed (this scenario caps T_w at 10 N).",
}


def section_lglps(ctx: Context, w: Writer) -> None:
    """Sec. 3.3: the 7- and 10-state LGLPS solutions, their co-states and Hamiltonians."""
    from . import figures as F

    sol, sc = ctx.solutions, ctx.offline
    p, l7, l10 = sc.problem, sol["lglps7"], sol["lglps10"]
    w.text(
        f"Both solved with IPOPT (CasADi, exact sparse derivatives) on {NODES} LGL nodes, started from "
        f"the IDVD solution: 7-state {l7.status}, J = {l7.J:.4f}, {l7.extras['iterations']} iterations; "
        f"10-state {l10.status}, J = {l10.J:.4f}, {l10.extras['iterations']} iterations. The paper used "
        "MATLAB's fmincon. Co-states are the KKT multipliers of the collocation defects over the LGL weights."
    )
    w.figure(4, lambda: F.fig_lglps7_solution(l7, p, sc.dock))
    w.figure(5, lambda: F.fig_costates(l7))
    w.figure(6, lambda: F.fig_hamiltonian(l7))
    w.figure(7, lambda: F.fig_lglps_plan_view(l7, l10, sol["idvd"], p, sc.dock))
    w.figure(8, lambda: F.fig_lglps10_histories(l10, p))
    w.figure(9, lambda: F.fig_costates(l10))
    w.figure(10, lambda: F.fig_hamiltonian(l10))


def section_idvd(ctx: Context, w: Writer) -> None:
    """Sec. 4 / 5.1: the IDVD solution beside both LGLPS solutions at 50 nodes."""
    from . import figures as F

    sol, sc = ctx.solutions, ctx.offline
    p = sc.problem
    trajs = [sol[m] for m in BENCHMARKS]
    if w.tables_wanted:
        table_j(sol, w)
    w.figure(11, lambda: F.fig_paths_3d(trajs, p, sc.dock))
    w.figure(12, lambda: F.fig_velocities(trajs, p))
    w.figure(13, lambda: F.fig_controls(trajs, p))
    w.figure(14, lambda: F.fig_accelerations(trajs, p))
    w.figure(15, lambda: F.fig_speed_factor(sol["idvd"]))


def table_j(sol: dict[str, Trajectory], w: Writer) -> None:
    """J at 50 nodes beside the paper's one figure of it (IDVD about 24% above the 10-state J)."""
    gap10, gap7 = sol["idvd"].J / sol["lglps10"].J - 1.0, sol["idvd"].J / sol["lglps7"].J - 1.0
    w.table(
        "J_50",
        f"J (Eq. 16) at {NODES} nodes, each method's own quadrature",
        ["quantity", "paper", "ours", "difference"],
        [
            ["IDVD J above the 10-state LGLPS J", f"{100 * PAPER_J_GAP:.0f}%", f"{100 * gap10:+.1f}%", f"{100 * (gap10 - PAPER_J_GAP):+.1f} pp"],
            ["IDVD J above the 7-state LGLPS J", "—", f"{100 * gap7:+.1f}%", "—"],
            *[[f"J, {m}", "— (Fig. 16 only)", f"{sol[m].J:.4f}", "—"] for m in BENCHMARKS],
        ],
        "the speed law: our IDVD parameterises dt/dtau with terms that vanish at both ends and solves the arrival time exactly "
        "(guidance/idvd.py), where the paper's node-to-node law (Eqs. 62-63) is the likely cause of its 24% gap. "
        + (
            "Our IDVD lies below the 10-state J because it has no control-rate bound (Eq. 25; the rate-bounded IDVD is in Table 1)."
            if gap10 < 0
            else f"Our IDVD lies {100 * gap10:.1f}% above the 10-state J."
        ),
    )


def _cell(rows: list[dict], method: str, n: int) -> dict:
    return next(r for r in rows if r["method"] == method and r["nodes"] == n)


def _paper_cpu(method: str, n: int) -> tuple[float | None, float | None]:
    """Table 1's time and its ratio to IDVD (None where the paper has no such cell)."""
    if method not in PAPER_CPU or n not in PAPER_NODES:
        return None, None
    i = PAPER_NODES.index(n)
    return PAPER_CPU[method][i], PAPER_CPU[method][i] / PAPER_CPU["idvd"][i]


def section_benchmark(ctx: Context, w: Writer) -> None:
    """Table 1 and Figs. 16-18: time and J of every method at every node count."""
    from . import figures as F

    if w.tables_wanted:
        table_1(ctx, w)
    w.figure(16, lambda: F.fig_performance_index(ctx.benchmark))
    w.figure(17, lambda: F.fig_cpu_time(ctx.benchmark))
    w.figure(18, lambda: F.fig_node_distribution(ctx.node_times, ctx.offline.problem.T))


def _ratio_line(rows: list[dict], node_counts) -> str:
    """Both LGLPS times over IDVD's at 50 nodes (or the largest N run), beside the paper's."""
    n = NODES if NODES in node_counts else max(node_counts)
    ours = [_cell(rows, m, n)["ratio_to_idvd"] for m in ("lglps7", "lglps10")]
    paper = [_paper_cpu(m, n)[1] for m in ("lglps7", "lglps10")]
    said = ", ".join(f"{o:.1f}x" for o in ours)
    theirs = f" (the paper: {paper[0]:.1f}x, {paper[1]:.1f}x)." if None not in paper else "."
    return f"At {n} nodes the 7- and 10-state LGLPS take {said} IDVD's time{theirs}"


def table_1(ctx: Context, w: Writer) -> None:
    """Table 1: every method's solve time and J at every node count, beside the paper's times."""
    rows, sizes = ctx.benchmark, ctx.sizes
    table = []
    for m in METHODS:
        for n in sizes.node_counts:
            r = _cell(rows, m, n)
            paper, paper_x = _paper_cpu(m, n)
            ours, ours_x = 1e3 * r["cpu_time_s"], r["ratio_to_idvd"]
            times = [num(paper, 0), num(ours, 1), ratio(ours, paper), num(paper_x, 1), num(ours_x, 1), ratio(ours_x, paper_x)]
            table.append([m, n, *times, f"{r['J']:.4f}", f"{r['J_dense']:.4f}", r["status"]])
    w.table(
        "table1",
        f"Table 1: CPU time of the solve (median of {sizes.repeat}) and J per method and node count",
        TABLE1_HEADER,
        table,
        "the faster IPOPT benchmark and a faster IDVD: our LGLPS is IPOPT through CasADi with exact sparse derivatives where the "
        "paper's was MATLAB's fmincon, and our IDVD is scipy's least-squares with a batched Jacobian, so the ratios compare another "
        f"pair of implementations. {_ratio_line(rows, sizes.node_counts)} Times are the planners' CPU times of the solve on a shared "
        "2-core VM (noisy: compare the ratios, measured in one run); the paper's table prints no unit (read as ms). idvd-rate (IDVD "
        "with the 10-state rate bound) is ours.",
    )


def _smaller(rows: list[list]) -> str:
    """Where Table 2's errors are below the paper's and where above (from its ratio columns)."""
    parts = []
    for col, what in ((3, "Delta rho"), (6, "Delta psi")):
        below = [str(r[0]) for r in rows if r[col] != "—" and float(r[col]) < 1.0]
        above = [str(r[0]) for r in rows if r[col] != "—" and float(r[col]) >= 1.0]
        parts.append(f"{what}: ours below the paper's at N = {', '.join(below) or 'none'}, above at N = {', '.join(above) or 'none'}")
    return "; ".join(parts) + "."


def section_open_loop(ctx: Context, w: Writer) -> None:
    """Table 2: the IDVD controls integrated open loop (RK4, 0.01 s) from the start."""
    if not w.tables_wanted:
        return
    table = []
    for n in ctx.sizes.node_counts:
        r = _cell(ctx.benchmark, "idvd", n)
        pr, pp = PAPER_OPEN_LOOP.get(n, (None, None))
        table.append([n, num(pr), num(r["drho_m"], 3), ratio(r["drho_m"], pr), num(pp), num(r["dpsi_deg"], 3), ratio(r["dpsi_deg"], pp)])
    w.table(
        "table2",
        "Table 2: arrival errors of the IDVD controls integrated open loop (PCHIP, RK4 at 0.01 s, Eq. 67)",
        ["N", "paper Delta rho, m", "ours, m", "ours / paper", "paper Delta psi, deg", "ours, deg", "ours / paper"],
        table,
        "the speed law and the errata: our IDVD's states and controls come from analytic chain-rule derivatives (not finite "
        "differences) and its nodes are even in a virtual arc whose speed factor is smooth, so with enough nodes the PCHIP "
        f"controls reproduce the plan more closely; through few uneven nodes PCHIP is coarse for open-loop flight. {_smaller(table)}",
    )


def section_closed_loop(ctx: Context, w: Writer) -> None:
    """Table 3 and Figs. 19-20: the 50-node references flown in the SITL loop."""
    from . import figures as F

    sc, plan = ctx.offline, ctx.solutions["idvd"]
    if w.tables_wanted:
        table_3(ctx, w)
    log = ctx.sitl("idvd")[1]
    w.figure(19, lambda: F.fig_closed_loop_path(plan, propagate(plan, sc.problem)[0], log, sc.problem, sc.dock))
    w.figure(20, lambda: F.fig_closed_loop_controls(plan, log.t, thruster_wrench(sc, log.thrust), sc.problem))


def table_3(ctx: Context, w: Writer) -> None:
    """Table 3: the SITL arrival errors of the three references, beside the paper's."""
    table = []
    for m in BENCHMARKS:
        res = ctx.sitl(m)[0]
        pr, pp = PAPER_SITL[m]
        errors = [num(pr, 1), num(res.drho_m, 3), ratio(res.drho_m, pr), num(pp, 1), num(res.dpsi_deg, 2), ratio(res.dpsi_deg, pp)]
        table.append([m, *errors, "yes" if res.docked else "NO", f"{100 * res.saturation_fraction:.2f}%"])
    w.table(
        "table3",
        f"Table 3: arrival errors of the {NODES}-node references in the SITL loop (6-DOF vehicle, estimator noise seed {ctx.seed})",
        TABLE3_HEADER,
        table,
        "the vehicle and the loop: ours is Prestero's REMUS-100 coefficients with the paper's linear damping in MuJoCo (the paper's "
        "Flinders AUV model is not published), our sliding-mode controller and traveling waypoint, Gauss-Markov estimator noise; "
        "the references are our converged IPOPT solutions and the IDVD of the speed law above.",
    )


def _margin(worst, tol: float, unit: str) -> str:
    if worst is None:
        return "—"
    return f"{tol - worst:.2f} {unit} inside the tolerance" if worst <= tol else f"{worst - tol:.2f} {unit} OUTSIDE"


def _worst(metric: dict, digits: int, scale: float = 1.0) -> str:
    """A campaign summary metric (auvdock/campaign/report.py, in its key's unit) as 'worst (median)', times `scale`."""
    worst, median = (None if metric.get(k) is None else metric[k] * scale for k in ("max", "median"))
    return f"{num(worst, digits)} ({num(median, digits)})"


def _reused(c: CampaignResult) -> str:
    return f" ({c.reused} of its trials kept from an earlier run of the same campaign there)" if c.reused else ""


def _rerun(metric: dict) -> str:
    worst = metric.get("worst")
    return f"trial {worst['trial']}: `{worst['command']}`" if worst else "—"


def section_montecarlo(ctx: Context, w: Writer) -> None:
    """Fig. 21: the Monte Carlo campaign, Sec. 5.2's two sets of trials (`auvdock montecarlo`)."""
    if w.tables_wanted:
        table_montecarlo(ctx, w)
    w.figure(21, lambda: ctx.montecarlo.boxplots)


def table_montecarlo(ctx: Context, w: Writer) -> None:
    """Sec. 5.2: pass rate and worst errors per set, beside the paper's 200 of 200."""
    mc = ctx.montecarlo
    table = []
    for s in ("start", "dock"):
        st = mc.summary["sets"][s]
        k, n, m = st["docked"], st["done"], st["metrics"]
        pct = 100 * k / max(n, 1)
        rho, psi, cpu = m["drho_m"], m["dpsi_deg"], m["plan_cpu_max_s"]
        tol_m, tol_deg = TOLERANCE.position_m, TOLERANCE.heading_deg
        table += [
            [s, "docked (Eq. 67)", f"{PAPER_TRIALS} of {PAPER_TRIALS} (100%)", f"{k} of {n} ({pct:.1f}%)", f"{pct - 100:+.1f} pp"],
            [s, "Delta rho, m: worst (median)", f"<= {tol_m:g} (all docked)", _worst(rho, 3), _margin(rho.get("max"), tol_m, "m")],
            [s, "Delta psi, deg: worst (median)", f"<= {tol_deg:g} (all docked)", _worst(psi, 2), _margin(psi.get("max"), tol_deg, "deg")],
            [s, "plan CPU time, ms: largest (median)", "— (Fig. 21c, box plot only)", _worst(cpu, 1, scale=1e3), "—"],
            [s, "the worst Delta rho, re-run alone", "—", _rerun(rho), "—"],
        ]
    w.table(
        "montecarlo",
        f"Sec. 5.2's Monte Carlo trials: {ctx.sizes.trials} per set (the paper: {PAPER_TRIALS}), campaign seed {ctx.seed}",
        ["set", "quantity", "paper", "ours", "difference"],
        table,
        "the draws are the paper's (x, y, z, psi of the start or of the DS uniform within +-5 m, +-5 m, +-2 m, +-20 deg about Eq. 37; "
        "each hydrodynamic coefficient group within +-10%) on our vehicle and loop (Table 3's note); the paper shows box plots only. "
        f"The campaign's own report (summary.json, trials.jsonl and .parquet, figures, campaign.rrd) is in `{mc.out.name}/`{_reused(mc)}.",
    )


def section_online(ctx: Context, w: Writer) -> None:
    """Figs. 23-25 and Sec. 5.3: one online realisation and the success rate over seeds."""
    from . import figures as F

    _, log, plans = ctx.online
    sc = load_scenario("online")
    if w.tables_wanted:
        table_online(ctx, w)
    w.figure(23, lambda: F.fig_online_path(log, sc.problem, sc.dock))
    w.figure(24, lambda: F.fig_online_velocities(plans, sc.problem))
    w.figure(25, lambda: F.fig_online_controls(plans, sc.problem))


def _errors(summary: dict) -> str:
    """The kinds of error of a campaign's failed trials, counted (indices and penalties dropped)."""
    kinds: dict[str, int] = {}
    for r in summary["not_docked"]:
        if r["status"] == "failed":
            key = re.sub(r"\s*\[\d+\]|\s*\(penalty [^)]*\)", "", r["error"].split(";")[0]).strip()
            kinds[key] = kinds.get(key, 0) + 1
    return "; ".join(f"{v} x {k}" for k, v in sorted(kinds.items(), key=lambda kv: -kv[1])) or "none failed to start"


def _online_rows(result, plans: list) -> list[list]:
    """J of the first plan and of the first two updates beside the paper's, then the rest's range."""
    names = ("J, first plan", "J, 1st update", "J, 2nd update")
    rows = [[name, num(paper), num(tr.J, 3), diff(tr.J, paper)] for name, paper, (_, tr) in zip(names, PAPER_ONLINE_J, plans, strict=False)]
    later = [tr.J for _, tr in plans[len(names) :]]
    if later:
        rows.append([f"J, plans {len(names) + 1}-{len(plans)}", "—", f"{min(later):.3f} to {max(later):.3f}", "—"])
    stages = [p["relaxation"] for p in result.plans if p.get("flown") and p.get("relaxation", "none") != "none"]
    rows += [
        ["plans flown", "3", str(len(plans)), f"{len(plans) - 3:+d}"],
        ["plans flown on a relaxed problem (guidance/relaxation.py)", "—", ", ".join(stages) or "none", "—"],
        ["this realisation docked (Eq. 67)", "yes", "yes" if result.docked else "NO", "—"],
        ["Delta rho, m / Delta psi, deg", "— (within Eq. 67)", f"{result.drho_m:.3f} / {result.dpsi_deg:.2f}", "—"],
        ["smallest no-fly-zone clearance, m", "— (none entered)", num(result.min_clearance_m), "—"],
    ]
    return rows


def table_online(ctx: Context, w: Writer) -> None:
    """Sec. 5.3: J per plan and the realisation's figures beside the paper's; the success rate over seeds."""
    result, _, plans = ctx.online
    sc = load_scenario("online")
    seeds = ctx.online_campaign.summary
    k, n = seeds["docked"], seeds["done"]
    table = [
        *_online_rows(result, plans),
        [f"docked over seeds {ctx.seed}-{ctx.seed + n - 1}", "— (one realisation shown)", f"{k} of {n} ({100 * k / max(n, 1):.0f}%)", "—"],
        ["of those not docked: no plan to fly (the run could not start)", "—", f"{seeds['failed']} of {n - k}", "—"],
        ["the worst Delta rho over the seeds, re-run alone", "—", _rerun(seeds["sets"]["seeds"]["metrics"]["drho_m"]), "—"],
    ]
    if sc.usbl is None:
        raise RunError(f"{sc.path}: the online scenario has no [usbl] table")
    zones, period = len(sc.problem.obstacles), sc.usbl.period
    w.table(
        "online",
        f"Sec. 5.3: the online scenario (USBL fixes every {period:g} s, {zones} no-fly zones), realisation seed {ctx.seed}",
        ["quantity", "paper", "ours", "difference"],
        table,
        f"the scenario: the paper lists neither its no-fly zones nor its fix period (ours: {zones} zones placed by us about the route, "
        f"a fix every {period:g} s, so {len(plans)} plans in this realisation where the paper shows three), and J per update depends "
        "on where each fix puts the DS (the paper's moved farther each time); a re-plan that cannot be posed or solved leaves the "
        "plan in force: "
        + ("; ".join(p["status"] for p in result.plans if not p["flown"]) or "none in this realisation")
        + f". The seeds' campaign is in `{ctx.online_campaign.out.name}/`{_reused(ctx.online_campaign)}"
        + (f"; its summary.json lists each trial not docked with its error ({_errors(seeds)})." if n > k else "."),
    )


SECTIONS = (  # (title, section, the paper's figures it draws)
    ("Sec. 3.3: the LGLPS benchmark (7 and 10 states)", section_lglps, (4, 5, 6, 7, 8, 9, 10)),
    ("Sec. 4 and 5.1: IDVD beside both LGLPS solutions", section_idvd, (11, 12, 13, 14, 15)),
    ("Table 1 and Figs. 16-18: computational performance", section_benchmark, (16, 17, 18)),
    ("Table 2: open-loop propagation", section_open_loop, ()),
    ("Table 3 and Figs. 19-20: the closed-loop SITL run", section_closed_loop, (19, 20)),
    ("Sec. 5.2 and Fig. 21: Monte Carlo trials", section_montecarlo, (21,)),
    ("Sec. 5.3 and Figs. 23-25: online docking with USBL fixes", section_online, (23, 24, 25)),
)
FIGURES = tuple(n for *_, figs in SECTIONS for n in figs)


# ---------------------------------------------------------------------- provenance and the command
def _git(folder: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(folder), *args], capture_output=True, text=True, timeout=10, check=True).stdout.strip()


def provenance() -> list[str]:
    """Package version, git commit (when the package sits in a git checkout), machine."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        ours = version("auvdock")
    except PackageNotFoundError:
        from . import __version__ as ours
    here = Path(__file__).resolve().parent
    try:
        commit = _git(here, "rev-parse", "HEAD") + (" (with uncommitted changes)" if _git(here, "status", "--porcelain", "--untracked-files=no") else "")
    except (OSError, subprocess.SubprocessError):
        commit = "unknown (not a git checkout)"
    cpu = "unknown"
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines() if line.startswith("model name"))
    except (OSError, StopIteration):
        cpu = platform.processor() or cpu
    libs = []
    for lib in ("numpy", "scipy", "casadi", "mujoco", "matplotlib"):
        with contextlib.suppress(PackageNotFoundError):
            libs.append(f"{lib} {version(lib)}")
    return [
        f"- auvdock {ours}, git commit {commit}",
        f"- machine: {cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}; Python {platform.python_version()}; {', '.join(libs)}",
    ]


def _check(args) -> tuple[Sizes, dict[str, Campaign]]:
    """Every option, the campaigns and their folders, before any work."""
    if args.quick and args.tiny:
        raise OptionError("--tiny", "is the test's sizing; give --quick or --tiny, not both")
    if args.figure is not None and args.figure not in FIGURES:
        raise OptionError("--figure", f"the report draws the paper's Figs. {', '.join(map(str, FIGURES))}; got {args.figure}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise OptionError("--out", f"{out} exists and is not a folder")
    check_writable("--out", out / "report.md")
    sizes = SIZES["tiny" if args.tiny else "quick" if args.quick else "full"]
    with fields_as_options():
        check_workers(args.workers)
        scheduler_address(None, args.workers)  # --workers with DASK_SCHEDULER_ADDRESS set: refused now, not after minutes of work
        found = campaigns(sizes, args.seed, out)
        check_campaign_folders(found)
    return sizes, found


def command_line(args) -> str:
    size = " --quick" if args.quick else " --tiny" if args.tiny else ""
    return f"auvdock reproduce --out {args.out} --seed {args.seed}{size}"


def _header(args, ctx: Context, wall: float, cpu: float) -> list[str]:
    s = ctx.sizes
    what = {
        "full": "the full evaluation",
        "quick": "the quick evaluation (fewer repeats and trials than the paper; the same figures)",
        "tiny": "the test's sizes: a check that every piece runs, NOT a reproduction",
    }[s.name]
    pieces = "; ".join(f"{k} {v[0]:.1f} s" for k, v in ctx.timings.items())
    return [
        "# The paper's tables and figures, ours beside them",
        "",
        (
            "A reproduction of *IDVD-based trajectory generator for autonomous underwater docking operations* with `auvdock`: "
            "each table gives the paper's figure, ours and their ratio or difference, with a line on what differs and why; "
            "each figure carries the paper's number and the command that regenerates it alone."
        ),
        "",
        (
            f"- command: `{command_line(args)}` ({what}): {s.repeat} solve(s) per Table 1 cell at N = "
            f"{', '.join(map(str, s.node_counts))}; {s.trials} Monte Carlo trials per set; {s.online_seeds} online seeds"
        ),
        *provenance(),
        f"- run time: {wall:.0f} s wall ({wall / 60:.1f} min), {cpu:.0f} s CPU in this process (the campaigns' workers apart); by piece (wall): {pieces}",
        "- timings aside (solve times, run time), the same command writes the same numbers.",
        "",
        "## Errata and decisions",
        "",
        "The paper's equations as we read them; where it is wrong or vague we decided (from `guidance/errata.py`):",
        "",
        *errata(),
        "",
    ]


def _publish(staging: Path, out: Path) -> list[str]:
    """Move every file of the staging folder (report.md, report.json, the figures: the
    files this command names as its output) into `out`, each replacing its namesake."""
    out.mkdir(parents=True, exist_ok=True)
    moved = []
    for item in sorted(staging.iterdir()):
        os.replace(item, out / item.name)
        moved.append(item.name)
    return moved


def _anchor(out: Path) -> Path:
    """The nearest existing folder at or above `out`: the staging folder goes there."""
    p = out if out.exists() else out.parent
    while not p.exists():
        p = p.parent
    return p


def cmd_reproduce(args) -> int:
    sizes, found = _check(args)
    out = Path(args.out)
    staging = Path(tempfile.mkdtemp(prefix=".auvdock-reproduce-", dir=_anchor(out.resolve())))
    try:
        wall0, cpu0 = time.perf_counter(), time.process_time()
        ctx = Context(sizes, args.seed, args.workers, found)
        writer = Writer(staging, None if args.figure is None else {args.figure}, command_line(args))
        for title, section, figs in SECTIONS:
            if args.figure is not None and args.figure not in figs:
                continue
            start = time.perf_counter()
            writer.text(f"## {title}")
            section(ctx, writer)
            print(f"reproduce: {title}: {time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True)
        if args.figure is None:
            wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
            (staging / "report.md").write_text("\n".join(_header(args, ctx, wall, cpu) + writer.lines))
            meta = {"command": command_line(args), "sizes": sizes.__dict__, "seed": args.seed, "wall_s": wall}
            meta |= {"figures": writer.figures, "tables": writer.tables}
            (staging / "report.json").write_text(json.dumps(meta, indent=1))
        moved = _publish(staging, out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    print(f"written {out}/: {', '.join(m for m in moved if m.endswith(('.md', '.png')))}")
    return 0
