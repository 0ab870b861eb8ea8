"""The report's sections: each of the paper's tables beside ours (their ratio or difference
and a line on what differs and why) and each of its figures drawn from our data
(auvdock/reproduce/evaluation.py); `SECTIONS` is their order, `FIGURES` the paper's
figure numbers they draw."""

from __future__ import annotations

import re

from ..campaign import CampaignResult
from ..errors import RunError
from ..guidance.propagate import propagate
from ..guidance.trajectory import Trajectory
from ..scenarios import load_scenario
from ..sim.dock import TOLERANCE
from .evaluation import BENCHMARKS, METHODS, NODES, Context, thruster_wrench
from .paper import PAPER_CPU, PAPER_J_GAP, PAPER_NODES, PAPER_ONLINE_J, PAPER_OPEN_LOOP, PAPER_SITL, PAPER_TRIALS
from .writer import Writer, diff, num, ratio

TABLE1_HEADER = [
    *("method", "N", "paper, ms", "ours, ms", "ours / paper", "paper, x IDVD", "ours, x IDVD", "ours / paper (x IDVD)"),
    *("J (own quadrature)", "J (dense PCHIP)", "status"),
]
TABLE3_HEADER = [
    *("method", "paper Delta rho, m", "ours, m", "ours / paper", "paper Delta psi, deg", "ours, deg", "ours / paper"),
    *("docked (Eq. 67)", "thruster saturation"),
]


def section_lglps(ctx: Context, w: Writer) -> None:
    """Sec. 3.3: the 7- and 10-state LGLPS solutions, their co-states and Hamiltonians."""
    from .. import figures as F

    sol, sc = ctx.solutions, ctx.offline
    p, l7, l10 = sc.problem, sol["lglps7"], sol["lglps10"]
    w.text(
        f"Both solved with IPOPT (CasADi, exact sparse derivatives) on {ctx.sizes.nodes} LGL nodes, started from "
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
    """Sec. 4 / 5.1: the IDVD solution beside both LGLPS solutions at the references' node count (the paper's 50)."""
    from .. import figures as F

    sol, sc = ctx.solutions, ctx.offline
    p = sc.problem
    trajs = [sol[m] for m in BENCHMARKS]
    if w.tables_wanted:
        table_j(sol, ctx.sizes.nodes, w)
    w.figure(11, lambda: F.fig_paths_3d(trajs, p, sc.dock))
    w.figure(12, lambda: F.fig_velocities(trajs, p))
    w.figure(13, lambda: F.fig_controls(trajs, p))
    w.figure(14, lambda: F.fig_accelerations(trajs, p))
    w.figure(15, lambda: F.fig_speed_factor(sol["idvd"]))


def table_j(sol: dict[str, Trajectory], nodes: int, w: Writer) -> None:
    """J at `nodes` (the paper's 50) beside the paper's one figure of it (IDVD about 24% above the 10-state J)."""
    gap10, gap7 = sol["idvd"].J / sol["lglps10"].J - 1.0, sol["idvd"].J / sol["lglps7"].J - 1.0
    w.table(
        f"J_{nodes}",
        f"J (Eq. 16) at {nodes} nodes, each method's own quadrature",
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
    from .. import figures as F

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
    """Table 3 and Figs. 19-20: the references (the paper's 50 nodes) flown in the SITL loop."""
    from .. import figures as F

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
        f"Table 3: arrival errors of the {ctx.sizes.nodes}-node references in the SITL loop (6-DOF vehicle, estimator noise seed {ctx.seed})",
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


def _summary(c: CampaignResult) -> dict:
    """A finished campaign's summary.json (evaluation.campaign raises for a campaign without one)."""
    assert c.summary is not None
    return c.summary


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
        st = _summary(mc)["sets"][s]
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
    from .. import figures as F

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
    seeds = _summary(ctx.online_campaign)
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
