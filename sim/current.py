"""The water's velocity field c(p, t): what the vehicle drifts in (world NED, m/s).

A `CurrentSpec` is what a scenario's `[current]` table asks for; `CurrentSpec.field(seed,
T)` realises it for one run as a `CurrentField`, the sum of up to four parts

    c(p, t) = c0 + tide(t) + series(t) + profile(z) + grid(x, y, z)

evaluated by one compiled routine (`current_at`, called by the hydrodynamics every
physics step at the vehicle's centre of buoyancy), which also gives the local rate
dc/dt and the gradient J = dc/dp that the added-mass and Froude-Krylov forces and the
fluid's rotation need (sim/hydrodynamics.py). The models:

- `constant`: c0 (the paper's Eqs. 1-2: a constant, irrotational current).
- `gauss_markov`: Fossen's first-order Gauss-Markov process (Handbook of Marine Craft
  Hydrodynamics and Motion Control, Sec. 8.3: V' + mu V = w, V clipped to [Vmin, Vmax])
  on the speed and, with its own sigma, on the direction, about the mean `c0`;
  discretised exactly, x_{k+1} = m + a (x_k - m) + sigma sqrt(1 - a^2) n_k with a =
  exp(-h / tau), started from its stationary distribution and seeded from the run's seed.
- `stratified`: a depth profile (a table depth -> (north, east), linear between rows and
  held beyond the ends; or a power or log law from the surface value down to the
  seabed), optionally with a zero-mean Gauss-Markov perturbation on each horizontal
  component on top.
- `tidal`: a rectilinear tide about a mean, c0 + A sin(2 pi t / P + phase) along an
  axis (the axis may differ from the mean's direction, so speed and direction both vary).
- `grid`: samples on a regular 3-D grid (a CSV file), trilinear between them and held at
  the grid's faces beyond it (the scenario loader refuses a grid that does not cover the
  route).

Decisions:
- A first-order Gauss-Markov process has no derivative (V' is white noise), yet the
  added-mass and Froude-Krylov forces need the water's acceleration. We sample it every
  `GM_STEP_S` = 1 s and interpolate linearly: the current is resolved to 1 s, and its
  acceleration is the slope between samples (one-sigma sigma sqrt(2 / (tau h)): 0.018
  m/s^2 for sigma = 0.1 m/s, tau = 60 s). Sampled at the 10 ms physics step it would be
  0.18 m/s^2 of white noise, about 12 N on the vehicle's 66 kg of surge inertia: not a
  current any instrument records.
- The direction's default one-sigma is sigma / |c0| (radians): the cross-stream
  one-sigma then equals the along-stream one. Its default bounds: none. The speed's
  default bounds: [0, |c0| + 3 sigma].
- Only the current's horizontal parts vary in the analytic models; a grid may give a
  vertical component too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .jit import compiled

MODELS = ("constant", "gauss_markov", "stratified", "tidal", "grid")
LAWS = ("table", "power", "log")
GM_STEP_S = 1.0  # s, the Gauss-Markov process's sample step (see the decisions above)
CURRENT_STREAM = 0x19C  # the current's random stream: default_rng([seed, CURRENT_STREAM])
PROFILE_STEP_M = 0.25  # m, the depth step a power or log law is tabulated at
OUT = 15  # current_at's output: c (3), dc/dt (3), J row-major (9)


@compiled
def current_at(spec, series, profile, grid, x, y, z, t, out) -> None:
    """c, dc/dt (local rate) and J = dc/dp at (x, y, z, t) into out (15).

    spec: c0 (3), tide amplitude, axis (cos, sin), omega, phase, series t0, step, grid
    origin (3), grid spacing (3); series (n, 2) north/east samples; profile (m, 3) rows
    (z, north, east), depths increasing; grid (nx, ny, nz, 3)."""
    for i in range(OUT):
        out[i] = 0.0
    out[0], out[1], out[2] = spec[0], spec[1], spec[2]
    if spec[3] != 0.0:  # the tide
        ph = spec[6] * t + spec[7]
        s, c = spec[3] * math.sin(ph), spec[3] * spec[6] * math.cos(ph)
        out[0] += spec[4] * s
        out[1] += spec[5] * s
        out[3] += spec[4] * c
        out[4] += spec[5] * c
    n = series.shape[0]
    if n > 0:  # a sampled time series, linear between samples, held beyond them
        f = (t - spec[8]) / spec[9]
        k = min(max(int(math.floor(f)), 0), n - 2) if n > 1 else 0
        fr = min(max(f - k, 0.0), 1.0) if n > 1 else 0.0
        k1 = min(k + 1, n - 1)
        inside = 0.0 < f < n - 1
        for j in range(2):
            a, b = series[k, j], series[k1, j]
            out[j] += a + fr * (b - a)
            if inside:
                out[3 + j] += (b - a) / spec[9]
    m = profile.shape[0]
    if m > 0:  # a depth profile, linear between rows, held beyond them
        k = 0
        while k < m - 2 and profile[k + 1, 0] <= z:
            k += 1
        z0, z1 = profile[k, 0], profile[min(k + 1, m - 1), 0]
        dz = z1 - z0
        fr = min(max((z - z0) / dz, 0.0), 1.0) if dz > 0 else 0.0
        inside = dz > 0 and profile[0, 0] < z < profile[m - 1, 0]
        for j in range(2):
            a, b = profile[k, 1 + j], profile[min(k + 1, m - 1), 1 + j]
            out[j] += a + fr * (b - a)
            if inside:
                out[6 + 3 * j + 2] += (b - a) / dz
    if grid.shape[0] > 0:
        _trilinear(spec, grid, x, y, z, out)


@compiled
def _cell(p, origin, spacing, size):
    """The cell index, the fraction within it (held at the faces) and 1.0 inside, 0.0 beyond."""
    f = (p - origin) / spacing
    k = min(max(int(math.floor(f)), 0), size - 2)
    return k, min(max(f - k, 0.0), 1.0), 1.0 if 0.0 < f < size - 1 else 0.0


@compiled
def _trilinear(spec, grid, x, y, z, out) -> None:
    """The grid's part of current_at: trilinear value and gradient, held at its faces."""
    i, fx, ix = _cell(x, spec[10], spec[13], grid.shape[0])
    j, fy, iy = _cell(y, spec[11], spec[14], grid.shape[1])
    k, fz, iz = _cell(z, spec[12], spec[15], grid.shape[2])
    for comp in range(3):
        c000, c100 = grid[i, j, k, comp], grid[i + 1, j, k, comp]
        c010, c110 = grid[i, j + 1, k, comp], grid[i + 1, j + 1, k, comp]
        c001, c101 = grid[i, j, k + 1, comp], grid[i + 1, j, k + 1, comp]
        c011, c111 = grid[i, j + 1, k + 1, comp], grid[i + 1, j + 1, k + 1, comp]
        # along x, then y, then z
        c00, c10 = c000 + fx * (c100 - c000), c010 + fx * (c110 - c010)
        c01, c11 = c001 + fx * (c101 - c001), c011 + fx * (c111 - c011)
        c0, c1 = c00 + fy * (c10 - c00), c01 + fy * (c11 - c01)
        out[comp] += c0 + fz * (c1 - c0)
        dx0, dx1 = (1 - fy) * (c100 - c000) + fy * (c110 - c010), (1 - fy) * (c101 - c001) + fy * (c111 - c011)
        out[6 + 3 * comp] += ix * ((1 - fz) * dx0 + fz * dx1) / spec[13]
        out[6 + 3 * comp + 1] += iy * ((1 - fz) * (c10 - c00) + fz * (c11 - c01)) / spec[14]
        out[6 + 3 * comp + 2] += iz * (c1 - c0) / spec[15]


@dataclass(frozen=True)
class CurrentField:
    """One run's current: the arrays `current_at` reads (see its docstring)."""

    model: str
    spec: np.ndarray
    series: np.ndarray
    profile: np.ndarray
    grid: np.ndarray

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self.spec, self.series, self.profile, self.grid

    def sample(self, t: float, position) -> np.ndarray:
        """c, dc/dt, J (15) at a world position and time."""
        out = np.empty(OUT)
        current_at(self.spec, self.series, self.profile, self.grid, float(position[0]), float(position[1]), float(position[2]), float(t), out)
        return out

    def velocity(self, t: float, position) -> np.ndarray:
        """The water's velocity (3, world NED) at a position and time."""
        return self.sample(t, position)[:3]

    @property
    def uniform(self) -> bool:
        """Constant in time and space (the paper's current)."""
        return self.model == "constant"


def _spec(c0=(0.0, 0.0, 0.0), tide=(0.0, 1.0, 0.0, 0.0, 0.0), series_t0=0.0, step=1.0, origin=(0.0, 0.0, 0.0), spacing=(1.0, 1.0, 1.0)) -> np.ndarray:
    return np.array([*c0, *tide, series_t0, step, *origin, *spacing], dtype=float)


_EMPTY2, _EMPTY3, _EMPTY_GRID = np.zeros((0, 2)), np.zeros((0, 3)), np.zeros((0, 0, 0, 3))


def gauss_markov_series(rng, mean: float, sigma: float, tau: float, n: int, step: float, lo: float = -math.inf, hi: float = math.inf) -> np.ndarray:
    """n samples, `step` apart, of Fossen's first-order Gauss-Markov process about `mean`
    (one-sigma `sigma`, time constant `tau`), started from its stationary distribution,
    each sample clipped to [lo, hi]."""
    a = math.exp(-step / tau)
    kick = sigma * math.sqrt(1.0 - a * a)
    w = rng.normal(0.0, 1.0, n)
    x = np.empty(n)
    x[0] = min(max(mean + sigma * w[0], lo), hi)
    for k in range(1, n):
        x[k] = min(max(mean + a * (x[k - 1] - mean) + kick * w[k], lo), hi)
    return x


@dataclass(frozen=True)
class CurrentSpec:
    """A scenario's `[current]`, validated by the scenario loader (docs/scenarios.md).

    `mean`: c0 (north, east), the constant, the Gauss-Markov and the tide's mean, or a
    law's surface value. Angles in radians."""

    model: str = "constant"
    mean: tuple[float, float] = (0.0, 0.0)
    known: bool = True
    sigma: float = 0.0  # m/s, Gauss-Markov one-sigma (speed; per component on a profile)
    direction_sigma: float | None = None  # rad; None: sigma / |mean|
    time_constant: float = 60.0  # s
    min_speed: float = 0.0  # m/s
    max_speed: float | None = None  # m/s; None: |mean| + 3 sigma
    profile: tuple = ()  # ((z, north, east), ...) for a table profile
    law: str = "table"
    exponent: float = 1.0 / 7.0
    roughness: float = 0.01  # m, the log law's z0
    seabed: float = math.inf  # m, where a law's speed reaches zero
    amplitude: float = 0.0  # m/s, the tide's
    axis: float | None = None  # rad, the tide's axis; None: the mean's direction
    period: float = 44712.0  # s, M2 (12.42 h)
    phase: float = 0.0  # rad
    grid: tuple | None = None  # (origin (3), spacing (3), samples (nx, ny, nz, 3)) of a grid file

    @property
    def speed_bounds(self) -> tuple[float, float]:
        speed = math.hypot(*self.mean)
        return self.min_speed, (speed + 3.0 * self.sigma) if self.max_speed is None else self.max_speed

    @property
    def direction(self) -> float:
        return math.atan2(self.mean[1], self.mean[0])

    def profile_table(self) -> np.ndarray:
        """(m, 3) rows (z, north, east): the table, or the law tabulated to the seabed."""
        if self.model != "stratified":
            return _EMPTY3
        if self.law == "table":
            return np.array(self.profile, dtype=float).reshape(-1, 3)
        D = self.seabed
        z = np.linspace(0.0, D, max(2, int(math.ceil(D / PROFILE_STEP_M)) + 1))
        h = np.maximum(D - z, 0.0)  # height above the seabed
        if self.law == "power":
            f = (h / D) ** self.exponent
        else:
            z0 = self.roughness
            f = np.log(np.maximum(h, z0) / z0) / math.log(D / z0)
        return np.column_stack([z, f * self.mean[0], f * self.mean[1]])

    def max_speed_bound(self) -> float:
        """The largest horizontal speed this current can reach (for the load-time check)."""
        speed = math.hypot(*self.mean)
        if self.model == "gauss_markov":
            return self.speed_bounds[1]
        if self.model == "tidal":
            return speed + abs(self.amplitude)
        if self.model == "stratified":
            p = self.profile_table()
            return float(np.max(np.hypot(p[:, 1], p[:, 2]))) + 3.0 * math.sqrt(2.0) * self.sigma
        if self.model == "grid":
            assert self.grid is not None
            return float(np.max(np.linalg.norm(self.grid[2][..., :2], axis=-1)))
        return speed

    def nominal(self, position) -> tuple[float, float]:
        """The current's horizontal expected value at a position at t = 0 (no random draw):
        what the scenario's problem is posed with before a run realises the field."""
        if self.model == "stratified":
            c = CurrentField("stratified", _spec(), _EMPTY2, self.profile_table(), _EMPTY_GRID).velocity(0.0, position)
            return float(c[0]), float(c[1])
        if self.model == "grid":
            c = self.field(0, 0.0).velocity(0.0, position)
            return float(c[0]), float(c[1])
        if self.model == "tidal":
            c = self.field(0, 0.0).velocity(0.0, position)
            return float(c[0]), float(c[1])
        return float(self.mean[0]), float(self.mean[1])

    def field(self, seed: int, duration: float) -> CurrentField:
        """The field of one run of `duration` s (its random parts drawn from the seed)."""
        rng = np.random.default_rng([int(seed) & 0xFFFFFFFFFFFFFFFF, CURRENT_STREAM])
        n = int(math.ceil(max(duration, 0.0) / GM_STEP_S)) + 2
        if self.model == "constant":
            return CurrentField(self.model, _spec((*self.mean, 0.0)), _EMPTY2, _EMPTY3, _EMPTY_GRID)
        if self.model == "gauss_markov":
            lo, hi = self.speed_bounds
            speed = gauss_markov_series(rng, math.hypot(*self.mean), self.sigma, self.time_constant, n, GM_STEP_S, lo, hi)
            beta_sigma = self.direction_sigma if self.direction_sigma is not None else self.sigma / max(math.hypot(*self.mean), 1e-9)
            beta = gauss_markov_series(rng, self.direction, beta_sigma, self.time_constant, n, GM_STEP_S)
            series = np.column_stack([speed * np.cos(beta), speed * np.sin(beta)])
            return CurrentField(self.model, _spec(step=GM_STEP_S), series, _EMPTY3, _EMPTY_GRID)
        if self.model == "stratified":
            series = _EMPTY2
            if self.sigma > 0:
                series = np.column_stack([gauss_markov_series(rng, 0.0, self.sigma, self.time_constant, n, GM_STEP_S) for _ in range(2)])
            return CurrentField(self.model, _spec(step=GM_STEP_S), series, self.profile_table(), _EMPTY_GRID)
        if self.model == "tidal":
            axis = self.direction if self.axis is None else self.axis
            tide = (self.amplitude, math.cos(axis), math.sin(axis), 2.0 * math.pi / self.period, self.phase)
            return CurrentField(self.model, _spec((*self.mean, 0.0), tide), _EMPTY2, _EMPTY3, _EMPTY_GRID)
        if self.model == "grid":
            assert self.grid is not None
            origin, spacing, samples = self.grid
            return CurrentField(self.model, _spec(origin=origin, spacing=spacing), _EMPTY2, _EMPTY3, np.ascontiguousarray(samples, dtype=float))
        raise ValueError(f"unknown current model {self.model!r} (have: {', '.join(MODELS)})")


def constant_field(current=(0.0, 0.0, 0.0)) -> CurrentField:
    """A constant current (north, east[, down])."""
    c = tuple(float(v) for v in current) + (0.0,) * (3 - len(current))
    return CurrentField("constant", _spec(c), _EMPTY2, _EMPTY3, _EMPTY_GRID)


def series_field(samples, step: float, model: str = "series") -> CurrentField:
    """A current uniform in space whose (north, east) samples, `step` s apart from t = 0,
    are joined linearly (a recorded current; the tests' ramps)."""
    return CurrentField(model, _spec(step=step), np.asarray(samples, dtype=float).reshape(-1, 2), _EMPTY3, _EMPTY_GRID)


MAX_GRID_BYTES = 16 << 20  # a grid current file's largest size


def read_grid(path) -> tuple[tuple, tuple, np.ndarray]:
    """A grid file: CSV with a header naming the columns x, y, z, vn, ve, vd (any order),
    one row per sample of a regular grid (each axis's values evenly spaced, every
    combination once). Returns (origin, spacing, samples (nx, ny, nz, 3)); raises
    ValueError with the reason (the loader adds the file and the key). A regular file of at
    most MAX_GRID_BYTES (16 MiB: about 300 000 samples), so a device or a huge file is
    refused before it is read (/dev/zero filled the memory)."""
    import csv
    import os
    import stat

    info = os.stat(path)  # FileNotFoundError for a missing file: the loader says so
    if stat.S_ISDIR(info.st_mode):
        raise ValueError("is a folder, not a grid file")
    if not stat.S_ISREG(info.st_mode):
        raise ValueError("is not a regular file")
    if info.st_size > MAX_GRID_BYTES:
        raise ValueError(f"larger than {MAX_GRID_BYTES >> 20} MiB: not a grid current (at most about 300 000 samples)")
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError("is empty")
    header = [h.strip() for h in rows[0]]
    need = ("x", "y", "z", "vn", "ve", "vd")
    if sorted(header) != sorted(need):
        raise ValueError(f"needs the header columns {', '.join(need)}, got {', '.join(header)}")
    order = [header.index(k) for k in need]
    data = []
    for i, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        if len(row) != len(header):
            raise ValueError(f"line {i}: {len(row)} values, the header has {len(header)}")
        try:
            values = [float(row[j]) for j in order]
        except ValueError:
            raise ValueError(f"line {i}: not a number") from None
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"line {i}: a value is not finite (point x = {values[0]:g}, y = {values[1]:g}, z = {values[2]:g})")
        data.append(values)
    a = np.array(data, dtype=float).reshape(-1, 6)
    axes = [np.unique(a[:, k]) for k in range(3)]
    shape = tuple(len(ax) for ax in axes)
    if min(shape) < 2:
        raise ValueError(f"needs at least 2 values along each of x, y, z, got {shape[0]} x {shape[1]} x {shape[2]}")
    spacing = []
    for name, ax in zip("xyz", axes, strict=True):
        d = np.diff(ax)
        if not np.allclose(d, d[0], rtol=1e-6, atol=1e-9):
            raise ValueError(f"not a regular grid: the {name} values are not evenly spaced")
        spacing.append(float(d[0]))
    if len(a) != shape[0] * shape[1] * shape[2]:
        raise ValueError(f"not rectangular: {len(a)} samples for a {shape[0]} x {shape[1]} x {shape[2]} grid")
    index = [np.rint((a[:, k] - axes[k][0]) / spacing[k]).astype(int) for k in range(3)]
    samples = np.full((*shape, 3), np.nan)
    samples[index[0], index[1], index[2]] = a[:, 3:]
    if np.isnan(samples).any():
        raise ValueError(f"not rectangular: {len(a)} samples but some of the {shape[0]} x {shape[1]} x {shape[2]} points repeat")
    return tuple(float(ax[0]) for ax in axes), tuple(spacing), samples


def grid_covers(grid, lo, hi) -> bool:
    """The grid's box holds the box [lo, hi] (3 each)."""
    origin, spacing, samples = grid
    top = [o + s * (n - 1) for o, s, n in zip(origin, spacing, samples.shape[:3], strict=True)]
    return all(o - 1e-9 <= a and b <= t + 1e-9 for o, t, a, b in zip(origin, top, lo, hi, strict=True))
