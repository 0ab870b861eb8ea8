"""A detour round the zones that block the way: a plan through via points beside them, on
a side that is open, for a planner whose single path cannot bend round them.

IDVD's path (Sec. 4, Eq. 51) is fixed by its boundary conditions up to the third
derivative; its free parameters are the virtual arc's length, the end jerks along track
and in depth and the speed law. It can lift or sink a path over or under a zone, but it
has no freedom to swing it sideways: a net or a row of zones across the straight way to
the DS (uncharted hazards found in flight, sim/lookout.py) leaves it with no plan clear
of them, however many evaluations it is given. Decision: such a re-plan is posed as a
chain of the same fixed-time problems through via points, each leg solved by the run's
own planner, the legs joined into one plan that still arrives at the DS at T.

The via points (`detours`, from the problem as posed):
- The blocking group: the zones whose sphere inflated by the margin (the problem's
  `vehicle_radius`) meets the straight segment from the start to the DS, with every
  zone closer to one of them than the vehicle can pass between (surfaces less than two
  margins apart), and any zone that a via point or the leg along the group would enter.
- A side: left or right of the segment (horizontal, across it), below or above it. On
  each side an entry point abreast of the group's near edge and an exit point abreast of
  its far edge (stations along the segment: the group's extent inflated by the margin),
  both offset from the segment by the group's farthest reach on that side plus the margin
  plus `SLACK` (the legs between nodes are curves: they may bow a little inwards), so the
  leg from entry to exit runs straight past the group. An entry the start is already
  abreast of, or that lies too steeply aside of it, is dropped: one via point, the exit,
  and the first leg swings out to it; a side whose exit is too steep is shut. Too steep
  (`MAX_SLOPE_COT`): farther aside than ahead horizontally, more than one in three in
  depth (the heave the plans may ask is the weakest control: 10 N on the hazards runs);
  measured on a net 15 m ahead, a 12.9 m side-step to an entry 5.7 m ahead asked 29 N of
  surge for 20 N, a 6.4 m dive in 8 m ten times the heave bound.
- At each via point the vehicle moves along the segment (heading into whatever current
  there is so that its ground velocity points along it, w = r = 0: Eq. (6)'s form of an
  end state), at the ground speed that covers the whole way in the time left; each leg
  gets the time its straight length is of the whole.
- A side is kept when its via points lie inside the depth limits (1 m below the surface,
  1 m above z_max) and clear of every zone; the sides are offered shortest way first
  (the open side: the one the blocking group leaves the most room on costs the least).

`DetourPlanner` solves the legs in order, each warm-started from the same leg of the
plan it is given (a detour in force re-posed from a later state), and joins them; it
takes the budget in evaluations like any planner (sim/plan_manager.py's slices): the
legs are solved one after the other, a leg solved whole is kept when its problem has not
changed (one cut short goes on where it stopped: guidance/idvd.py's `resume`), and a
slice that ends before the last leg returns the legs so far with the rest solved from
their first guess and `budget_hit` set, to be resumed. The joined plan's
controls are continuous at each via point (each leg ends and the next starts in steady
motion, Eqs. 11-12). The relaxation ladder (guidance/relaxation.py) checks it as any
plan: bounds, and the whole path clear of every zone's margin.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, replace

import numpy as np

from .problem import Obstacle, Problem, performance_index
from .trajectory import Trajectory

SLACK = 1.0  # m beyond the margin at the via points (module docstring)
DEPTH_CLEARANCE = 1.0  # m: via points at least this far below the surface and above z_max
MIN_LEG = 2.0  # m: an entry point closer to the start than this (or behind it) is dropped
MAX_SLOPE_COT = (1.0, 3.0)  # ahead / aside of the start past which a via point is too steep: horizontally, vertically


@dataclass(frozen=True)
class Via:
    """A point the plan passes in steady motion: its position, heading and surge speed."""

    position: tuple[float, float, float]
    heading: float  # rad
    speed: float  # m/s through the water


@dataclass(frozen=True)
class Detour:
    """One way round: the side, its via points and the share of the time each leg gets."""

    side: str
    vias: tuple[Via, ...]
    shares: tuple[float, ...]  # of the problem's T, one per leg (len(vias) + 1), summing to 1
    length: float  # m, the straight legs' total


def blocking(start, end, zones: tuple[Obstacle, ...], margin: float) -> list[int]:
    """The zones whose inflated sphere meets the segment start-end, with the zones too close
    to them to pass between (module docstring), as indices."""
    a, b = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    group = [i for i, z in enumerate(zones) if _segment_distance(np.asarray(z.center), a, b) < z.radius + margin]
    return _closure(group, zones, margin)


def detours(problem: Problem) -> list[Detour]:
    """The ways round the zones blocking the straight way to the DS, shortest first (none
    when nothing blocks it or no side is open)."""
    p0, pf = np.asarray(problem.x0[:3], dtype=float), np.asarray(problem.xf[:3], dtype=float)
    zones, margin = problem.obstacles, problem.vehicle_radius
    group = blocking(p0, pf, zones, margin)
    if not group:
        return []
    e = (pf - p0) / np.linalg.norm(pf - p0)
    across = np.cross(e, (0.0, 0.0, 1.0))
    across = across / np.linalg.norm(across) if np.linalg.norm(across) > 1e-9 else np.array([0.0, 1.0, 0.0])
    down = np.cross(across, e)  # perpendicular to both, pointing down (NED)
    sides = {"right": across, "left": -across, "below": down, "above": -down}
    out = [d for name, u in sides.items() if (d := _side(problem, name, u, e, list(group))) is not None]
    return sorted(out, key=lambda d: d.length)


def _side(problem: Problem, name: str, u: np.ndarray, e: np.ndarray, group: list[int]) -> Detour | None:
    """The detour on side u (a unit vector across the segment), or None when it is shut."""
    p0, pf = np.asarray(problem.x0[:3], dtype=float), np.asarray(problem.xf[:3], dtype=float)
    zones, margin = problem.obstacles, problem.vehicle_radius
    for _ in range(len(zones) + 1):  # each round adds the zones the via points or the leg between them would enter
        centers = np.array([zones[i].center for i in group])
        radii = np.array([zones[i].radius for i in group])
        offset = float(np.max((centers - p0) @ u + radii)) + margin + SLACK
        station = (centers - p0) @ e
        lo, hi = float(np.min(station - radii)) - margin, float(np.max(station + radii)) + margin
        entry, exit_ = p0 + lo * e + offset * u, p0 + hi * e + offset * u
        cot = MAX_SLOPE_COT[name in ("below", "above")]
        if hi < offset * cot:
            return None  # even the exit lies too steeply aside from the start
        points = [exit_] if lo < max(MIN_LEG, offset * cot) else [entry, exit_]
        hit = [i for i in range(len(zones)) if i not in group and _blocks(zones[i], points, margin)]
        if not hit:
            break
        group = _closure(group + hit, zones, margin)
    else:
        return None
    if any(not DEPTH_CLEARANCE <= p[2] <= problem.limits.z_max - DEPTH_CLEARANCE for p in points):
        return None
    if hi >= float(np.linalg.norm(pf - p0)):
        return None  # the group reaches past the DS: no way round it short of the dock
    legs = np.diff(np.vstack([p0, *points, pf]), axis=0)
    lengths = np.linalg.norm(legs, axis=1)
    total = float(lengths.sum())
    speed = total / problem.T  # m/s over ground, the whole way in the time left
    vias = tuple(_via(p, e, speed, problem) for p in points)
    return Detour(name, vias, tuple(float(v) for v in lengths / total), total)


def _via(point: np.ndarray, e: np.ndarray, ground_speed: float, problem: Problem) -> Via:
    """Steady motion at `point` with the ground velocity `ground_speed` along e (its
    horizontal part: w = 0), heading into the current as it needs."""
    horizontal = e[:2] / max(np.linalg.norm(e[:2]), 1e-9)
    water = ground_speed * horizontal - np.asarray(problem.current, dtype=float)
    lo = min(problem.x0[4], problem.xf[4])
    u = float(np.clip(np.linalg.norm(water), lo, 0.9 * problem.max_speed))
    return Via((float(point[0]), float(point[1]), float(point[2])), math.atan2(water[1], water[0]), u)


def _blocks(zone: Obstacle, points: list[np.ndarray], margin: float) -> bool:
    """Whether a via point, or the straight leg between the two, comes within the margin and
    the slack of the zone."""
    c, reach = np.asarray(zone.center), zone.radius + margin + 0.5 * SLACK
    if any(np.linalg.norm(p - c) < reach for p in points):
        return True
    return len(points) == 2 and _segment_distance(c, points[0], points[1]) < reach


def _closure(group: list[int], zones: tuple[Obstacle, ...], margin: float) -> list[int]:
    """The group with every zone whose surface is less than two margins from a member's."""
    group, grew = sorted(set(group)), True
    while grew:
        grew = False
        for i, z in enumerate(zones):
            if i not in group and any(math.dist(z.center, zones[j].center) < z.radius + zones[j].radius + 2.0 * margin for j in group):
                group.append(i)
                grew = True
    return sorted(group)


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    s = float(np.clip((p - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + s * ab)))


class DetourPlanner:
    """`planner` through the via points of `detour` (the module docstring), with the
    planner protocol (guidance/planners.py) and its evaluation budget."""

    def __init__(self, planner, detour: Detour):
        self.planner, self.detour = planner, detour
        self.name, self.nodes = f"{getattr(planner, 'name', 'planner')} via {detour.side}", getattr(planner, "nodes", 0)
        params = inspect.signature(planner.solve).parameters
        self._counts, self._deadline, self._resumes = "max_evaluations" in params, "deadline_s" in params, "resume" in params

    def legs(self, problem: Problem) -> list[Problem]:
        """The problem as a chain of legs through the via points."""
        ends = [(*v.position, v.heading, v.speed, 0.0, 0.0) for v in self.detour.vias]
        starts, finals = [problem.x0, *ends], [*ends, problem.xf]
        out = []
        for i, (x0, xf, share) in enumerate(zip(starts, finals, self.detour.shares, strict=True)):
            out.append(replace(problem, x0=tuple(x0), xf=tuple(xf), T=share * problem.T, T0=problem.T0 if i == 0 else None))
        return out

    def solve(self, problem: Problem, warm: Trajectory | None = None, max_evaluations: int | None = None, deadline_s: float | None = None) -> Trajectory:
        legs = self.legs(problem)
        before = warm.extras.get("legs", ()) if warm is not None else ()
        posed = warm.extras.get("leg_problems", ()) if warm is not None else ()
        solved: list[Trajectory] = []
        used, stopped = 0, False
        for i, leg in enumerate(legs):
            w: Trajectory | None = before[i] if i < len(before) else None
            same = w is not None and i < len(posed) and posed[i] == leg
            if w is not None and same and not w.extras.get("budget_hit", False):
                solved.append(w)  # solved whole before, for the same leg
                continue
            left = None if max_evaluations is None else max(max_evaluations - used, 1)
            resume = w.extras.get("resume") if w is not None and same and self._resumes and not stopped else None  # the same leg cut short: go on with it
            traj = self._solve(leg, w, left if not stopped else 1, deadline_s, resume)
            used += int(traj.extras.get("evaluations", 1))
            stopped = stopped or bool(traj.extras.get("budget_hit", False)) or (max_evaluations is not None and used >= max_evaluations)
            solved.append(traj)
        return self._join(problem, legs, solved, used, stopped)

    def _solve(self, leg: Problem, warm: Trajectory | None, left: int | None, deadline_s: float | None, resume) -> Trajectory:
        kw: dict = {}
        if resume is not None:
            kw["resume"] = resume
        if self._counts and left is not None:
            kw["max_evaluations"] = left
        if self._deadline and deadline_s is not None:
            kw["deadline_s"] = deadline_s / len(self.detour.shares)
        return self.planner.solve(leg, warm, **kw)

    def _join(self, problem: Problem, legs: list[Problem], solved: list[Trajectory], used: int, stopped: bool) -> Trajectory:
        """The legs as one plan (times shifted to follow on; the shared node once)."""
        ts, states, controls, t0 = [], [], [], 0.0
        for i, traj in enumerate(solved):
            cut = 0 if i == 0 else 1
            ts.append(traj.t[cut:] - traj.t[0] + t0)
            states.append(traj.states[cut:])
            controls.append(traj.controls[cut:])
            t0 = float(ts[-1][-1])
        t, u = np.concatenate(ts), np.vstack(controls)
        ok = all(traj.success for traj in solved)
        status = "feasible" if ok else "; ".join(f"leg {i + 1}: {traj.status}" for i, traj in enumerate(solved) if not traj.success)
        return Trajectory(
            method=self.name,
            t=t,
            states=np.vstack(states),
            controls=u,
            J=performance_index(t, u, problem),
            cpu_time_s=sum(traj.cpu_time_s for traj in solved),
            success=ok,
            status=f"detour {self.detour.side} ({len(self.detour.vias)} via points): {status}",
            extras={
                "evaluations": used,
                "budget_hit": stopped,
                "deadline_hit": any(traj.extras.get("deadline_hit", False) for traj in solved),
                "detour": self.detour.side,
                "via": [list(v.position) for v in self.detour.vias],
                "legs": tuple(solved),
                "leg_problems": tuple(legs),
            },
        )
