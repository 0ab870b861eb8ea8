"""numba compilation for the per-step numeric routines (the hydrodynamic force, the true
state, the actuator limits): scalar code on the MjData's own arrays, several times faster
than the Python it replaced.

`compiled(f)` is `numba.njit` with numba's on-disk cache, which numba writes to
NUMBA_CACHE_DIR if set, else beside the module (its __pycache__), else, where that is
read-only, under the user's cache directory. Where no place is writable the routines are
compiled in each process instead (about 1.5 s). A process pays numba's import and, on the
first call, the cache load (together 0.3-0.45 s CPU, see the README).
"""

from __future__ import annotations

from numba import njit


def compiled(f):
    """`f` compiled by numba, cached on disk where numba finds a writable place."""
    try:
        return njit(cache=True)(f)
    except RuntimeError:  # numba: no cache location is writable
        return njit(f)
