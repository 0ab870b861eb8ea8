"""numba compilation for the per-step numeric routines (the hydrodynamic force, the true
state, the actuator limits): scalar code on the MjData's own arrays, several times faster
than the same code interpreted.

`compiled(f)` is `numba.njit` with numba's on-disk cache, which numba writes beside the
module (its __pycache__), or, where that is read-only, under the user's cache directory
(or NUMBA_CACHE_DIR). Where no place is writable the routines are compiled in each
process instead (about 1 s). A process pays numba's import and, on the first call, the
cache load (together about 0.3 s CPU, see the README).
"""

from __future__ import annotations

from numba import njit


def compiled(f):
    """`f` compiled by numba, cached on disk where numba finds a writable place."""
    try:
        return njit(cache=True)(f)
    except RuntimeError:  # numba: no cache location is writable
        return njit(f)
