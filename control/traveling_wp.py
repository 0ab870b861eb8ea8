"""The traveling waypoint of the paper's Sec. 2.1: the point where a sphere of radius R
(1 m, about 80% of the hull) around the estimated vehicle position leaves the
interpolated reference path, searched forward only.

The path is a polyline of the M interpolated nodes, extended past the DS along its
centreline (Sec. 5.2) so the WP can lead the vehicle into the funnel up to the end.
Forward only: the search starts at the segment of the previous WP and walks ahead, so
the WP never moves back along the path and never jumps across a loop. When the vehicle
is farther than R from the path ahead, the WP is the point R ahead of the nearest
point within a bounded look-ahead window.
"""

from __future__ import annotations

import bisect
import math

import numpy as np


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
        # the same as Python floats: the per-step scalar math below is several times faster on them
        self._pts, self._seg = float_rows(self.points), float_rows(self.seg)
        self._len, self._arc = self.seglen.tolist(), self.arclength.tolist()
        self.radius = radius
        self.window = window
        self.index = 0  # segment of the current WP
        self.frac = 0.0  # position of the WP within it, in [0, 1]
        self._near = 0  # segment of the vehicle's projection

    def continue_from(self, other: TravelingWaypoint) -> None:
        """Take over `other`'s place along the path: for a copy of its path with the same
        segments, moved (the terminal correction, sim/active_plan.py)."""
        self.index, self.frac, self._near = other.index, other.frac, other._near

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
        R2 = self.radius**2
        i, f0 = self.index, self.frac
        while i < len(self._seg):
            (a0, a1, a2), (d0, d1, d2) = self._pts[i], self._seg[i]
            e0, e1, e2 = a0 - c0, a1 - c1, a2 - c2
            A = d0 * d0 + d1 * d1 + d2 * d2  # |a + t d - c|^2 = R^2
            Bh = d0 * e0 + d1 * e1 + d2 * e2
            C = e0 * e0 + e1 * e1 + e2 * e2 - R2
            disc = Bh * Bh - A * C
            if disc < 0.0:
                break  # this segment misses the sphere: never jump ahead across a gap
            t = (-Bh + math.sqrt(disc)) / A  # the larger root: where the path leaves the sphere
            if t > 1.0:
                i, f0 = i + 1, 0.0  # the segment ends inside the sphere: walk on
                continue
            if t >= f0:
                self.index, self.frac = i, t
                return (a0 + t * d0, a1 + t * d1, a2 + t * d2)
            if i == self.index:  # the WP is already ahead of the sphere: hold it
                f = self.frac
                return (a0 + f * d0, a1 + f * d1, a2 + f * d2)
            break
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
        """Arclength and point of the vehicle's place on the path: its projection, tracked from
        the last call by walking segment to segment (the vehicle moves a fraction of a segment
        per step), never past the WP."""
        c0, c1, c2 = position
        pts, seg, L = self._pts, self._seg, self._len
        j = self._near
        (a0, a1, a2), (d0, d1, d2) = pts[j], seg[j]
        t = ((c0 - a0) * d0 + (c1 - a1) * d1 + (c2 - a2) * d2) / (L[j] * L[j])  # the projection's fraction along segment j
        if t > 1.0:
            while t > 1.0 and j < self.index:  # walk forward ...
                j += 1
                (a0, a1, a2), (d0, d1, d2) = pts[j], seg[j]
                t = ((c0 - a0) * d0 + (c1 - a1) * d1 + (c2 - a2) * d2) / (L[j] * L[j])
        else:
            while t < 0.0 and j > 0:  # ... or back, never both (a corner's gap would loop)
                j -= 1
                (a0, a1, a2), (d0, d1, d2) = pts[j], seg[j]
                t = ((c0 - a0) * d0 + (c1 - a1) * d1 + (c2 - a2) * d2) / (L[j] * L[j])
        self._near = j
        t = min(max(t, 0.0), 1.0)
        return self._arc[j] + t * L[j], (a0 + t * d0, a1 + t * d1, a2 + t * d2)
