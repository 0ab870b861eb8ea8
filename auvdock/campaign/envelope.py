"""A sweep's operating envelope (auvdock/campaign/sweep.py), from its rows: the success rate
(docked per Eq. 67) at every grid point with Wilson's 95% interval (auvdock/stats.py),
written to DIR/envelope.json and drawn as DIR/envelope.png: for one key a curve with its
intervals, for two a heatmap (the first key across, the second up, each cell's docked
count written in it); the scenario's own value of each key (the paper's operating point for
the built-in scenarios) marked.
"""

from __future__ import annotations

import json

import numpy as np

from ..files import atomic_path
from ..stats import wilson
from .sweep import nominal, points

FILES = ("envelope.json", "envelope.png")  # what a sweep adds to its campaign's folder


def envelope(campaign, rows: list[dict]) -> dict:
    """Per grid point: the keys' values, runs, docked, rate and its interval."""
    out = []
    for i, values in enumerate(points(campaign.sweep)):
        mine = [r for r in rows if r.get("point") == i]
        docked = sum(bool(r["docked"]) for r in mine)
        lo, hi = wilson(docked, len(mine))
        rate = docked / len(mine) if mine else None
        out.append(
            {
                "point": i,
                **{a.key: v for a, v in zip(campaign.sweep, values, strict=True)},
                "runs": len(mine),
                "docked": docked,
                "rate": rate,
                "low": lo,
                "high": hi,
            }
        )
    operating = {a.key: nominal(campaign.tables, a.key) for a in campaign.sweep}
    return {"keys": [a.key for a in campaign.sweep], "seeds": campaign.trials, "operating_point": operating, "points": out}


def _curve(ax, env: dict) -> None:
    key = env["keys"][0]
    pts = [p for p in env["points"] if p["runs"]]
    x = np.array([p[key] for p in pts])
    rate = np.array([p["rate"] for p in pts])
    ax.fill_between(x, [p["low"] for p in pts], [p["high"] for p in pts], alpha=0.25, label="Wilson 95%")
    ax.plot(x, rate, "o-", label=f"docked share ({env['seeds']} seeds a point)")
    ax.set_xlabel(key)
    ax.set_ylabel("success rate (Eq. 67)")
    ax.set_ylim(-0.02, 1.02)
    op = env["operating_point"][key]
    if op is not None:
        ax.axvline(op, color="tab:red", ls="--", lw=1, label=f"operating point {op:g}")
    ax.legend(fontsize=8)


def _heatmap(fig, ax, env: dict, axes) -> None:
    kx, ky = env["keys"]
    xs, ys = axes[0].values, axes[1].values
    grid = np.full((len(ys), len(xs)), np.nan)
    for p in env["points"]:
        i, j = divmod(p["point"], len(ys))
        grid[j, i] = np.nan if p["rate"] is None else p["rate"]
        if p["runs"]:
            ax.text(xs[i], ys[j], f"{p['docked']}/{p['runs']}", ha="center", va="center", fontsize=7)
    dx = (xs[-1] - xs[0]) / (len(xs) - 1) / 2
    dy = (ys[-1] - ys[0]) / (len(ys) - 1) / 2
    img = ax.imshow(grid, origin="lower", extent=(xs[0] - dx, xs[-1] + dx, ys[0] - dy, ys[-1] + dy), aspect="auto", vmin=0, vmax=1, cmap="RdYlGn")
    fig.colorbar(img, ax=ax, label="success rate (Eq. 67)")
    op = env["operating_point"]
    if op[kx] is not None and op[ky] is not None:
        ax.plot(op[kx], op[ky], marker="*", ms=16, color="k", mfc="none", mew=1.5, ls="none", label="operating point")
        ax.legend(fontsize=8, loc="upper right")
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)


def write_envelope(campaign, rows: list[dict]) -> list[str]:
    """Write envelope.json and envelope.png; return their names."""
    from matplotlib.figure import Figure

    env = envelope(campaign, rows)
    with atomic_path(campaign.out / FILES[0]) as tmp:
        tmp.write_text(json.dumps(env, indent=1))
    fig = Figure(figsize=(7.5, 5.5), layout="constrained")
    ax = fig.subplots()
    if len(env["keys"]) == 1:
        _curve(ax, env)
    else:
        _heatmap(fig, ax, env, campaign.sweep)
    ax.set_title(f"{campaign.name}: operating envelope, {campaign.trials} seeds at each of {len(env['points'])} points", fontsize=10)
    with atomic_path(campaign.out / FILES[1]) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    return list(FILES)
