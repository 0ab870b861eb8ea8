"""The paper's figures as matplotlib figures (on Agg canvases, written as PNG by `auvdock reproduce`).

Every function takes plain results (trajectories, the problem, the DS, run logs, campaign
rows) and returns a `Figure`; none solves or simulates anything. Conventions:

- one colour per method in every figure (`STYLE`), the paper's units (m, m/s, deg, deg/s,
  N, N m), and bounds (Eqs. 13-14, 25, 67) drawn as grey dashed lines;
- NED: x north, y east, z depth (the 3D axes point depth down); plan views are x against
  y at equal scale;
- the DS funnel (`Dock.funnel_strips`, from models/docking_station.toml) and the
  no-fly zones (Eq. 15; dashed: inflated by the vehicle's margin) are drawn to scale. In
  3D the depth axis is exaggerated (`DEPTH_EXAGGERATION`, said on the axis), so spheres
  look flattened there; plan views are true to scale.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .guidance.problem import Problem
from .guidance.trajectory import Trajectory
from .sim.dock import TOLERANCE, Dock

STYLE = {  # method -> (label, colour), the same in every figure
    "idvd": ("IDVD", "#1f77b4"),
    "idvd-rate": ("IDVD with rate bound", "#17becf"),
    "lglps7": ("7-state LGLPS", "#d62728"),
    "lglps10": ("10-state LGLPS", "#2ca02c"),
    "baseline": ("Hermite baseline", "#8c564b"),
    "propagated": ("open loop (RK4)", "#9467bd"),
    "sitl": ("SITL (6-DOF)", "#ff7f0e"),
    "guess": ("initial guess (IDVD)", "#7f7f7f"),
}
BOUND: dict[str, Any] = {"color": "0.45", "linestyle": "--", "linewidth": 1.0}
NFZ_COLOUR = "#e377c2"
DEPTH_EXAGGERATION = 3.0
DPI = 110


def label(key: str) -> str:
    return STYLE.get(key, (key, "k"))[0]


def colour(key: str) -> str:
    return STYLE.get(key, (key, "k"))[1]


# ---------------------------------------------------------------------- scene pieces
def draw_dock(ax, dock: Dock, three_d: bool) -> None:
    """The DS funnel to scale (its rods and mouth ring, `Dock.funnel_strips`), a marker at the DS position."""
    for strip in dock.funnel_strips():
        ax.plot(*(strip.T if three_d else strip[:, :2].T), color="k", linewidth=0.6)
    ax.plot(*(dock.position if three_d else dock.position[:2]), marker="v", color="k", linestyle="none", label="DS (funnel to scale)")


def draw_obstacles(ax, problem: Problem, three_d: bool) -> None:
    """No-fly zones (Eq. 15) to scale; in plan view also the margin the planner keeps (dashed)."""
    u, v = np.meshgrid(np.linspace(0, 2 * math.pi, 20), np.linspace(0, math.pi, 11))
    th = np.linspace(0, 2 * math.pi, 90)
    for i, ob in enumerate(problem.obstacles):
        (cx, cy, cz), R = ob.center, ob.radius
        lab = "no-fly zone" if i == 0 else None
        if three_d:
            ax.plot_surface(cx + R * np.cos(u) * np.sin(v), cy + R * np.sin(u) * np.sin(v), cz + R * np.cos(v), color=NFZ_COLOUR, alpha=0.3, linewidth=0)
            ax.plot([], [], color=NFZ_COLOUR, linewidth=6, alpha=0.5, label=lab)
        else:
            ax.fill(cx + R * np.cos(th), cy + R * np.sin(th), color=NFZ_COLOUR, alpha=0.35, label=lab)
            Rm = R + problem.vehicle_radius
            ax.plot(cx + Rm * np.cos(th), cy + Rm * np.sin(th), color=NFZ_COLOUR, linestyle="--", linewidth=0.8)


def draw_current(ax, problem: Problem, length: float = 4.0) -> None:
    """A few arrows of the constant current (c_x, c_y) across a plan view (the paper's Fig. 4a),
    each `length` m long on the plan's scale."""
    cx, cy = problem.current
    speed = math.hypot(cx, cy)
    if speed == 0:
        return
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    xs, ys = np.meshgrid(np.linspace(x0, x1, 8)[1:-1], np.linspace(y0, y1, 4)[1:-1])
    ax.quiver(xs, ys, np.full(xs.shape, cx), np.full(xs.shape, cy), angles="xy", scale_units="xy", scale=speed / length,
              color="#bcbd22", alpha=0.7, width=0.0025, label=f"current ({cx:g}, {cy:g}) m/s")  # fmt: skip


def scene_box(points: Sequence[np.ndarray], pad: float = 3.0) -> np.ndarray:
    """[[xmin, xmax], [ymin, ymax], [zmin, zmax]] around all the given (n, 3) point sets."""
    allp = np.vstack([np.asarray(p)[:, :3] for p in points])
    lo, hi = allp.min(axis=0) - pad, allp.max(axis=0) + pad
    return np.stack([lo, hi], axis=1)


def axes_3d(fig: Figure, pos, box: np.ndarray):
    """3D axes in NED with the depth pointing down, x and y at one scale, depth exaggerated."""
    ax = fig.add_subplot(pos, projection="3d")
    ax.set_xlim(*box[0])
    ax.set_ylim(*box[1])
    ax.set_zlim(box[2, 1], box[2, 0])  # depth down
    dx, dy, dz = np.ptp(box, axis=1)
    ax.set_box_aspect((dx, dy, dz * DEPTH_EXAGGERATION), zoom=1.35)
    ax.set_xlabel("x (north), m")
    ax.set_ylabel("y (east), m")
    ax.set_zlabel(f"depth z, m (x{DEPTH_EXAGGERATION:g})")
    ax.view_init(elev=25, azim=-115)
    return ax


def plan_axes(ax) -> None:
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (north), m")
    ax.set_ylabel("y (east), m")
    ax.grid(alpha=0.3)


def scene_3d(fig: Figure, pos, problem: Problem, dock: Dock, paths: dict):
    """A 3D view of named paths ((n, 3) arrays, keyed by STYLE key or label) with the DS and zones."""
    box = scene_box([*paths.values(), np.array([dock.position])])
    ax = axes_3d(fig, pos, box)
    for key, p in paths.items():
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color=colour(key), label=label(key), linewidth=1.6)
    draw_obstacles(ax, problem, True)
    draw_dock(ax, dock, True)
    ax.scatter(*problem.x0[:3], marker="o", color="k", s=25, label="start")
    ax.legend(loc="upper left", fontsize=8)
    return ax


def scene_plan(ax, problem: Problem, dock: Dock, paths: dict) -> None:
    """Plan view (x against y, one scale) of named paths with the DS funnel, the zones and the current."""
    for key, p in paths.items():
        ax.plot(p[:, 0], p[:, 1], color=colour(key), label=label(key), linewidth=1.4)
    draw_obstacles(ax, problem, False)
    draw_dock(ax, dock, False)
    ax.plot(*problem.x0[:2], "ko", label="start")
    plan_axes(ax)
    draw_current(ax, problem)
    ax.legend(fontsize=7)


# ---------------------------------------------------------------------- time histories
def figure(width: float, height: float) -> Figure:
    """A figure on its own Agg canvas (no pyplot: no global state, no display needed)."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def new_figure(rows: int, cols: int, height: float = 3.0, width: float = 11.0):
    fig = figure(width, height * rows)
    return fig, fig.subplots(rows, cols, squeeze=False).ravel()


def bounds(ax, value: float, symmetric: bool = True) -> None:
    ax.axhline(value, **BOUND)
    if symmetric:
        ax.axhline(-value, **BOUND)


def plot_velocities(axes, t: np.ndarray, states: np.ndarray, key: str, problem: Problem, shade: str | None = None, lab: str | None = None) -> None:
    """Surge and heave speeds (a), yaw and yaw rate (b) with the bound |r| <= r_max (Eq. 13)."""
    c = shade or colour(key)
    lab = lab or label(key)
    axes[0].plot(t, states[:, 4], color=c, label=f"u, {lab}")
    axes[0].plot(t, states[:, 5], color=c, linestyle=":", label=f"w, {lab}")
    axes[1].plot(t, np.degrees(np.unwrap(states[:, 3])), color=c, label=f"psi, {lab}")
    axes[2].plot(t, np.degrees(states[:, 6]), color=c, label=f"r, {lab}")
    axes[0].set_ylabel("u (solid), w (dotted), m/s")
    axes[1].set_ylabel("yaw psi, deg")
    axes[2].set_ylabel("yaw rate r, deg/s")


def plot_controls(axes, t: np.ndarray, controls: np.ndarray, key: str, problem: Problem, shade: str | None = None, lab: str | None = None) -> None:
    """T_u, T_w, T_r, one panel each, with the bounds (14)."""
    c = shade or colour(key)
    for i, name, unit in ((0, "T_u", "N"), (1, "T_w", "N"), (2, "T_r", "N m")):
        axes[i].plot(t, controls[:, i], color=c, label=lab or label(key))
        axes[i].set_ylabel(f"{name}, {unit}")


def control_bounds(axes, problem: Problem) -> None:
    lim = problem.limits
    for ax, b in zip(axes, (lim.Tu_max, lim.Tw_max, lim.Tr_max), strict=False):
        bounds(ax, b)


def finish(axes, xlabel: str = "t, s", legend: bool = True) -> None:
    for ax in axes:
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
        if legend and ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)


def coordinate_accelerations(traj: Trajectory, problem: Problem) -> np.ndarray:
    """x'', y'', z'' along a trajectory (N, 3) by Eq. (9) at every node: u_dot, w_dot from
    Eqs. (3)-(4) on the node's states and controls, x'' = u_dot cos psi - u r sin psi, ..."""
    psi, u, w, r = traj.states[:, 3:7].T
    du, dw, _ = problem.model.accelerations(u, w, r, *traj.controls.T)
    return np.column_stack([du * np.cos(psi) - u * r * np.sin(psi), du * np.sin(psi) + u * r * np.cos(psi), dw])


# ---------------------------------------------------------------------- Sec. 3.3: LGLPS
def fig_lglps7_solution(traj: Trajectory, problem: Problem, dock: Dock) -> Figure:
    """Fig. 4: the 7-state LGLPS solution: (a) 3D path and plan view with the current, (b) u and w,
    (c) yaw and yaw rate, (d) the controls with their bounds."""
    fig = figure(12, 9)
    grid = fig.add_gridspec(3, 2)
    paths = {traj.method: traj.states[:, :3]}
    scene_3d(fig, grid[0, 0], problem, dock, paths)
    scene_plan(fig.add_subplot(grid[1, 0]), problem, dock, paths)
    axes = [fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1]), fig.add_subplot(grid[2, 1])]
    plot_velocities(axes, traj.t, traj.states, traj.method, problem)
    bounds(axes[2], math.degrees(problem.limits.r_max))
    cax = [fig.add_subplot(grid[2, 0])]
    for i, name in enumerate(("T_u", "T_w", "T_r")):
        cax[0].plot(traj.t, traj.controls[:, i], label=name, color=("C0", "C1", "C2")[i])
    bounds(cax[0], problem.limits.Tu_max)
    cax[0].set_ylabel("controls, N (T_r: N m)")
    finish(axes + cax)
    fig.suptitle(f"{label(traj.method)}, {traj.nodes} nodes: J = {traj.J:.4f}")
    return fig


def _costate_groups(traj: Trajectory) -> list[tuple[str, list[str]]]:
    groups = [("position", ["x", "y", "z"]), ("yaw", ["psi"]), ("speeds", ["u", "w", "r"])]
    if "lambda_Tu" in traj.extras["costates"]:
        groups.append(("controls (10-state)", ["Tu", "Tw", "Tr"]))
    return groups


def fig_costates(traj: Trajectory) -> Figure:
    """Figs. 5 and 9: the co-states (KKT multipliers of the collocation defects over the LGL
    weights) grouped as Eq. (18) (position: constant), Eq. (19) (yaw), Eq. (20) and (27)."""
    groups = _costate_groups(traj)
    fig, axes = new_figure(len(groups), 1, height=2.4, width=9.0)
    lam = traj.extras["costates"]
    for ax, (title, names) in zip(axes, groups, strict=True):
        for name in names:
            ax.plot(traj.t, lam[f"lambda_{name}"], marker=".", markersize=3, label=f"lambda_{name}")
        ax.set_ylabel(f"{title}")
    finish(axes)
    fig.suptitle(f"co-states of the {label(traj.method)} solution ({traj.nodes} nodes)")
    return fig


def fig_hamiltonian(traj: Trajectory) -> Figure:
    """Figs. 6 and 10: the Hamiltonian (17) / (26) at the nodes (constant when optimal)."""
    fig, axes = new_figure(1, 1, height=3.4, width=8.0)
    H = np.asarray(traj.extras["hamiltonian"])
    axes[0].plot(traj.t, H, color=colour(traj.method), marker=".", label=label(traj.method))
    axes[0].axhline(float(np.median(H)), **BOUND, label=f"median {np.median(H):.4g}")
    axes[0].set_ylabel("H")
    finish(axes)
    fig.suptitle(f"Hamiltonian of the {label(traj.method)} solution ({traj.nodes} nodes)")
    return fig


def fig_lglps_plan_view(l7: Trajectory, l10: Trajectory, guess: Trajectory, problem: Problem, dock: Dock) -> Figure:
    """Fig. 7: bird's view of the 10-state against the 7-state solution, and the initial guess
    (IDVD) both started from; inset: the arrival at the DS to scale."""
    fig, axes = new_figure(1, 2, height=5.0, width=12.0)
    for ax in axes:
        for key, tr in (("guess", guess), ("lglps7", l7), ("lglps10", l10)):
            style = {"linestyle": "--" if key == "guess" else "-", "marker": "." if ax is axes[1] else None}
            ax.plot(tr.states[:, 0], tr.states[:, 1], color=colour(key), label=label(key), **style)
        draw_dock(ax, dock, False)
        plan_axes(ax)
    xf = np.asarray(problem.xf[:2])
    axes[1].set_xlim(xf[0] - 8, xf[0] + 3)
    axes[1].set_ylim(xf[1] - 8, xf[1] + 3)
    axes[1].set_title("arrival (to scale)")
    axes[0].plot(*problem.x0[:2], "ko", label="start")
    finish(axes, xlabel="x (north), m")
    return fig


def fig_lglps10_histories(traj: Trajectory, problem: Problem) -> Figure:
    """Fig. 8: the 10-state solution: (a) u, w, (b) yaw, yaw rate, (c) the control states
    T with the bounds (14), (d) the new controls v = dT/dt with the bounds (25)."""
    fig, axes = new_figure(3, 3, height=2.6, width=13.0)
    plot_velocities(axes[:3], traj.t, traj.states, traj.method, problem)
    bounds(axes[2], math.degrees(problem.limits.r_max))
    plot_controls(axes[3:6], traj.t, traj.controls, traj.method, problem)
    control_bounds(axes[3:6], problem)
    rates = np.asarray(traj.extras["rates"])
    for i, ax in enumerate(axes[6:9]):
        ax.plot(traj.t, rates[:, i], color=colour(traj.method), marker=".", markersize=3)
        bounds(ax, problem.limits.dT_max)
        ax.set_ylabel(f"v_{'uwr'[i]} = dT/dt, N{' m' if i == 2 else ''}/s")
    finish(axes)
    fig.suptitle(f"{label(traj.method)}, {traj.nodes} nodes: states, controls T and rates v")
    return fig


# ---------------------------------------------------------------------- Sec. 4, 5.1: IDVD offline
def fig_paths_3d(trajs: Sequence[Trajectory], problem: Problem, dock: Dock) -> Figure:
    """Fig. 11: the 3D paths of IDVD and both LGLPS solutions, start to DS, and the plan view."""
    fig = figure(12, 8.5)
    grid = fig.add_gridspec(2, 1, height_ratios=(1.3, 1.0))
    paths = {tr.method: tr.states[:, :3] for tr in sorted(trajs, key=lambda tr: tr.method == "idvd")}  # IDVD drawn on top
    scene_3d(fig, grid[0], problem, dock, paths)
    scene_plan(fig.add_subplot(grid[1]), problem, dock, paths)
    return fig


def fig_velocities(trajs: Sequence[Trajectory], problem: Problem) -> Figure:
    """Fig. 12: (a) surge and heave speeds, (b) yaw and yaw rate, every method."""
    fig, axes = new_figure(1, 3, height=3.6, width=14.0)
    for tr in trajs:
        plot_velocities(axes, tr.t, tr.states, tr.method, problem)
    bounds(axes[2], math.degrees(problem.limits.r_max))
    finish(axes)
    return fig


def fig_controls(trajs: Sequence[Trajectory], problem: Problem) -> Figure:
    """Fig. 13: T_u, T_w, T_r of every method with the bounds (14)."""
    fig, axes = new_figure(3, 1, height=2.4, width=9.0)
    for tr in trajs:
        plot_controls(axes, tr.t, tr.controls, tr.method, problem)
    control_bounds(axes, problem)
    finish(axes)
    return fig


def fig_accelerations(trajs: Sequence[Trajectory], problem: Problem) -> Figure:
    """Fig. 14: x'', y'', z'' of every method by Eq. (9) at its nodes (zero at the
    arrival by Eq. 10; at departure those of the initial controls, Eq. 11)."""
    fig, axes = new_figure(3, 1, height=2.4, width=9.0)
    for tr in trajs:
        acc = coordinate_accelerations(tr, problem)
        for i in range(3):
            axes[i].plot(tr.t, acc[:, i], color=colour(tr.method), label=label(tr.method))
    for i, name in enumerate("xyz"):
        axes[i].set_ylabel(f"d2{name}/dt2, m/s^2")
    finish(axes)
    return fig


def fig_speed_factor(traj: Trajectory) -> Figure:
    """Fig. 15: the speed factor lambda = dtau/dt over the virtual arc tau (our reading of
    Eqs. 43-44, 63), its derivative dlambda/dtau, and the mapping t(tau)."""
    tau = np.asarray(traj.extras["tau"])
    lam = np.asarray(traj.extras["speed_factor"])
    fig, axes = new_figure(1, 3, height=3.4, width=13.0)
    c = colour(traj.method)
    axes[0].plot(tau, lam, color=c, marker=".")
    axes[0].axhline(1.0, **BOUND, label="lambda = 1 at both ends (Eq. 57)")
    axes[0].set_ylabel("lambda = dtau/dt")
    axes[1].plot(tau, np.gradient(lam, tau), color=c, marker=".")
    axes[1].axhline(0.0, **BOUND)
    axes[1].set_ylabel("dlambda/dtau, 1/m")
    axes[2].plot(tau, traj.t, color=c, marker=".")
    axes[2].set_ylabel("t, s")
    finish(axes, xlabel="virtual arc tau, m")
    fig.suptitle(f"IDVD, {traj.nodes} nodes: tau_f = {tau[-1]:.2f} m")
    return fig


# ---------------------------------------------------------------------- Table 1, Figs. 16-18
def _by_method(rows: Sequence[dict], key: str) -> dict[str, tuple[list, list]]:
    out: dict[str, tuple[list, list]] = {}
    for r in rows:
        xs, ys = out.setdefault(r["method"], ([], []))
        xs.append(r["nodes"])
        ys.append(r[key])
    return out


def fig_performance_index(rows: Sequence[dict]) -> Figure:
    """Fig. 16: J (Eq. 16, on each method's PCHIP controls at 2001 even times) against N."""
    fig, axes = new_figure(1, 1, height=4.0, width=7.0)
    for m, (n, J) in _by_method(rows, "J_dense").items():
        axes[0].plot(n, J, color=colour(m), marker="o", label=label(m))
    axes[0].set_ylabel("J (Eq. 16)")
    finish(axes, xlabel="number of nodes N")
    return fig


def fig_cpu_time(rows: Sequence[dict]) -> Figure:
    """Fig. 17: median CPU time of the solve against N (log scale), every method."""
    fig, axes = new_figure(1, 1, height=4.0, width=7.0)
    for m, (n, t) in _by_method(rows, "cpu_time_s").items():
        axes[0].semilogy(n, 1e3 * np.asarray(t), color=colour(m), marker="o", label=label(m))
    axes[0].set_ylabel("CPU time of the solve, ms (median)")
    finish(axes, xlabel="number of nodes N")
    return fig


def fig_node_distribution(node_times: dict[tuple[str, int], np.ndarray], T: float) -> Figure:
    """Fig. 18: where the nodes fall in time: LGL (both LGLPS) and IDVD (even in tau)."""
    fig, axes = new_figure(1, 1, height=4.2, width=10.0)
    ticks = []
    for row, ((method, n), t) in enumerate(sorted(node_times.items(), key=lambda kv: (kv[0][1], kv[0][0]))):
        axes[0].plot(t, np.full(len(t), row), linestyle="none", marker="|", markersize=10, color=colour(method))
        ticks.append(f"{'LGL' if method.startswith('lglps') else label(method)}, N = {n}")
    axes[0].set_yticks(range(len(ticks)), ticks)
    axes[0].set_xlim(0, T)
    finish(axes, legend=False)
    return fig


# ---------------------------------------------------------------------- Table 3, Figs. 19-20: closed loop
def fig_closed_loop_path(plan: Trajectory, propagated: np.ndarray, log, problem: Problem, dock: Dock) -> Figure:
    """Fig. 19: the IDVD plan, its controls integrated open loop (Table 2's test) and the
    SITL run flown on the 6-DOF vehicle: (a) 3D, (b) the arrival in plan view to scale with
    Eq. (67)'s 0.6 m circle, (c) the SITL's distance from the plan's position at t."""
    fig = figure(13, 7.5)
    grid = fig.add_gridspec(2, 2, width_ratios=(1.4, 1.0))
    paths = {plan.method: plan.states[:, :3], "propagated": propagated[:, :3], "sitl": log.position}
    scene_3d(fig, grid[:, 0], problem, dock, paths)
    ax = fig.add_subplot(grid[0, 1])
    for key, p in paths.items():
        ax.plot(p[:, 0], p[:, 1], color=colour(key), label=label(key), marker="." if key == plan.method else None)
    draw_dock(ax, dock, False)
    th = np.linspace(0, 2 * math.pi, 90)
    ax.plot(
        problem.xf[0] + TOLERANCE.position_m * np.cos(th),
        problem.xf[1] + TOLERANCE.position_m * np.sin(th),
        **BOUND,
        label=f"Eq. (67): {TOLERANCE.position_m:g} m",
    )
    xf = problem.xf
    ax.set_xlim(xf[0] - 4, xf[0] + 3)
    ax.set_ylim(xf[1] - 4, xf[1] + 3)
    plan_axes(ax)
    ax.set_title("arrival (to scale)")
    ax.legend(fontsize=7)
    err = fig.add_subplot(grid[1, 1])
    err.plot(log.t, np.linalg.norm(log.position - log.reference, axis=1), color=colour("sitl"))
    err.set_ylabel("|SITL - plan position|, m")
    err.set_xlabel("t, s")
    err.grid(alpha=0.3)
    return fig


def fig_closed_loop_controls(plan: Trajectory, t: np.ndarray, wrench: np.ndarray, problem: Problem) -> Figure:
    """Fig. 20: the plan's controls (the guidance model's T_u, T_w, T_r) against the SITL
    vehicle's delivered surge force, heave force and yaw moment of its five thrusters."""
    fig, axes = new_figure(3, 1, height=2.4, width=10.0)
    plot_controls(axes, plan.t, plan.controls, plan.method, problem)
    plot_controls(axes, t, wrench, "sitl", problem)
    control_bounds(axes, problem)
    finish(axes)
    return fig


# ---------------------------------------------------------------------- Figs. 23-25: online
def plan_colours(n: int) -> list:
    return [colormaps["viridis"](v) for v in np.linspace(0.0, 0.85, max(n, 1))]


def fig_online_path(log, problem: Problem, dock: Dock) -> Figure:
    """Fig. 23: one online realisation: every plan flown (each from its update point, a
    circle), the DS each perceived (a triangle: the USBL fix), the SITL path, the true DS
    funnel and the no-fly zones; (a) 3D, (b) plan view to scale."""
    fig = figure(13, 8.5)
    grid = fig.add_gridspec(2, 1, height_ratios=(1.4, 1.0))
    ax3 = scene_3d(fig, grid[0], problem, dock, {"sitl": log.position})
    ax = fig.add_subplot(grid[1])
    ax.plot(log.position[:, 0], log.position[:, 1], color=colour("sitl"), label=label("sitl"))
    shades = plan_colours(len(log.plans))
    for i, ((t0, path), c) in enumerate(zip(log.plans, shades, strict=True)):
        k = int(np.searchsorted(log.t, t0))
        for a, dims in ((ax3, 3), (ax, 2)):
            a.plot(*path[:, :dims].T, color=c, linestyle="--", linewidth=1.0, label=f"plan {i + 1} (t = {t0:.0f} s)" if a is ax else None)
            a.plot(*log.position[k, :dims], "o", color=c)
    for _, fix in log.fixes:
        for a, dims in ((ax3, 3), (ax, 2)):
            a.plot(*fix[:dims], "^", color="k", markersize=5, markerfacecolor="none")
    ax.plot([], [], "^", color="k", markerfacecolor="none", label="perceived DS (USBL fix)")
    draw_obstacles(ax, problem, False)
    draw_dock(ax, dock, False)
    plan_axes(ax)
    draw_current(ax, problem)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def fig_online_velocities(plans: Sequence[tuple[float, Trajectory]], problem: Problem) -> Figure:
    """Fig. 24: (a) surge and heave speed, (b) yaw and yaw rate of every plan of the run."""
    fig, axes = new_figure(1, 3, height=3.6, width=14.0)
    for i, ((t0, tr), c) in enumerate(zip(plans, plan_colours(len(plans)), strict=True)):
        plot_velocities(axes, t0 + tr.t - tr.t[0], tr.states, tr.method, problem, shade=c, lab=f"plan {i + 1}")
    bounds(axes[2], math.degrees(problem.limits.r_max))
    finish(axes)
    return fig


def fig_online_controls(plans: Sequence[tuple[float, Trajectory]], problem: Problem) -> Figure:
    """Fig. 25: the controls of every plan of the run with the bounds (14)."""
    fig, axes = new_figure(3, 1, height=2.4, width=10.0)
    for i, ((t0, tr), c) in enumerate(zip(plans, plan_colours(len(plans)), strict=True)):
        plot_controls(axes, t0 + tr.t - tr.t[0], tr.controls, tr.method, problem, shade=c, lab=f"plan {i + 1}: J = {tr.J:.3f}")
    control_bounds(axes, problem)
    finish(axes)
    return fig


def save(fig: Figure, path) -> None:
    fig.savefig(path, dpi=DPI)
