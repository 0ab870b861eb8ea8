"""numba compilation for the per-step numeric routines (the hydrodynamic force, the true
state, the actuator limits): scalar code on the MjData's own arrays, several times faster
than the Python it replaced; and the pieces of a C callback that compiled code reaches
without Python (sim/hydrodynamics.py's passive callback).

`compiled(f)` is control/jit.py's (one for the whole core): `numba.njit` with numba's on-disk
cache, which numba writes to NUMBA_CACHE_DIR if set, else beside the module (its
__pycache__), else, where that is read-only, under the user's cache directory, its stamp
holding a digest of every kernel module (an edited kernel recompiles its callers). Where no
place is writable the routines are compiled in each process instead. A process pays numba's
import and, on the first call, the cache load (together 0.3-0.45 s CPU, see the README).
`callback(sig)` is the same for a `numba.cfunc` (a C function pointer).

A table of addresses (`SharedTable`): int64 words in memory this process owns, given to
LLVM as an external symbol (llvmlite's `add_symbol`) before any code that names it is
compiled or loaded. Compiled code reaches the table through `table()` (an intrinsic that
emits a reference to the symbol, resolved when the code is linked in a process, so the
address is never baked into numba's cache) and reads arrays from it as views
(`vector`, `matrix`, `grid`: an address and the dimensions, packed by `array_words`).
These helpers' layout is fixed here and read nowhere else; a cfunc calling them is
recompiled when this file changes (`callback`'s stamp, as `compiled`'s).
"""

from __future__ import annotations

import ctypes

import numpy as np
from llvmlite import binding, ir
from numba import carray, njit, types
from numba.core import sigutils
from numba.core.ccallback import CFunc
from numba.extending import intrinsic

from ..control.jit import (
    KERNELS,
    compiled,  # noqa: F401  (sim's kernels take it from here)
)

DIMS = 4  # the dimensions kept per array in a table: an array's words are its address and 4 sizes
ARRAY_WORDS = 1 + DIMS


def callback(signature):
    """A decorator: `f` compiled as a C callback of `signature` (what numba.cfunc makes),
    cached as `compiled` is: on disk where writable, its stamp holding the kernels' digest
    (control/jit.py's KERNELS) where numba names the stamp as 0.68 does."""

    def decorate(f):
        made = CFunc(f, sigutils.normalize_signature(signature), locals={}, options={})
        try:
            made.enable_caching()
        except RuntimeError:  # numba: no cache location is writable
            pass
        else:
            cache_file = getattr(getattr(made, "_cache", None), "_cache_file", None)
            if cache_file is not None and hasattr(cache_file, "_source_stamp"):
                cache_file._source_stamp = (cache_file._source_stamp, KERNELS)
        made.compile()
        return made

    return decorate


class SharedTable:
    """`rows` x `words` int64 words, zeroed, at an address LLVM knows as `symbol`."""

    def __init__(self, symbol: str, rows: int, words: int):
        self.memory = (ctypes.c_int64 * (rows * words))()
        self.words = np.ctypeslib.as_array(self.memory).reshape(rows, words)
        binding.add_symbol(symbol, ctypes.addressof(self.memory))
        self.table = _table_intrinsic(symbol, rows, words)


def _table_intrinsic(symbol: str, rows: int, words: int):
    @intrinsic
    def address(typingctx):
        def codegen(context, builder, signature, args):
            module = builder.module
            gv = module.globals.get(symbol)
            if gv is None:
                gv = ir.GlobalVariable(module, ir.IntType(64), symbol)
                gv.linkage = "external"
            return builder.bitcast(gv, context.get_value_type(signature.return_type))

        return types.CPointer(types.int64)(), codegen

    @njit
    def table():
        return carray(address(), (rows, words))

    return table


@intrinsic
def _floats(typingctx, addr):
    """The float64 pointer at an address (an int64)."""

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

    return types.CPointer(types.float64)(types.int64), codegen


@njit
def vector(words, k):
    """The 1-d float64 array whose words start at words[k] (`array_words`)."""
    return carray(_floats(words[k]), (words[k + 1],))


@njit
def matrix(words, k):
    """The 2-d float64 array whose words start at words[k]."""
    return carray(_floats(words[k]), (words[k + 1], words[k + 2]))


@njit
def grid(words, k):
    """The 4-d float64 array whose words start at words[k]."""
    return carray(_floats(words[k]), (words[k + 1], words[k + 2], words[k + 3], words[k + 4]))


def array_words(a: np.ndarray, ndim: int) -> list[int]:
    """A C-contiguous float64 array of `ndim` dimensions as a table's words: its data's
    address and its sizes (1 past its dimensions). The caller keeps `a` alive as long as
    compiled code may read the words."""
    if a.dtype != np.float64 or a.ndim != ndim or not a.flags.c_contiguous:
        raise ValueError(f"not a C-contiguous float64 array of {ndim} dimensions: {a.dtype}, shape {a.shape}")
    return [a.ctypes.data, *a.shape, *[1] * (DIMS - ndim)]


def words_of(*arrays: tuple[np.ndarray, int]) -> np.ndarray:
    """(array, ndim) pairs as one int64 array of their words (`array_words`), in order: what
    a kernel reads them from with `vector`/`matrix` at offsets ARRAY_WORDS apart."""
    return np.array([w for a, ndim in arrays for w in array_words(a, ndim)], dtype=np.int64)


@njit
def number(address):
    """The float64 at an address."""
    return _floats(address)[0]
