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

Compiled per call (control/jit.py: a few multiply-adds, the same numbers bit for bit as
the Python they replaced): the matrices are precomputed once into a flat table per
allocator (`table`, read by the kernels `thrusts_within`, `room_within` and `fin_angles`,
which control/smc.py's control law and sim/tick.py's compiled tick call), and entries
below 1e-12 of the largest are structural zeros and dropped (a mask beside each
coefficient: a dropped entry adds nothing, not 0 * tau). Only a saturated allocation's
redistribution (`_redistribute`, pseudo-inverses in numpy) stays in Python.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .jit import compiled

ROWS = ("X", "Y", "Z", "K", "M", "N")
THRUSTER_ROWS = (0, 1, 2, 4, 5)  # X, Y, Z, M, N
FIN_ROWS = (3, 4)  # K, M
# With a thruster lost, rows the thrusters left cannot all give are traded by least squares
# weighted per row (X, Y, Z, M, N): pitch and heading first, heave and sway last. A lone
# vertical thruster that heaved would pitch the hull past what the stern planes and the
# righting moment hold at 0.4 m/s (offline seed 1000: the vehicle flipped with Z first), so
# it holds pitch and the controller changes depth by pitching (control/smc.py); a lone
# lateral thruster turns the vehicle and leaves the cross-track error to the heading.
DEGRADED_ROW_WEIGHTS = (1.0, 0.1, 1.0, 10.0, 10.0)


def wrench_columns(positions: Sequence, axes: Sequence) -> np.ndarray:
    """6 x n: the body wrench [a ; r x a] of a unit force along each axis a at each point r."""
    a = np.asarray(axes, dtype=float).reshape(-1, 3)
    r = np.asarray(positions, dtype=float).reshape(-1, 3)
    return np.vstack([a.T, np.cross(r, a).T])


def _sparse(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """P with its structural zeros set to 0, and the mask (1.0) of the entries kept."""
    tol = 1e-12 * float(np.max(np.abs(P))) if P.size else 0.0
    mask = (np.abs(P) > tol).astype(float)
    return np.where(mask > 0.0, P, 0.0), mask


# ThrustAllocator.table, flat: n, rows, held (1.0/0.0), then offset (rows), start (n),
# limits (n), the pseudo-inverse (n x rows, row-major) and its mask (n x rows)
_T_HEAD = 3


class ThrustAllocator:
    """Thrusts (n) for a wrench on `rows`, within +-limits, by the redistributed weighted pseudo-inverse.

    `held` (index -> force) are thrusters that no longer follow commands (dead: 0 N, or
    stuck): their wrench is fed forward and the rest is solved over the others. Where the
    thrusters left cannot give every row, the pseudo-inverse is a least-squares
    compromise weighted by `row_weights` (`degraded` uses DEGRADED_ROW_WEIGHTS)."""

    def __init__(
        self,
        positions: Sequence,
        axes: Sequence,
        limits: Sequence[float],
        rows: Sequence[int] = THRUSTER_ROWS,
        held: dict[int, float] | None = None,
        row_weights: Sequence[float] | None = None,
    ):
        self.rows = tuple(rows)
        self._geometry = (positions, axes)
        self.B = wrench_columns(positions, axes)[list(self.rows)]
        self.limits = np.asarray(limits, dtype=float)
        n = len(self.limits)
        if self.B.shape[1] != n or not np.all(self.limits > 0):
            raise ValueError("one positive limit per thruster")
        self.held = dict(held or {})
        self._w = np.sqrt(np.asarray(row_weights, dtype=float)) if row_weights is not None else np.ones(len(self.rows))
        self.free = np.array([i for i in range(n) if i not in self.held], dtype=int)
        self._held_f = np.array([self.held.get(i, 0.0) for i in range(n)])
        self.offset = (self.B @ self._held_f).tolist()  # the held thrusters' wrench
        P = np.zeros((n, len(self.rows)))
        if len(self.free):
            P[self.free] = self._pinv(self.free)
        coef, mask = _sparse(P)
        head = [n, len(self.rows), 1.0 if self.held else 0.0]
        self.table = np.concatenate([head, self.offset, self._held_f, self.limits, coef.ravel(), mask.ravel()])

    def degraded(self, held: dict[int, float]) -> ThrustAllocator:
        """The same thrusters with these held as well (a fault declared)."""
        return ThrustAllocator(*self._geometry, self.limits.tolist(), self.rows, {**self.held, **held}, DEGRADED_ROW_WEIGHTS)

    def _pinv(self, free: np.ndarray) -> np.ndarray:
        """D (W B D)^+ W over the thrusters `free`: the weighted pseudo-inverse (len(free) x rows)."""
        D = self.limits[free]
        return D[:, None] * np.linalg.pinv(self._w[:, None] * self.B[:, free] * D) * self._w[None, :]

    def allocate(self, tau: Sequence[float]) -> list[float]:
        """Thrusts for the wrench `tau` (one value per row), each within its limit."""
        f = self.unsaturated(tau)
        return f if f is not None else self._redistribute(np.asarray(tau, dtype=float))

    def unsaturated(self, tau: Sequence[float]) -> list[float] | None:
        """The thrusts for `tau` when none is past its limit, else None (`thrusts_within`)."""
        f = np.empty(len(self.limits))
        return f.tolist() if thrusts_within(self.table, np.asarray(tau, dtype=float), f) else None

    def room(self, tau: Sequence[float], row: int) -> tuple[float, float]:
        """(lo, hi): what may be added to tau[row] (row: an index into `rows`) with no free
        thruster of the unsaturated solution past its limit, the other rows as asked
        (`room_within`)."""
        return room_within(self.table, np.asarray(tau, dtype=float), row)

    def _redistribute(self, tau: np.ndarray) -> list[float]:
        """Hold every free thruster past its limit at the limit, solve the rest again; repeat."""
        out = self._held_f.copy()
        free = np.zeros(len(out), dtype=bool)
        free[self.free] = True
        out[free] = self._pinv(self.free) @ tau
        fixed = ~free  # thrusters whose force is set: held, or at a limit
        while True:
            over = free & (np.abs(out) > self.limits)
            if not over.any():
                return out.tolist()
            out[over] = np.copysign(self.limits[over], out[over])
            free &= ~over
            idx = np.flatnonzero(free)
            if not len(idx):
                return out.tolist()
            saturated = ~free & ~fixed
            rest = tau - self.B[:, saturated] @ out[saturated]
            out[idx] = self._pinv(idx) @ rest

    def capability(self, row: int) -> float:
        """The largest force (or moment) on rows[row] alone the thrusters can give, the
        held thrusters' share on it counted against it: a unit request scaled until a free
        thruster reaches its limit, times the share of it delivered (least squares)."""
        if not len(self.free):
            return 0.0
        e = np.zeros(len(self.rows))
        e[row] = 1.0
        f = self._pinv(self.free) @ e
        peak = float(np.max(np.abs(f) / self.limits[self.free]))
        if peak <= 0.0:
            return 0.0
        delivered = float(self.B[row, self.free] @ f)
        return max(0.0, delivered / peak - abs(self.offset[row]))

    def wrench(self, f: Sequence[float]) -> np.ndarray:
        """The wrench (on `rows`) the thrusts f give."""
        return self.B @ np.asarray(f, dtype=float)


class FinAllocator:
    """Fin angles for moments on `rows` at speed u: one deflection pattern per row, each
    within half the travel; returns the angles and the moments left for the thrusters.

    `held` (index -> angle, rad) are fins stuck at an angle: their moments are fed
    forward and the patterns come from the fins left; `held_wrench` is what the stuck fins
    give on the thrusters' rows X, Y, Z, N per u^2 (their M is in the fins' rows)."""

    def __init__(self, positions: Sequence, axes: Sequence, lift: float, travel: float, rows: Sequence[int] = FIN_ROWS, held: dict[int, float] | None = None):
        self.rows = tuple(rows)
        self._args = (positions, axes, lift, travel)
        cols = lift * wrench_columns(positions, axes)  # 6 x n, per u^2 rad
        self.B = cols[list(self.rows)]
        self.n = self.B.shape[1]
        self.held = dict(held or {})
        angles = np.array([self.held.get(i, 0.0) for i in range(self.n)])
        self._held_moments = (self.B @ angles).tolist()
        self.held_wrench = (cols[[0, 1, 2, 5]] @ angles).tolist()  # X, Y, Z, N per u^2
        free = [i for i in range(self.n) if i not in self.held]
        P = np.zeros((self.n, len(self.rows)))
        if free:
            P[free] = np.linalg.pinv(self.B[:, free])  # n_fins x rows
        peak = np.max(np.abs(P), axis=0)
        able = peak > 1e-12 * max(float(np.max(peak)), 1e-300)  # rows the fins cannot move get no pattern
        # pattern j: unit largest deflection; gain: moment per u^2 of one unit of it (0: none)
        coef, mask = _sparse((P / np.where(able, peak, 1.0)).T * able[:, None])
        self.gains = np.where(able, 1.0 / np.where(able, peak, 1.0), 0.0).tolist()
        self.half = 0.5 * travel
        head = [self.n, len(self.rows), 1.0 if self.held else 0.0, self.half]
        self.table = np.concatenate([head, self.gains, self._held_moments, self.held_wrench, angles, coef.ravel(), mask.ravel()])

    def degraded(self, held: dict[int, float]) -> FinAllocator:
        """The same fins with these stuck as well (a fault declared)."""
        return FinAllocator(*self._args, self.rows, {**self.held, **held})

    def allocate(self, moments: Sequence[float], u2: float) -> tuple[list[float], list[float]]:
        """(fin angles, moments the fins do not give) for `moments` on `rows` at u^2 = u2 (`fin_angles`)."""
        delta, rest = np.empty(self.n), np.empty(len(self.rows))
        fin_angles(self.table, np.asarray(moments, dtype=float), u2, delta, rest)
        return delta.tolist(), rest.tolist()


@compiled
def thrusts_within(table, tau, f) -> bool:
    """ThrustAllocator's unsaturated solution for the wrench `tau` into f: f_i = start_i +
    sum_j P_ij (tau_j - offset_j) over the kept entries in column order (the held
    thrusters' wrench taken off first); False as soon as one is past its limit."""
    n, nr = int(table[0]), int(table[1])
    held = table[2] != 0.0
    offset, start, lim = _T_HEAD, _T_HEAD + nr, _T_HEAD + nr + n
    coef = lim + n
    mask = coef + n * nr
    for i in range(n):
        s = table[start + i]
        for j in range(nr):
            if table[mask + i * nr + j] != 0.0:
                s += table[coef + i * nr + j] * (tau[j] - table[offset + j] if held else tau[j])
        f[i] = s
        hi = table[lim + i]
        if s > hi or s < -hi:
            return False
    return True


@compiled
def room_within(table, tau, row) -> tuple[float, float]:
    """(lo, hi): what may be added to tau[row] with no free thruster of the unsaturated
    solution past its limit, the other rows as asked; the interval always holds 0, so a
    thruster the rest already drives past its limit only forbids driving it further."""
    n, nr = int(table[0]), int(table[1])
    held = table[2] != 0.0
    offset, start, lim = _T_HEAD, _T_HEAD + nr, _T_HEAD + nr + n
    coef = lim + n
    mask = coef + n * nr
    lo, hi = -math.inf, math.inf
    for i in range(n):
        s, p = table[start + i], 0.0
        for j in range(nr):
            if table[mask + i * nr + j] != 0.0:
                c = table[coef + i * nr + j]
                s += c * (tau[j] - table[offset + j] if held else tau[j])
                if j == row:
                    p = c
        if p != 0.0:
            top = table[lim + i]
            a, b = (-top - s) / p, (top - s) / p
            low, high = (b if b < a else a), (b if b > a else a)  # min(a, b), max(a, b)
            lo, hi = (low if low > lo else lo), (high if high < hi else hi)  # max(lo, .), min(hi, .)
    return (0.0 if lo > 0.0 else lo), (0.0 if hi < 0.0 else hi)  # min(lo, 0), max(hi, 0)


# FinAllocator.table, flat: n, rows, held (1.0/0.0), half travel, then gains (rows), the held
# fins' moments (rows), their wrench X, Y, Z, N (4), start angles (n), the patterns
# (rows x n, row-major) and their mask (rows x n)
_F_HEAD = 4


@compiled
def fin_angles(table, moments, u2, delta, rest) -> None:
    """FinAllocator's angles into `delta` and the moments the fins do not give into `rest`:
    per row the pattern's amplitude m / (gain u^2) within half the travel, in row order."""
    n, nr = int(table[0]), int(table[1])
    held, half = table[2] != 0.0, table[3]
    gains, held_m = _F_HEAD, _F_HEAD + nr
    start = held_m + nr + 4
    coef = start + n
    mask = coef + nr * n
    for i in range(n):
        delta[i] = table[start + i]
    for j in range(nr):
        m = moments[j] - u2 * table[held_m + j] if held else moments[j]
        gain = table[gains + j]
        if gain == 0.0:
            rest[j] = m
            continue
        d = m / (gain * u2)
        d = half if d > half else (-half if d < -half else d)
        for i in range(n):
            if table[mask + j * n + i] != 0.0:
                delta[i] += table[coef + j * n + i] * d
        rest[j] = m - gain * u2 * d
