"""numba compilation for the per-tick control kernels (control/, and sim/'s tick that calls
them), and CPython's own float arithmetic where numba's differs from it.

`compiled(f)` is `numba.njit` with numba's on-disk cache (NUMBA_CACHE_DIR if set, else the
module's __pycache__, else the user's cache directory; where no place is writable, compiled
in each process). numba's cache checks only the source of the function it compiled, not the
kernels it calls in other files (sim/tick.py's tick calls kernels of eight) nor the constants
it reads from other modules (control/signals.py's SP_* indices, frozen into the compiled
code), so a kernel or a constant edited in place would leave cached code stale. So each
cached kernel's stamp also holds `KERNELS`, a digest of every module of control/ and sim/
(a constant may come from any of them, through any chain of imports): an edit there
recompiles the kernels on the next run (about 11 s, once), an edit elsewhere none. The stamp is set on numba's cache object
(`_cache._cache_file._source_stamp`, numba 0.68); where numba names it otherwise the
default stamp stays and only the edited file's kernels are recompiled.

A control tick compiled must give the same numbers, bit for bit, as the Python it replaced
(tests/sim/test_seeded_runs.py). Three operations differ between CPython 3.11 and numba:
- `math.hypot`: CPython 3.11 computes it in its own way (Modules/mathmodule.c, vector_norm:
  a scaled sum of squares in double-length arithmetic and one correction step), numba calls
  libm's; they differ in about 0.6% of arguments. `hypot` below is CPython 3.11's algorithm,
  step for step (checked against math.hypot on 2.4 million arguments from subnormal to 1e300,
  zeros, infinities and NaN: no difference).
- `x ** 2`: CPython calls libm's pow(x, 2.0); LLVM folds a constant exponent to x * x, which
  differs from pow in about 0.08% of arguments. `square(x, two)` is libm's pow with the
  exponent read at run time (`two` = 2.0 from an array the compiler cannot see into).
- builtins.min/max and the comparisons: written out as CPython makes them (min(a, b) is
  `b if b < a else a`, max(a, b) `b if b > a else a`), so signed zeros and NaN fall alike.
Everything else a kernel uses (+, -, *, /, %, sqrt, sin, cos, atan2, asin, exp) is IEEE
arithmetic or the same libm call in both; numba does not contract a * b + c into a fused
multiply-add or reorder sums unless fastmath is asked for, which no kernel does.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

from numba import njit

PACKAGE = Path(__file__).resolve().parents[1]  # holds control/ and sim/ (a checkout, or auvdock/ installed)


def kernels_digest(root: Path) -> bytes:
    """SHA-256 of every module of root/control and root/sim, by name and content, in name order."""
    h = hashlib.sha256()
    for folder in ("control", "sim"):
        for path in sorted((root / folder).glob("*.py")):
            h.update(f"{folder}/{path.name}".encode())
            h.update(path.read_bytes())
    return h.digest()


KERNELS = kernels_digest(PACKAGE)


def compiled(f):
    """`f` compiled by numba, cached on disk where numba finds a writable place, its cache
    stale when any kernel's module changes (the module docstring)."""
    try:
        kernel = njit(cache=True)(f)
    except RuntimeError:  # numba: no cache location is writable
        return njit(f)
    cache_file = getattr(getattr(kernel, "_cache", None), "_cache_file", None)
    if cache_file is not None and hasattr(cache_file, "_source_stamp"):
        cache_file._source_stamp = (cache_file._source_stamp, KERNELS)
    return kernel


_SPLIT = 134217729.0  # 2**27 + 1: Veltkamp's split of a double into two halves


@compiled
def square(x: float, two: float) -> float:
    """x ** 2 as CPython computes it (libm's pow); `two` is 2.0, read at run time."""
    return math.pow(x, two)


@compiled
def _dl_square(x: float, csum: float, frac1: float, frac2: float, frac3: float) -> tuple:
    """CPython 3.11's step of vector_norm: x^2 (Dekker's product, Veltkamp's split) added
    to csum without loss, the lost parts into frac1..frac3."""
    t = x * _SPLIT
    hi = t - (t - x)
    lo = x - hi
    a = hi * hi
    old = csum
    csum += a
    frac1 += (old - csum) + a
    a = 2.0 * hi * lo
    old = csum
    csum += a
    frac2 += (old - csum) + a
    frac3 += lo * lo
    return csum, frac1, frac2, frac3


@compiled
def hypot(a: float, b: float) -> float:
    """math.hypot(a, b) as CPython 3.11 computes it (vector_norm), step for step."""
    x0, x1 = abs(a), abs(b)
    if math.isinf(x0) or math.isinf(x1):
        return math.inf
    if math.isnan(x0) or math.isnan(x1):
        return math.nan
    mx = x1 if x1 > x0 else x0
    if mx == 0.0:
        return mx
    _, max_e = math.frexp(mx)
    if max_e < -1023:  # below the normal range: mx * sqrt(sum of (x / mx)^2), as CPython's rescaled call gives
        csum, frac1 = 1.0, 0.0
        for x in (x0 / mx, x1 / mx):
            x = x * x
            old = csum
            csum += x
            frac1 += (old - csum) + x
        return mx * math.sqrt(csum - 1.0 + frac1)
    scale = math.ldexp(1.0, -max_e)
    csum, frac1, frac2, frac3 = _dl_square(x0 * scale, 1.0, 0.0, 0.0, 0.0)
    csum, frac1, frac2, frac3 = _dl_square(x1 * scale, csum, frac1, frac2, frac3)
    h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
    t = h * _SPLIT
    hi = t - (t - h)
    lo = h - hi
    x = -hi * hi
    old = csum
    csum += x
    frac1 += (old - csum) + x
    x = -2.0 * hi * lo
    old = csum
    csum += x
    frac2 += (old - csum) + x
    x = -lo * lo
    old = csum
    csum += x
    frac3 += (old - csum) + x
    x = csum - 1.0 + (frac1 + frac2 + frac3)
    return (h + x / (2.0 * h)) / scale
