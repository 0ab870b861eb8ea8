"""Thrust and fin allocation derived from the vehicle's geometry.

Every thruster and fin is a force along its axis `a` at its point `r` in the body frame,
so it contributes the column [a ; r x a] of the body wrench (X, Y, Z, K, M, N) per unit
force (thrusters, N) or per u^2 rad (fins, lift k u^2 delta).

`ThrustAllocator` solves the thrusters' share of a wrench by the weighted pseudo-inverse
f = D (B D)^+ tau, D = diag(limits): exact when the thrusters span the requested rows,
least squares when they do not, and, when they are redundant, the solution with the
smallest sum of (f_i / f_max_i)^2, so each thruster carries in proportion to its
capability. Saturation: a thruster the solution drives past its limit is held at the
limit and the rest of the wrench is solved again over the others, until none exceeds
(redistributed pseudo-inverse). Decision: the rows asked of the thrusters are X, Y, Z,
M, N; roll is left to the fins and the hull's righting moment (a torpedo's thrusters sit
on its centreline and have no roll authority).

`FinAllocator` gives the fins the roll and pitch moments: for each requested row a
deflection pattern (the pseudo-inverse's column: on a cruciform tail, differential
deflection of all four for roll, the stern planes together for pitch) with an amplitude
limited to half the servo travel at the current speed, the rest of the moment going to
the thrusters (their lift grows with u^2: little at 0.3-0.5 m/s).

Pure Python per call (a few multiply-adds): the matrices are precomputed once, and entries
below 1e-12 of the largest are structural zeros and dropped.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

ROWS = ("X", "Y", "Z", "K", "M", "N")
THRUSTER_ROWS = (0, 1, 2, 4, 5)  # X, Y, Z, M, N
FIN_ROWS = (3, 4)  # K, M


def wrench_columns(positions: Sequence, axes: Sequence) -> np.ndarray:
    """6 x n: the body wrench [a ; r x a] of a unit force along each axis a at each point r."""
    a = np.asarray(axes, dtype=float).reshape(-1, 3)
    r = np.asarray(positions, dtype=float).reshape(-1, 3)
    return np.vstack([a.T, np.cross(r, a).T])


def _sparse_rows(P: np.ndarray) -> tuple[tuple[tuple[int, float], ...], ...]:
    """Each row of P as its (column, value) pairs, structural zeros dropped."""
    tol = 1e-12 * float(np.max(np.abs(P))) if P.size else 0.0
    return tuple(tuple((j, float(v)) for j, v in enumerate(row) if abs(v) > tol) for row in P)


class ThrustAllocator:
    """Thrusts (n) for a wrench on `rows`, within +-limits, by the redistributed weighted pseudo-inverse."""

    def __init__(self, positions: Sequence, axes: Sequence, limits: Sequence[float], rows: Sequence[int] = THRUSTER_ROWS):
        self.rows = tuple(rows)
        self.B = wrench_columns(positions, axes)[list(self.rows)]
        self.limits = np.asarray(limits, dtype=float)
        if self.B.shape[1] != len(self.limits) or not np.all(self.limits > 0):
            raise ValueError("one positive limit per thruster")
        self._P = _sparse_rows(self._pinv(np.arange(len(self.limits))))
        self._lim = self.limits.tolist()

    def _pinv(self, free: np.ndarray) -> np.ndarray:
        """D (B D)^+ over the thrusters `free`: the weighted pseudo-inverse (len(free) x rows)."""
        D = self.limits[free]
        return D[:, None] * np.linalg.pinv(self.B[:, free] * D)

    def allocate(self, tau: Sequence[float]) -> list[float]:
        """Thrusts for the wrench `tau` (one value per row), each within its limit."""
        f = []
        for row, hi in zip(self._P, self._lim, strict=True):
            s = 0.0
            for j, c in row:
                s += c * tau[j]
            f.append(s)
            if s > hi or s < -hi:
                return self._redistribute(np.asarray(tau, dtype=float))
        return f

    def _redistribute(self, tau: np.ndarray) -> list[float]:
        """Hold every thruster past its limit at the limit, solve the rest again; repeat."""
        out = self._pinv(np.arange(len(self.limits))) @ tau
        free = np.ones(len(out), dtype=bool)
        while True:
            over = free & (np.abs(out) > self.limits)
            if not over.any():
                return out.tolist()
            out[over] = np.copysign(self.limits[over], out[over])
            free &= ~over
            idx = np.flatnonzero(free)
            if not len(idx):
                return out.tolist()
            rest = tau - self.B[:, ~free] @ out[~free]
            out[idx] = self._pinv(idx) @ rest

    def wrench(self, f: Sequence[float]) -> np.ndarray:
        """The wrench (on `rows`) the thrusts f give."""
        return self.B @ np.asarray(f, dtype=float)


class FinAllocator:
    """Fin angles for moments on `rows` at speed u: one deflection pattern per row, each
    within half the travel; returns the angles and the moments left for the thrusters."""

    def __init__(self, positions: Sequence, axes: Sequence, lift: float, travel: float, rows: Sequence[int] = FIN_ROWS):
        self.rows = tuple(rows)
        self.B = lift * wrench_columns(positions, axes)[list(self.rows)]  # per u^2 rad
        P = np.linalg.pinv(self.B)  # n_fins x rows
        peak = np.max(np.abs(P), axis=0)
        able = peak > 1e-12 * max(float(np.max(peak)), 1e-300)  # rows the fins cannot move get no pattern
        # pattern j: unit largest deflection; gain: moment per u^2 of one unit of it (0: none)
        self.patterns = _sparse_rows((P / np.where(able, peak, 1.0)).T * able[:, None])
        self.gains = np.where(able, 1.0 / np.where(able, peak, 1.0), 0.0).tolist()
        self.half = 0.5 * travel
        self.n = self.B.shape[1]

    def allocate(self, moments: Sequence[float], u2: float) -> tuple[list[float], list[float]]:
        """(fin angles, moments the fins do not give) for `moments` on `rows` at u^2 = u2."""
        delta = [0.0] * self.n
        rest = []
        half = self.half
        for pattern, gain, m in zip(self.patterns, self.gains, moments, strict=True):
            if not gain:
                rest.append(m)
                continue
            d = m / (gain * u2)
            d = half if d > half else (-half if d < -half else d)
            for i, c in pattern:
                delta[i] += c * d
            rest.append(m - gain * u2 * d)
        return delta, rest
