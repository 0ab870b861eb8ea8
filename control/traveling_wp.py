"""The traveling waypoint of the paper's Sec. 2.1: the point where a sphere of radius R
(1 m, about 80% of the hull) around the estimated vehicle position leaves the
interpolated reference path, searched forward only.

The path is a polyline of the M interpolated nodes, extended past the DS along its
centreline (Sec. 5.2) so the WP can lead the vehicle into the funnel up to the end.
Forward only: the search starts at the segment of the previous WP and walks ahead, so
the WP never moves back along the path and never jumps across a loop. When the vehicle
is farther than R from the path ahead, the WP is the point R ahead of the nearest
point within a bounded look-ahead window.

The per-tick steps are compiled kernels (control/jit.py: the same numbers bit for bit as the
Python they replaced) on the path's table and the waypoint's state (`table`, `state`):
`advance_wp` (the sphere's exit, forward only) and `nearest_point` (the vehicle's
projection), called by the class and by sim/tick.py's compiled tick; the bounded search
when the path ahead misses the sphere (`_nearest_ahead`, rare) is numpy.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from .jit import compiled, square

# TravelingWaypoint.state: the WP's segment and fraction, the vehicle's projection's segment,
# the sphere's radius, and 2.0 (the exponent of radius ** 2, control/jit.py)
INDEX, FRAC, NEAR, RADIUS, TWO = range(5)
# TravelingWaypoint.table's columns: each point (3), the segment from it to the next (3; 0 on
# the last point), its length, the arclength at the point
PT, SEG, LEN, ARC = 0, 3, 6, 7


def extend_path(points: np.ndarray, heading: float, length: float, step: float = 0.1) -> np.ndarray:
    """Append a straight leg of `length` metres along `heading` (horizontal) after the last point."""
    n = max(1, int(math.ceil(length / step)))
    axis = np.array([math.cos(heading), math.sin(heading), 0.0])
    extra = points[-1] + np.outer(np.arange(1, n + 1) * (length / n), axis)
    return np.vstack([points, extra])


def float_rows(a: np.ndarray) -> list[tuple[float, ...]]:
    """The rows of a 2-D array as tuples of Python floats, built from its columns (tuples of
    floats drop out of the garbage collector's tracking; a list per row would not)."""
    return list(zip(*a.T.tolist(), strict=True))


class TravelingWaypoint:
    """Forward-only sphere/path intersection. `points` (K, 3) is the (extended) path."""

    def __init__(self, points: np.ndarray, radius: float = 1.0, window: float = 8.0):
        self.points = np.asarray(points, dtype=float)
        self.seg = np.diff(self.points, axis=0)
        self.seglen = np.maximum(np.linalg.norm(self.seg, axis=1), 1e-12)
        self.arclength = np.concatenate([[0.0], np.cumsum(self.seglen)])
        # the same as Python floats for the rare steps below
        self._pts, self._seg = float_rows(self.points), float_rows(self.seg)
        self._len, self._arc = self.seglen.tolist(), self.arclength.tolist()
        self.table = np.zeros((len(self.points), 8))
        self.table[:, PT : PT + 3], self.table[:-1, SEG : SEG + 3] = self.points, self.seg
        self.table[:-1, LEN], self.table[:, ARC] = self.seglen, self.arclength
        self.radius = radius
        self.window = window
        self.state = np.array([0.0, 0.0, 0.0, radius, 2.0])
        self._wp = np.empty(3)

    @property
    def index(self) -> int:
        """The segment of the current WP."""
        return int(self.state[INDEX])

    @index.setter
    def index(self, i: int) -> None:
        self.state[INDEX] = i

    @property
    def frac(self) -> float:
        """The position of the WP within its segment, in [0, 1]."""
        return float(self.state[FRAC])

    @frac.setter
    def frac(self, f: float) -> None:
        self.state[FRAC] = f

    @property
    def _near(self) -> int:
        """The segment of the vehicle's projection."""
        return int(self.state[NEAR])

    def continue_from(self, other: TravelingWaypoint) -> None:
        """Take over `other`'s place along the path: for a copy of its path with the same
        segments, moved (the terminal correction, sim/active_plan.py)."""
        self.state[:] = other.state

    @property
    def s(self) -> float:
        """Arclength of the current WP along the path."""
        return self._arc[self.index] + self.frac * self._len[self.index]

    def point_at(self, s: float) -> tuple[tuple[float, float, float], int, float]:
        """The path point at arclength s (clamped), its segment and fraction."""
        s = min(max(s, 0.0), self._arc[-1])
        i = min(bisect.bisect_right(self._arc, s) - 1, len(self._seg) - 1)
        f = (s - self._arc[i]) / self._len[i]
        (a0, a1, a2), (d0, d1, d2) = self._pts[i], self._seg[i]
        return (a0 + f * d0, a1 + f * d1, a2 + f * d2), i, f

    def update(self, position) -> tuple[float, float, float]:
        """Advance the WP for a new vehicle position (3 floats); returns the WP."""
        c0, c1, c2 = position
        if advance_wp(self.table, self.state, c0, c1, c2, self._wp):
            x, y, z = self._wp.tolist()
            return x, y, z
        # the path ahead misses the sphere: lead R beyond the vehicle's nearest point, never back
        c = np.array([c0, c1, c2])
        p, self.index, self.frac = self.point_at(max(self._nearest_ahead(c) + self.radius, self.s))
        return p

    def _nearest_ahead(self, c: np.ndarray) -> float:
        """Arclength of the path point nearest `c` from the vehicle's last projection up to
        the window beyond the WP. Searching from the WP's own segment instead would find the
        WP's neighbourhood nearest whenever the vehicle trails it just over R off the path,
        and the WP would run ahead by R at every call (1 m per control tick)."""
        lo = min(self._near, self.index)
        hi = int(np.searchsorted(self.arclength, self.s + self.window, side="right"))
        hi = min(max(hi, lo + 1), len(self.seg))
        a, d = self.points[lo:hi], self.seg[lo:hi]
        t = np.clip(np.einsum("ij,ij->i", c - a, d) / np.maximum(self.seglen[lo:hi] ** 2, 1e-18), 0.0, 1.0)
        dist = np.linalg.norm(a + t[:, None] * d - c, axis=1)
        k = int(np.argmin(dist))
        return float(self.arclength[lo + k] + t[k] * self.seglen[lo + k])

    def nearest(self, position) -> tuple[float, tuple[float, float, float]]:
        """Arclength and point of the vehicle's place on the path (`nearest_point`)."""
        c0, c1, c2 = position
        s = nearest_point(self.table, self.state, c0, c1, c2, self._wp)
        x, y, z = self._wp.tolist()
        return s, (x, y, z)


@compiled
def advance_wp(table, state, c0, c1, c2, wp) -> bool:
    """The WP advanced for the vehicle at (c0, c1, c2): the larger root of |a + t d - c| = R
    on the WP's segment or the first one after it that the sphere reaches, never behind the
    WP (into `wp`, `state` updated); False when the path ahead misses the sphere (then
    nothing is changed: the caller searches, TravelingWaypoint.update)."""
    R2 = square(state[RADIUS], state[TWO])
    first = int(state[INDEX])
    i, f0 = first, state[FRAC]
    while i < table.shape[0] - 1:
        a0, a1, a2, d0, d1, d2 = table[i, 0], table[i, 1], table[i, 2], table[i, 3], table[i, 4], table[i, 5]
        e0, e1, e2 = a0 - c0, a1 - c1, a2 - c2
        A = d0 * d0 + d1 * d1 + d2 * d2  # |a + t d - c|^2 = R^2
        Bh = d0 * e0 + d1 * e1 + d2 * e2
        C = e0 * e0 + e1 * e1 + e2 * e2 - R2
        disc = Bh * Bh - A * C
        if disc < 0.0:
            return False  # this segment misses the sphere: never jump ahead across a gap
        t = (-Bh + math.sqrt(disc)) / A  # the larger root: where the path leaves the sphere
        if t > 1.0:
            i, f0 = i + 1, 0.0  # the segment ends inside the sphere: walk on
            continue
        if t >= f0:
            state[INDEX], state[FRAC] = i, t
        elif i == first:  # the WP is already ahead of the sphere: hold it
            t = state[FRAC]
        else:
            return False
        wp[0], wp[1], wp[2] = a0 + t * d0, a1 + t * d1, a2 + t * d2
        return True
    return False


@compiled
def nearest_point(table, state, c0, c1, c2, point) -> float:
    """Arclength of the vehicle's place on the path, its point into `point`: the projection,
    tracked from the last call by walking segment to segment (the vehicle moves a fraction
    of a segment per step), never past the WP's segment."""
    j, last = int(state[NEAR]), int(state[INDEX])
    a0, a1, a2, d0, d1, d2, L = table[j, 0], table[j, 1], table[j, 2], table[j, 3], table[j, 4], table[j, 5], table[j, LEN]
    t = ((c0 - a0) * d0 + (c1 - a1) * d1 + (c2 - a2) * d2) / (L * L)  # the projection's fraction along segment j
    step = 1 if t > 1.0 else -1  # walk forward or back, never both (a corner's gap would loop)
    while (t > 1.0 and j < last) if step > 0 else (t < 0.0 and j > 0):
        j += step
        a0, a1, a2, d0, d1, d2, L = table[j, 0], table[j, 1], table[j, 2], table[j, 3], table[j, 4], table[j, 5], table[j, LEN]
        t = ((c0 - a0) * d0 + (c1 - a1) * d1 + (c2 - a2) * d2) / (L * L)
    state[NEAR] = j
    t = 0.0 if t < 0.0 else t  # min(max(t, 0), 1)
    t = 1.0 if t > 1.0 else t
    point[0], point[1], point[2] = a0 + t * d0, a1 + t * d1, a2 + t * d2
    return table[j, ARC] + t * L
