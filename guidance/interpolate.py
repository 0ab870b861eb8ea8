"""The Interpolator of Fig. 3 (Sec. 5.2): piecewise cubic Hermite (PCHIP) interpolation of a
trajectory's states and controls, from its N uneven nodes to M evenly spaced ones.

PCHIP (Fritsch and Carlson 1980, with the Fritsch-Butland slopes): at an interior node the
slope is 0 where the neighbouring secants differ in sign or one is 0, else their weighted
harmonic mean, 1/d_k = (w1/m_(k-1) + w2/m_k) / (w1 + w2), w1 = 2 h_k + h_(k-1), w2 = h_k +
2 h_(k-1); at an end the one-sided three-point estimate, set to 0 where its sign is not the
first secant's and limited to 3 m_0 where the first two secants differ in sign (Moler,
Numerical Computing with MATLAB, Sec. 3.6). Between nodes the cubic Hermite polynomial of
the two values and slopes, evaluated in powers of s = t - t_k.

Decision: written here, not taken from scipy.interpolate (which costs every process that
flies a run about 0.3 s of import): the same formulas in the same order of operations as
scipy's PchipInterpolator, so the numbers are those it gives, bit for bit (tested against
it in tests/guidance/test_interpolate.py)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .trajectory import Trajectory


@dataclass(frozen=True)
class Resampled:
    """States (M, 7) and controls (M, 3) at M evenly spaced times t (M,)."""

    t: np.ndarray
    states: np.ndarray
    controls: np.ndarray


def _end_slope(h0, h1, m0, m1) -> np.ndarray:
    """The slope at an end node from its two secants (the module docstring)."""
    d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    wrong_sign = np.sign(d) != np.sign(m0)
    limited = ~wrong_sign & (np.sign(m0) != np.sign(m1)) & (np.abs(d) > 3.0 * np.abs(m0))
    d[wrong_sign] = 0.0
    d[limited] = 3.0 * m0[limited]
    return d


def pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The slopes (n, columns) at the nodes x (n,) of the values y (n, columns)."""
    h = (x[1:] - x[:-1])[:, None]
    m = (y[1:] - y[:-1]) / h
    d = np.zeros_like(y)
    if len(x) == 2:  # one interval: the line
        d[0] = d[1] = m[0]
        return d
    sm = np.sign(m)
    flat = (sm[1:] != sm[:-1]) | (m[1:] == 0) | (m[:-1] == 0)
    w1, w2 = 2 * h[1:] + h[:-1], h[1:] + 2 * h[:-1]
    with np.errstate(divide="ignore", invalid="ignore"):  # where a secant is 0: flat, excluded below
        harmonic = (w1 / m[:-1] + w2 / m[1:]) / (w1 + w2)
    d[1:-1][~flat] = 1.0 / harmonic[~flat]
    d[0] = _end_slope(h[0], h[1], m[0], m[1])
    d[-1] = _end_slope(h[-1], h[-2], m[-1], m[-2])
    return d


class Pchip:
    """The PCHIP interpolant of values y (n, columns) at strictly increasing times x (n,);
    called with times (1-D), the values there (nan outside [x_0, x_(n-1)])."""

    def __init__(self, x, y):
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if x.ndim != 1 or len(x) < 2 or y.shape[0] != len(x):
            raise ValueError(f"PCHIP needs at least 2 times and one row of values per time, got {x.shape} and {y.shape}")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise ValueError("PCHIP needs finite times and values")
        h = np.diff(x)
        if np.any(h <= 0):
            raise ValueError("PCHIP needs strictly increasing times")
        d = pchip_slopes(x, y)
        hr = h[:, None]
        secant = np.diff(y, axis=0) / hr
        e = (d[:-1] + d[1:] - 2 * secant) / hr
        self.x = x
        # each interval's cubic in powers of s = t - x_k: c3 s^3 + c2 s^2 + c1 s + c0
        self._c3, self._c2, self._c1, self._c0 = e / hr, (secant - d[:-1]) / hr - e, d[:-1], y[:-1]

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        x = self.x
        k = np.clip(np.searchsorted(x, t, side="right") - 1, 0, len(x) - 2)  # intervals [x_k, x_k+1), the last closed
        s = (t - x[k])[:, None]
        s2 = s * s
        out = 0.0 + self._c0[k] + self._c1[k] * s  # 0.0 + : a -0.0 value is 0.0, as scipy's sum from 0 gives
        out = out + self._c2[k] * s2
        out = out + self._c3[k] * (s2 * s)
        outside = ~((x[0] <= t) & (t <= x[-1]))
        if outside.any():
            out[outside] = np.nan
        return out


def pchip(traj: Trajectory) -> Pchip:
    """One shape-preserving interpolant of [states | controls] (10 columns) over time."""
    return Pchip(traj.t, np.hstack([traj.states, traj.controls]))


def resample(traj: Trajectory, M: int) -> Resampled:
    """The trajectory at M >= 2 evenly spaced times from its first to its last node."""
    if M < 2:
        raise ValueError(f"M must be >= 2, got {M}")
    t = np.linspace(traj.t[0], traj.t[-1], M)
    values = pchip(traj)(t)
    return Resampled(t=t, states=values[:, :7], controls=values[:, 7:])
