"""No-fly zones (Eq. 15) seen from a plan: how far a planned path keeps from them, and
where a perceived docking station that lies inside one is taken to be.

Clearance is measured on the plan's PCHIP interpolant at `SAMPLES` even times (what the
controller is handed, Sec. 5.2), not at the N nodes alone, and counts the problem's
margin (`Problem.vehicle_radius`, the hull's size plus a tracking allowance): a plan is
clear when the CG path keeps that margin from every zone's surface, to within
`CLEAR_TOLERANCE` = 0.1 m: a planner checks Eq. (15) at sample points with a tolerance
of its own (IDVD: a squared relative violation of 1e-4, 1% of the inflated radius, on a
160-point grid), so a path it calls feasible can cut a few centimetres into the margin
between its samples; the tracking allowance in the margin absorbs that.

A perceived DS inside a zone (a USBL fix is noisy, the DS cannot be inside a known
obstacle). Decision: the estimate is projected to the nearest point outside every zone
inflated by the margin (the zone's surface plus the margin, along the ray from the
zone's centre: the most likely DS position given an isotropic fix error and the
knowledge that the DS is outside), alternating over overlapping zones. The same rule
serves the first plan and every re-plan (there is no previous estimate at t = 0).

A re-plan from inside a zone's margin (the vehicle has used its tracking allowance, or
more, passing the zone): Eq. (69)'s start cannot move, so the problem as posed has no
feasible solution. Decision: for that re-plan the zone is shrunk until the vehicle sits
on its inflated surface (`shrink_to_start`); the plan then leads no closer to it than
the vehicle is now. The plan record names the zones so shrunk.
"""

from __future__ import annotations

import math

import numpy as np

from .interpolate import Pchip
from .problem import Obstacle, Problem
from .trajectory import Trajectory

SAMPLES = 600
CLEAR_TOLERANCE = 0.1  # m
_PUSH = 1.0e-3  # m beyond the inflated surface, so Problem's own check passes


def clearances(traj: Trajectory, problem: Problem, samples: int = SAMPLES) -> np.ndarray:
    """Each zone's smallest distance from the plan's CG path less its radius and the margin
    (m). The path is the PCHIP interpolant of the positions alone (each column is
    interpolated on its own: the numbers of `resample`'s first three columns), every zone
    at once (the arithmetic of a norm per zone: the squares summed along the coordinates)."""
    if not problem.obstacles:
        return np.zeros(0)
    t = np.linspace(traj.t[0], traj.t[-1], samples)
    path = np.ascontiguousarray(Pchip(traj.t, traj.states[:, :3])(t).T)  # (3, samples)
    zones = np.array([ob.center for ob in problem.obstacles], dtype=float)
    d = path[None, :, :] - zones[:, :, None]  # (Z, 3, samples)
    d *= d
    nearest = np.sqrt(d[:, 0] + d[:, 1] + d[:, 2]).min(axis=1)
    return nearest - np.array([ob.radius for ob in problem.obstacles]) - problem.vehicle_radius


def first_inside(points: np.ndarray, obstacles, margin: float) -> int | None:
    """The index of the first of `points` (n, 3) within `margin` of a zone's surface, or None."""
    inside = np.zeros(len(points), dtype=bool)
    for ob in obstacles:
        inside |= np.linalg.norm(points - np.asarray(ob.center), axis=1) < ob.radius + margin
    hit = np.flatnonzero(inside)
    return int(hit[0]) if len(hit) else None


def shrink_to_start(start, obstacles: tuple[Obstacle, ...], margin: float) -> tuple[tuple[Obstacle, ...], list[int]]:
    """The zones with those whose inflated sphere holds `start` shrunk to put it on the
    surface (radius at least 1 mm), and the indices of the zones shrunk."""
    out, shrunk = [], []
    for i, ob in enumerate(obstacles):
        dist = math.dist(start, ob.center)
        if dist < ob.radius + margin + _PUSH:
            out.append(Obstacle(ob.center, max(dist - margin - _PUSH, _PUSH)))
            shrunk.append(i)
        else:
            out.append(ob)
    return tuple(out), shrunk


def project_out(point, obstacles: tuple[Obstacle, ...], margin: float, rounds: int = 8) -> np.ndarray | None:
    """The point moved out of every zone inflated by `margin` (unchanged if already out);
    None when alternating projections find no such point (zones that trap it)."""
    p = np.asarray(point, dtype=float).copy()
    for _ in range(rounds):
        moved = False
        for ob in obstacles:
            c = np.asarray(ob.center, dtype=float)
            d = p - c
            dist = float(np.linalg.norm(d))
            if dist < ob.radius + margin:
                direction = d / dist if dist > 0 else np.array([0.0, 0.0, -1.0])  # dead centre: straight up
                p = c + direction * (ob.radius + margin + _PUSH)
                moved = True
        if not moved:
            return p
    return None
