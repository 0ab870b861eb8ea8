"""The benchmark's report, written from its scores (auvdock/benchmark/scores.py):

- DIR/benchmark.md: the suite (version, conditions, seeds), a table of success rates with
  their Wilson intervals (a row a condition, the planners side by side), then every score,
  each planner's row beside the others' under its condition, with the command that re-runs it;
- DIR/scores.parquet and DIR/scores.json: one row a planner and condition;
- DIR/success.png: the success rates as bars with their intervals; DIR/boxplots.png:
  Delta-rho and Delta-psi per condition, one box a planner.
Every file is written to a temporary name and renamed when whole.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..files import atomic_path
from ..sim.dock import TOLERANCE
from .suite import SUITE_VERSION

FILES = ("benchmark.md", "scores.parquet", "scores.json", "success.png", "boxplots.png")
DETAIL = (  # column, header, format, scale
    ("success_rate", "success", ".0%", 1.0),
    ("capture_rate", "capture", ".0%", 1.0),
    ("drho_median_m", "drho med (m)", ".3f", 1.0),
    ("drho_p95_m", "drho p95 (m)", ".3f", 1.0),
    ("dpsi_median_deg", "dpsi med (deg)", ".2f", 1.0),
    ("dpsi_p95_deg", "dpsi p95 (deg)", ".2f", 1.0),
    ("control_energy_median", "energy (N^2 s)", ".0f", 1.0),
    ("saturation_median", "saturation", ".1%", 1.0),
    ("plan_cpu_median_s", "plan CPU med (ms)", ".1f", 1e3),
    ("plan_cpu_p99_s", "plan CPU p99 (ms)", ".1f", 1e3),
    ("replan_cpu_median_s", "re-plan CPU med (ms)", ".1f", 1e3),
    ("replan_cpu_p99_s", "re-plan CPU p99 (ms)", ".1f", 1e3),
    ("min_clearance_m", "min clearance (m)", ".2f", 1.0),
)


def _cell(value, fmt: str, scale: float) -> str:
    return "-" if value is None else format(value * scale, fmt)


def _interval(s: dict) -> str:
    return f"{s['docked']}/{s['runs']} [{100 * s['success_low']:.0f}, {100 * s['success_high']:.0f}]%"


def markdown(bench, scores: list[dict]) -> str:
    by = {(s["condition"], s["planner"]): s for s in scores}
    conds = [c for c in bench.conditions if any((c.name, p) in by for p in bench.planners)]
    lines = [
        f"# auvdock benchmark, suite v{SUITE_VERSION} ({bench.suite}, {bench.seeds} seeds per condition: trial k flies seed k)",
        "",
        f"Success: docked per Eq. (67) (Delta-rho <= {TOLERANCE.position_m:g} m and Delta-psi <= {TOLERANCE.heading_deg:g} deg at T), "
        "with Wilson's 95% interval. CPU figures are process time and depend on the host; the rest is the same on every run of these seeds.",
        "",
        "## Success rates",
        "",
        "| condition | scenario, draws | " + " | ".join(bench.planners) + " |",
        "|---|---|" + "---|" * len(bench.planners),
    ]
    for c in conds:
        cells = [_interval(by[(c.name, p)]) if (c.name, p) in by else "-" for p in bench.planners]
        lines.append(f"| {c.name} | {c.scenario}, {c.set}: {c.summary} | " + " | ".join(cells) + " |")
    lines += ["", "## Every score", "", "| condition | planner | " + " | ".join(h for _, h, _, _ in DETAIL) + " | re-run alone |"]
    lines.append("|---|---|" + "---|" * (len(DETAIL) + 1))
    for c in conds:
        for p in bench.planners:
            s = by.get((c.name, p))
            if s is not None:
                cells = [_cell(s[k], f, m) for k, _, f, m in DETAIL]
                lines.append(f"| {c.name} | {p} | " + " | ".join(cells) + f" | `{s['command']}` |")
    lines += ["", "Each campaign's trials (and the `auvdock run` command of each) are in its folder, `campaigns/PLANNER/CONDITION/trials.parquet`."]
    return "\n".join(lines) + "\n"


def _savefig(fig, path: Path) -> None:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)


def success_plot(path: Path, bench, scores: list[dict]) -> None:
    """Grouped bars: a group a condition, a bar a planner, Wilson 95% intervals."""
    from matplotlib.figure import Figure

    conds = list(dict.fromkeys(s["condition"] for s in scores))
    fig = Figure(figsize=(max(6.0, 1.1 * len(conds) * max(1, len(bench.planners)) ** 0.5 + 2), 4.4), layout="constrained")
    ax = fig.subplots()
    width = 0.8 / max(1, len(bench.planners))
    for j, p in enumerate(bench.planners):
        mine = {s["condition"]: s for s in scores if s["planner"] == p}
        xs = [i - 0.4 + width * (j + 0.5) for i, c in enumerate(conds) if c in mine]
        rate = [mine[c]["success_rate"] or 0.0 for c in conds if c in mine]
        err = [[r - mine[c]["success_low"] for r, c in zip(rate, [c for c in conds if c in mine], strict=True)],
               [mine[c]["success_high"] - r for r, c in zip(rate, [c for c in conds if c in mine], strict=True)]]  # fmt: skip
        ax.bar(xs, rate, width, yerr=err, capsize=3, label=p)
    ax.set_xticks(range(len(conds)), conds, rotation=30, ha="right")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate (Eq. 67), Wilson 95%")
    ax.set_title(f"auvdock benchmark v{SUITE_VERSION}, {bench.seeds} seeds per condition", fontsize=10)
    ax.legend(fontsize=8)
    _savefig(fig, path)


def box_plots(path: Path, bench, results: dict) -> None:
    """Delta-rho (top) and Delta-psi (bottom) per condition, a box a planner, Eq. 67's lines."""
    from matplotlib.figure import Figure

    conds = list(dict.fromkeys(c for _, c in results))
    fig = Figure(figsize=(max(7.0, 0.9 * len(conds) * len(bench.planners) + 2), 7), layout="constrained")
    width = 0.8 / max(1, len(bench.planners))
    for ax, key, label, tol in zip(
        fig.subplots(2, 1), ("drho_m", "dpsi_deg"), ("delta rho (m)", "delta psi (deg)"), (TOLERANCE.position_m, TOLERANCE.heading_deg), strict=True
    ):
        for j, p in enumerate(bench.planners):
            data, pos = [], []
            for i, c in enumerate(conds):
                if (p, c) in results:
                    values = [r[key] for r in results[(p, c)].rows if r[key] is not None and math.isfinite(r[key])]
                    data.append(values or [math.nan])
                    pos.append(i - 0.4 + width * (j + 0.5))
            if data:
                box = ax.boxplot(data, positions=pos, widths=0.9 * width, patch_artist=True, manage_ticks=False)
                for patch in box["boxes"]:
                    patch.set_facecolor(f"C{j}")
                ax.plot([], [], color=f"C{j}", lw=6, label=p)
        ax.axhline(tol, color="tab:red", ls="--", lw=1, label=f"Eq. (67): {tol:g}")
        ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.set_xticks(range(len(conds)), conds, rotation=30, ha="right")
        ax.legend(fontsize=8, loc="upper left")
    _savefig(fig, path)


def write_report(bench, scores: list[dict], results: dict) -> tuple[Path, ...]:
    """Write FILES into the benchmark's folder; return their paths."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = bench.out
    with atomic_path(out / "benchmark.md") as tmp:
        tmp.write_text(markdown(bench, scores))
    with atomic_path(out / "scores.parquet") as tmp:
        pq.write_table(pa.Table.from_pylist(scores), tmp)
    record = {"suite_version": SUITE_VERSION, "suite": bench.suite, "seeds": bench.seeds, "planners": list(bench.planners), "scores": scores}
    with atomic_path(out / "scores.json") as tmp:
        tmp.write_text(json.dumps(record, indent=1, allow_nan=False))
    if scores:
        success_plot(out / FILES[3], bench, scores)
        box_plots(out / FILES[4], bench, results)
    return tuple(out / f for f in (FILES if scores else FILES[:3]))
