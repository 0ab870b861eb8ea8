"""control/jit.py computes as CPython 3.11 does: its hypot equals math.hypot and its square
equals x ** 2 (libm's pow) on random arguments over the whole range and on the edge cases,
where numba's own math.hypot and a folded x * x do not (so the check can fail: both differ
from CPython somewhere in the same draw)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from auvdock.control import jit
from auvdock.control.jit import hypot, square


@njit
def _numba_hypot(a, b):
    return math.hypot(a, b)


def _args(n: int) -> tuple[list[float], list[float]]:
    rng = np.random.default_rng(23)
    scale = 10.0 ** rng.uniform(-310, 290, n)
    x = rng.normal(0.0, 1.0, n) * scale
    y = x * 10.0 ** rng.uniform(-9, 9, n) * rng.choice([-1.0, 1.0], n)
    return x.tolist(), y.tolist()


def test_hypot_is_cpythons():
    x, y = _args(200_000)
    edges = [(0.0, 0.0), (-0.0, 3.0), (math.inf, 1.0), (1.0, -math.inf), (math.nan, 1.0), (math.nan, math.inf), (5e-324, 5e-324), (1.7e308, 1.7e308)]
    for a, b in [*zip(x, y, strict=True), *edges]:
        r, want = hypot(a, b), math.hypot(a, b)
        assert r == want or (math.isnan(r) and math.isnan(want)), (a, b, r, want)
    assert sum(_numba_hypot(a, b) != math.hypot(a, b) for a, b in zip(x[:20_000], y[:20_000], strict=True)) > 0


def test_square_is_cpythons_pow():
    x = [*np.random.default_rng(5).normal(0.0, 1.0, 200_000).tolist(), 0.0, -0.0, 1e-160, -3.0, 1e154]
    assert all(square(v, 2.0) == v**2 for v in x)
    assert sum(v * v != v**2 for v in x) > 0  # x * x is not the same: the check can fail


def test_a_kernels_cache_goes_stale_with_any_module_of_control_or_sim(tmp_path):
    """numba checks only a kernel's own file: its stamp also holds the digest of every module
    of control/ and sim/, which an edit to a kernel or to a module whose constants kernels
    read (control/signals.py's SP_* indices) changes, and an edit outside them does not."""
    for folder in ("control", "sim", "guidance"):
        (tmp_path / folder).mkdir()
        for path in (jit.PACKAGE / folder).glob("*.py"):
            (tmp_path / folder / path.name).write_bytes(path.read_bytes())
    assert jit.kernels_digest(tmp_path) == jit.KERNELS
    with open(tmp_path / "guidance" / "idvd.py", "a") as f:  # no kernel reads it
        f.write("# an edit\n")
    assert jit.kernels_digest(tmp_path) == jit.KERNELS
    for edited in ("control/signals.py", "control/smc.py"):  # constants only; the control law
        before = jit.kernels_digest(tmp_path)
        with open(tmp_path / edited, "a") as f:
            f.write("# an edit\n")
        assert jit.kernels_digest(tmp_path) != before, edited
    assert hypot._cache._cache_file._source_stamp[1] == jit.KERNELS  # the stamp numba compares
