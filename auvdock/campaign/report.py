"""The report of a Monte Carlo campaign (auvdock/campaign/), written from its rows:

- the summary: the pass rate per Eq. (67) (Delta-rho <= 0.6 m and Delta-psi <= 9 deg at T,
  the tolerances of models/docking_station.toml), and per set the box-plot figures of
  Delta-rho, Delta-psi and the plan CPU time (median, quartiles, whiskers, max, the worst
  trial with its command line), printed as a table and written to DIR/summary.json;
- DIR/trials.parquet: the rows of trials.jsonl, ordered by trial;
- the capture (sim/terminal.py): how many captured, the count of each outcome, how many
  dock by Eq. (67) but are not captured and the reverse, captures over the latch's speed
  limit or the structure's force limit, and per set the box-plot figures of the speed at
  the first contact, of the capture time after T and of the speed at the latch;
- the USBL's pings, fixes, losses by cause, outliers and the filter's outcomes summed over
  the trials, the re-plans on bad fixes, and the fault trials' verdicts
  (auvdock/campaign/failure_counts.py);
- PNG figures (matplotlib's Agg canvas, no display): fig21_boxplots.png (the paper's
  Fig. 21: final position error, final heading error, computational effectiveness),
  capture_boxplots.png (speed at first contact, capture time after T, speed at the latch),
  drho_dpsi.png (Delta-rho against Delta-psi with the Eq. 67 box), paths_plan.png (every
  trial's path in plan view);
- DIR/campaign.rrd: every trial's path in one 3D scene (Rerun);
- a sweep's envelope.json and envelope.png (auvdock/campaign/envelope.py).

The whiskers are Tukey's (the furthest value within 1.5 IQR of the quartiles), as
matplotlib draws them; the quartiles are numpy's linear percentiles. The plan CPU time of
a trial is its largest plan's (the only plan offline; the slowest re-plan online). Every
file is written to a temporary name and renamed when whole.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from ..files import atomic_path
from ..sim.dock import TOLERANCE
from .failure_counts import fault_summary, summary_lines, usbl_summary

METRICS = (  # column (summary.json keeps its unit, the key's), label, unit shown, scale to it
    ("drho_m", "delta rho", "m", 1.0),
    ("dpsi_deg", "delta psi", "deg", 1.0),
    ("plan_cpu_max_s", "plan CPU", "ms", 1e3),
)
CAPTURE_METRICS = (  # column, label, unit, scale
    ("first_contact_speed_m_s", "speed at 1st contact", "m/s", 1.0),
    ("capture_time_s", "capture time after T", "s", 1.0),
    ("latch_speed_m_s", "speed at the latch", "m/s", 1.0),
)
FIGURES = ("fig21_boxplots.png", "capture_boxplots.png", "drho_dpsi.png", "paths_plan.png")
GREEN, RED = (60, 200, 90), (230, 50, 50)


def box_stats(values) -> dict:
    """Median, quartiles, Tukey whiskers, min and max of the finite values."""
    v = np.sort(np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float))
    if not len(v):
        return {"n": 0}
    q1, med, q3 = (float(q) for q in np.percentile(v, [25, 50, 75]))
    iqr = q3 - q1
    lo, hi = float(v[v >= q1 - 1.5 * iqr][0]), float(v[v <= q3 + 1.5 * iqr][-1])
    return {"n": len(v), "median": med, "q1": q1, "q3": q3, "whisker_low": lo, "whisker_high": hi, "min": float(v[0]), "max": float(v[-1])}


def _worst(rows: list[dict], key: str) -> dict | None:
    """The largest value (a non-finite one, stored as null, is the worst of all)."""
    ran = [r for r in rows if r["status"] == "ok"]
    if not ran:
        return None
    worst = max(ran, key=lambda r: math.inf if r[key] is None else r[key])
    return {"trial": worst["trial"], "value": worst[key], "command": worst["command"]}


def summarize(campaign, total: int, rows: list[dict], wall_s: float) -> dict:
    """The campaign's summary (summary.json): every figure in the unit its key names
    (plan_cpu_max_s in seconds; the table and the figures show milliseconds)."""
    sets = {}
    for name in campaign.sets():
        mine = [r for r in rows if r["set"] == name]
        metrics = {}
        for key, *_ in METRICS + CAPTURE_METRICS:
            stats = box_stats([r[key] for r in mine if r.get(key) is not None])
            metrics[key] = {**stats, "worst": _worst(mine, key)}
        sets[name] = {
            "trials": campaign.set_size(name),
            "done": len(mine),
            "docked": sum(bool(r["docked"]) for r in mine),
            "captured": sum(bool(r.get("captured")) for r in mine),
            "failed": sum(r["status"] == "failed" for r in mine),
            "metrics": metrics,
        }
    docked = sum(bool(r["docked"]) for r in rows)
    misses = [r for r in sorted(rows, key=lambda r: r["trial"]) if not r["docked"]]
    return {
        "scenario": campaign.scenario,
        "set": campaign.set,
        "seed": campaign.seed,
        "hydro": campaign.hydro,
        "ranges": campaign.ranges,
        "trials": total,
        "done": len(rows),
        "docked": docked,
        "failed": sum(r["status"] == "failed" for r in rows),
        "pass_rate": docked / len(rows) if rows else None,
        "tolerance": {"drho_m": TOLERANCE.position_m, "dpsi_deg": TOLERANCE.heading_deg},
        **capture_summary(rows),
        "usbl": usbl_summary(rows),
        "faults": fault_summary(rows),
        "sets": sets,
        "not_docked": [{k: r[k] for k in ("trial", "set", "index", "status", "error", "ended", "message", "drho_m", "dpsi_deg", "command")} for r in misses],
        "wall_time_s": wall_s,
        "trial_wall_time_s": sum(r["wall_time_s"] for r in rows if r.get("wall_time_s") is not None),
    }


def capture_summary(rows: list[dict]) -> dict:
    """The capture figures of the rows: captured, each outcome's count, Eq. (67) against
    capture both ways, and the captures beyond the latch's or the structure's limit."""
    from ..sim.dock import Capture

    limits = Capture()
    captured = [r for r in rows if r.get("captured")]
    outcomes: dict[str, int] = {}
    for r in rows:
        outcomes[str(r.get("outcome"))] = outcomes.get(str(r.get("outcome")), 0) + 1
    return {
        "captured": len(captured),
        "capture_rate": len(captured) / len(rows) if rows else None,
        "outcomes": dict(sorted(outcomes.items())),
        "docked_not_captured": [r["trial"] for r in rows if r["docked"] and not r.get("captured")],
        "captured_not_docked": [r["trial"] for r in captured if not r["docked"]],
        "limits": {"speed_max_m_s": limits.speed_max, "force_max_N": limits.force_max},
        "captured_over_speed": [r["trial"] for r in captured if (r.get("first_contact_speed_m_s") or 0.0) > limits.speed_max],
        "captured_over_force": [r["trial"] for r in captured if (r.get("peak_contact_force_N") or 0.0) > limits.force_max],
        "peak_contact_force_N": box_stats([r.get("peak_contact_force_N") for r in rows if r.get("dock_contacts")]),
    }


def _num(v, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


_COLUMNS = (("median", 9), ("q1", 9), ("q3", 9), ("whisker_low", 10), ("whisker_high", 10), ("max", 9))


def summary_table(summary: dict) -> str:
    """The summary as the table `auvdock montecarlo` prints."""
    done, docked = summary["done"], summary["docked"]
    tol = summary["tolerance"]
    rate = f" ({100 * docked / done:.1f}%)" if done else ""
    progress = f"{done} of {summary['trials']} trials done ({summary['failed']} failed)"
    lines = [
        f"campaign  {summary['scenario']}   set {summary['set']}   seed {summary['seed']}   hydro {summary['hydro']:g}   {progress}",
        f"docked    {docked} of {done}{rate} per Eq. (67): drho <= {tol['drho_m']:g} m and dpsi <= {tol['dpsi_deg']:g} deg",
        "",
        f"{'set':<7}{'docked':>9}  {'metric':<16}{'median':>9}{'q1':>9}{'q3':>9}{'whisk lo':>10}{'whisk hi':>10}{'max':>9}  worst",
    ]
    worst_lines = []
    for name, s in summary["sets"].items():
        head = f"{name:<7}{s['docked']:>4}/{s['done']:<4}"
        for key, label, unit, scale in METRICS:
            m = s["metrics"][key]
            cells = "".join(f"{_num(None if m.get(c) is None else m[c] * scale, '.3f'):>{w}}" for c, w in _COLUMNS)
            w = m["worst"]
            lines.append(f"{head}  {label + ' (' + unit + ')':<16}{cells}  {'-' if w is None else 'trial ' + str(w['trial'])}")
            head = " " * len(head)
            if w is not None and key != "plan_cpu_max_s":
                value = "non-finite" if w["value"] is None else f"{w['value'] * scale:.3f} {unit}"
                worst_lines.append(f"  {name} worst {label}: trial {w['trial']}, {value}: {w['command']}")
    failures = summary_lines(summary)
    lines += ["", *_capture_lines(summary), *(["", *failures] if failures else []), "", "worst trials (re-run alone with):", *worst_lines]
    if summary["not_docked"]:
        lines += ["", "not docked:"]
        for r in summary["not_docked"]:
            why = r["error"] if r["status"] == "failed" else f"{r['ended']}, drho {_num(r['drho_m'], '.3f')} m, dpsi {_num(r['dpsi_deg'], '.2f')} deg"
            lines.append(f"  trial {r['trial']} ({r['set']} {r['index']}): {why}: {r['command']}")
    wall = f"wall time {summary['wall_time_s']:.1f} s from this invocation's start to its report"
    lines.append(f"\n{wall}; the trials' own wall time {summary['trial_wall_time_s']:.1f} s in all")
    return "\n".join(lines)


def _capture_lines(summary: dict) -> list[str]:
    """The capture part of the table (sim/terminal.py's outcomes)."""
    done, lim = summary["done"], summary["limits"]
    outcomes = ", ".join(f"{k} {v}" for k, v in summary["outcomes"].items())
    dnc, cnd = summary["docked_not_captured"], summary["captured_not_docked"]
    lines = [
        f"captured  {summary['captured']} of {done} (outcomes: {outcomes})",
        f"          docked by Eq. (67) but not captured: {len(dnc)}{' (trials ' + ', '.join(map(str, dnc[:10])) + ')' if dnc else ''}; "
        f"captured but not docked: {len(cnd)}{' (trials ' + ', '.join(map(str, cnd[:10])) + ')' if cnd else ''}",
        f"          captures with the first contact over {lim['speed_max_m_s']:g} m/s: {len(summary['captured_over_speed'])}; "
        f"with a contact force over {lim['force_max_N']:g} N: {len(summary['captured_over_force'])}",
    ]
    for name, s in summary["sets"].items():
        for key, label, unit, _ in CAPTURE_METRICS:
            m = s["metrics"][key]
            cells = "".join(f"{_num(m.get(c), '.3f'):>{w}}" for c, w in _COLUMNS)
            lines.append(f"{name:<7}{s['captured']:>4}/{s['done']:<4}  {label + ' (' + unit + ')':<27}{cells}  (n = {m['n']})")
    return lines


def _table_rows(rows: list[dict]) -> list[dict]:
    columns = list(dict.fromkeys(k for r in rows for k in r))
    return [{k: r.get(k) for k in columns} for r in sorted(rows, key=lambda r: r["trial"])]


def write_parquet(path: Path, rows: list[dict]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    with atomic_path(path) as tmp:
        pq.write_table(pa.Table.from_pylist(_table_rows(rows)), tmp)


def _savefig(fig, path: Path) -> None:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)


def fig21_boxplots(path: Path, summary: dict, rows: list[dict]) -> None:
    """The paper's Fig. 21: (a) final position, (b) final heading errors, (c) plan CPU time."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4.2), layout="constrained")
    sets = list(summary["sets"])
    titles = ("(a) final position error", "(b) final heading error", "(c) computational effectiveness")
    for ax, (key, label, unit, scale), title, tol in zip(fig.subplots(1, 3), METRICS, titles, (TOLERANCE.position_m, TOLERANCE.heading_deg, None), strict=True):
        data = [[r[key] * scale for r in rows if r["set"] == s and r[key] is not None] or [math.nan] for s in sets]
        ax.boxplot(data, tick_labels=sets)
        if tol is not None:
            ax.axhline(tol, color="tab:red", ls="--", lw=1, label=f"Eq. (67): {tol:g} {unit}")
            ax.legend(loc="upper right", fontsize=8)
        ax.set_title(title, fontsize=10)
        ax.set_ylabel(f"{label} ({unit})")
    fig.suptitle(f"{summary['scenario']}: {summary['docked']} of {summary['done']} docked", fontsize=11)
    _savefig(fig, path)


def capture_boxplots(path: Path, summary: dict, rows: list[dict]) -> None:
    """Per set: the speed over ground at the first contact with the dock (trials that touched
    it), the capture time after T and the axial speed at the latch plane (captured trials),
    the latch's speed limit drawn."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4.2), layout="constrained")
    sets = list(summary["sets"])
    limits = (summary["limits"]["speed_max_m_s"], None, summary["limits"]["speed_max_m_s"])
    for ax, (key, label, unit, scale), limit in zip(fig.subplots(1, 3), CAPTURE_METRICS, limits, strict=True):
        data = [[r[key] * scale for r in rows if r["set"] == s and r.get(key) is not None] or [math.nan] for s in sets]
        ax.boxplot(data, tick_labels=sets)
        if limit is not None:
            ax.axhline(limit, color="tab:red", ls="--", lw=1, label=f"latch limit {limit:g} {unit}")
            ax.legend(loc="upper right", fontsize=8)
        ax.set_title(f"{label} (n = {sum(len(d) for d in data if not math.isnan(d[0]))})", fontsize=10)
        ax.set_ylabel(f"{label} ({unit})")
    fig.suptitle(f"{summary['scenario']}: {summary['captured']} of {summary['done']} captured", fontsize=11)
    _savefig(fig, path)


def scatter_drho_dpsi(path: Path, summary: dict, rows: list[dict]) -> None:
    """Delta-rho against Delta-psi, one colour a set, with the Eq. (67) box."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    fig = Figure(figsize=(6.4, 5), layout="constrained")
    ax = fig.subplots()
    ok = [r for r in rows if r["drho_m"] is not None and r["dpsi_deg"] is not None]
    for s in summary["sets"]:
        mine = [r for r in ok if r["set"] == s]
        ax.scatter([r["drho_m"] for r in mine], [r["dpsi_deg"] for r in mine], s=12, alpha=0.7, label=f"{s} ({len(mine)})")
    ax.add_patch(Rectangle((0, 0), TOLERANCE.position_m, TOLERANCE.heading_deg, fill=False, ls="--", color="tab:red", label="Eq. (67)"))
    ax.set_xlim(0, max([TOLERANCE.position_m * 1.1] + [r["drho_m"] * 1.05 for r in ok]))
    ax.set_ylim(0, max([TOLERANCE.heading_deg * 1.1] + [r["dpsi_deg"] * 1.05 for r in ok]))
    ax.set_xlabel("delta rho (m)")
    ax.set_ylabel("delta psi (deg)")
    ax.legend(fontsize=8)
    _savefig(fig, path)


def paths_plan(path: Path, campaign, rows: list[dict], paths: dict) -> None:
    """Every trial's path in plan view (x north up, y east right), green docked, red not."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    fig = Figure(figsize=(8, 6.5), layout="constrained")
    ax = fig.subplots()
    for r in rows:
        xyz = np.asarray(paths.get(r["trial"], []), dtype=float).reshape(-1, 3)
        if len(xyz):
            ax.plot(xyz[:, 1], xyz[:, 0], lw=0.6, alpha=0.6, color="tab:green" if r["docked"] else "tab:red")
    ax.scatter([r["start_y"] for r in rows], [r["start_x"] for r in rows], s=8, color="k", marker="o", label="starts")
    ax.scatter([r["dock_y"] for r in rows], [r["dock_x"] for r in rows], s=14, color="tab:blue", marker="v", label="docks")
    for ob in campaign.tables.get("obstacles", []):
        ax.add_patch(Circle((ob["y"], ob["x"]), ob["radius"], color="tab:red", alpha=0.3))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("y, east (m)")
    ax.set_ylabel("x, north (m)")
    ax.set_title(f"{campaign.scenario}: {len(rows)} trial paths (green docked, red not)", fontsize=10)
    ax.legend(fontsize=8)
    _savefig(fig, path)


def campaign_rrd(path: Path, campaign, rows: list[dict], paths: dict, summary: dict) -> None:
    """One 3D scene: every trial's path (green docked, red not), every DS pose, the zones."""
    import rerun as rr
    import rerun.blueprint as rrb

    from ..recording import rrd_bytes, save_rrd
    from ..sim.dock import Dock

    def draw(rec) -> None:
        rec.send_blueprint(rrb.Blueprint(rrb.Spatial3DView(origin="world", name="campaign"), collapse_panels=True))
        rec.log("world", rr.ViewCoordinates.FRD, static=True)  # NED: x north, y east, z down
        docks = dict.fromkeys((r["dock_x"], r["dock_y"], r["dock_z"], r["dock_psi_deg"]) for r in rows)
        for i, (x, y, z, psi) in enumerate(docks):
            rec.log(f"world/docks/{i}", rr.LineStrips3D(Dock((x, y, z), math.radians(psi)).funnel_strips(), colors=[[160, 160, 170]], radii=0.01), static=True)
        obstacles = campaign.tables.get("obstacles", [])
        if obstacles:
            zones = rr.Ellipsoids3D(centers=[[o["x"], o["y"], o["z"]] for o in obstacles], half_sizes=[[o["radius"]] * 3 for o in obstacles], colors=[RED])
            rec.log("world/no_fly_zones", zones, static=True)
        for r in rows:
            if paths.get(r["trial"]):
                colour = GREEN if r["docked"] else RED
                rec.log(f"world/trials/{r['set']}/trial_{r['trial']:04d}", rr.LineStrips3D([paths[r["trial"]]], colors=[colour], radii=0.02), static=True)
        rec.log(
            "summary", rr.TextDocument(json.dumps({k: v for k, v in summary.items() if k != "wall_time_s"}, indent=1), media_type="text/plain"), static=True
        )

    save_rrd(path, rrd_bytes("auvdock_campaign", draw))


def write_report(campaign, trials: list, rows: list[dict], paths: dict, started: float, figures: bool = True) -> dict:
    """Write trials.parquet, the figures and campaign.rrd (unless `figures` is False: a
    report cut short, e.g. by Ctrl-C, that `write_figures` finishes later), then
    summary.json, whose wall_time_s runs from `started` (time.perf_counter) to it; return
    the summary."""
    out = campaign.out
    summary = summarize(campaign, len(trials), rows, 0.0)
    files = ["summary.json", "trials.jsonl"] if rows else ["summary.json"]
    if rows:
        write_parquet(out / "trials.parquet", rows)
        files.append("trials.parquet")
        if figures:
            files += write_figures(campaign, summary, rows, paths)
    summary["files"] = [str(out / f) for f in files]
    summary["wall_time_s"] = time.perf_counter() - started
    with atomic_path(out / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=1))
    return summary


def write_figures(campaign, summary: dict, rows: list[dict], paths: dict) -> list[str]:
    """The PNG figures and campaign.rrd; returns their names."""
    out = campaign.out
    fig21_boxplots(out / "fig21_boxplots.png", summary, rows)
    capture_boxplots(out / "capture_boxplots.png", summary, rows)
    scatter_drho_dpsi(out / "drho_dpsi.png", summary, rows)
    paths_plan(out / "paths_plan.png", campaign, rows, paths)
    campaign_rrd(out / "campaign.rrd", campaign, rows, paths, summary)
    if not campaign.sweep:
        return [*FIGURES, "campaign.rrd"]
    from .envelope import write_envelope

    return [*FIGURES, "campaign.rrd", *write_envelope(campaign, rows)]
