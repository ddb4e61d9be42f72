r"""One kernel argument for many buffers: a table of their addresses and shapes.

Numba's dispatcher types every argument of a call before it runs the compiled code, about
0.1 µs per array with the objects in cache and two or three times that just after other work
has evicted them (measured on this project's machine): a compiled MPC step handing its twenty
buffers one by one paid 2–5 µs for the call alone, more than its interval and vectors together.
So each compiled step takes one ``int64`` table instead, one row per buffer —
``[address, d0, d1, d2]`` — made once at construction (:func:`address_table`); the kernel turns
the rows back into arrays (:func:`f1` … :func:`b2`: ``numba.carray`` on the address, a view, no
copy) and runs on the same memory the Python objects hold.

The table is only as good as the buffers it names: their owner (a compiled core) keeps every
one alive and never replaces it, and :func:`address_table` checks each against the dtype and
number of dimensions the kernel reads it as, C-contiguous and aligned. Its last row carries a
checksum of the sources the kernel is compiled from (:func:`source_stamp`); the kernel holds
the one it was compiled with as a constant and touches nothing where the two differ. Numba's
disk cache keys a kernel on its own file only, so a kernel cached before a module it calls was
edited would otherwise run the old layout on the new buffers; the compiled cores recompile it
then (:meth:`viability.mpc.kernel.DAQPCore.load_kernel`).
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from numba import njit, types
from numba.extending import intrinsic
from numba.np.numpy_support import carray
from numpy.typing import DTypeLike, NDArray

__all__ = ["address_table", "b2", "f1", "f2", "f3", "i1", "i2", "source_stamp", "w2"]


def _pointer(kind: Any) -> Any:
    """An intrinsic ``(kind *) address``: a typed C pointer from an integer address."""
    def typer(typingctx: Any, address: Any) -> Any:
        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            return builder.inttoptr(args[0], context.get_value_type(types.CPointer(kind)))

        return types.CPointer(kind)(types.intp), codegen

    return typer


# Module-level names, so that the kernels that call them are cached (numba pickles them by name).
def _f64p_typer(typingctx: Any, address: Any) -> Any:
    return _pointer(types.float64)(typingctx, address)


def _i64p_typer(typingctx: Any, address: Any) -> Any:
    return _pointer(types.int64)(typingctx, address)


def _i32p_typer(typingctx: Any, address: Any) -> Any:
    return _pointer(types.int32)(typingctx, address)


def _b1p_typer(typingctx: Any, address: Any) -> Any:
    return _pointer(types.boolean)(typingctx, address)


_f64p: Any = intrinsic(_f64p_typer)
_i64p: Any = intrinsic(_i64p_typer)
_i32p: Any = intrinsic(_i32p_typer)
_b1p: Any = intrinsic(_b1p_typer)


@njit(cache=True, nogil=True)
def f1(tab: NDArray[np.int64], k: int) -> NDArray[np.float64]:
    """Row ``k`` of the table as a float64 vector."""
    return carray(_f64p(tab[k, 0]), (tab[k, 1],))


@njit(cache=True, nogil=True)
def f2(tab: NDArray[np.int64], k: int) -> NDArray[np.float64]:
    """Row ``k`` as a float64 matrix."""
    return carray(_f64p(tab[k, 0]), (tab[k, 1], tab[k, 2]))


@njit(cache=True, nogil=True)
def f3(tab: NDArray[np.int64], k: int) -> NDArray[np.float64]:
    """Row ``k`` as a float64 array of three dimensions."""
    return carray(_f64p(tab[k, 0]), (tab[k, 1], tab[k, 2], tab[k, 3]))


@njit(cache=True, nogil=True)
def i1(tab: NDArray[np.int64], k: int) -> NDArray[np.int64]:
    """Row ``k`` as an int64 vector."""
    return carray(_i64p(tab[k, 0]), (tab[k, 1],))


@njit(cache=True, nogil=True)
def i2(tab: NDArray[np.int64], k: int) -> NDArray[np.int64]:
    """Row ``k`` as an int64 matrix."""
    return carray(_i64p(tab[k, 0]), (tab[k, 1], tab[k, 2]))


@njit(cache=True, nogil=True)
def w2(tab: NDArray[np.int64], k: int) -> NDArray[np.int32]:
    """Row ``k`` as an int32 matrix (DAQP's words)."""
    return carray(_i32p(tab[k, 0]), (tab[k, 1], tab[k, 2]))


@njit(cache=True, nogil=True)
def b2(tab: NDArray[np.int64], k: int) -> NDArray[np.bool_]:
    """Row ``k`` as a boolean matrix."""
    return carray(_b1p(tab[k, 0]), (tab[k, 1], tab[k, 2]))


def source_stamp(*modules: ModuleType) -> int:
    """A checksum (CRC-32) of the source files of ``modules``: what a kernel is compiled from."""
    crc = 0
    for module in modules:
        crc = zlib.crc32(Path(str(module.__file__)).read_bytes(), crc)
    return crc


def address_table(buffers: Sequence[tuple[str, NDArray[Any], DTypeLike, int]], stamp: int
                  ) -> NDArray[np.int64]:
    """The table of ``buffers``, one row each, in order: ``[address, d0, d1, d2]``.

    Args:
        buffers: ``(name, array, dtype, ndim)`` per buffer: the array and how the kernel reads
            it (the helper of that dtype and dimension).
        stamp: The kernel's :func:`source_stamp`, written in a last row ``[stamp, 0, 0, 0]``.

    Returns:
        The table, int64 (len(buffers) + 1, 4).

    Raises:
        ValueError: A buffer is not C-contiguous and aligned, or not of the dtype or dimension
            the kernel reads it as (naming it).
    """
    tab = np.zeros((len(buffers) + 1, 4), np.int64)
    for k, (name, a, dtype, ndim) in enumerate(buffers):
        if (a.dtype != np.dtype(dtype) or a.ndim != ndim or not a.flags.c_contiguous
                or not a.flags.aligned):
            raise ValueError(f"buffer {name} must be a C-contiguous, aligned {np.dtype(dtype)} "
                             f"array of {ndim} dimensions, got {a.dtype} {a.shape} "
                             f"(C-contiguous: {a.flags.c_contiguous}, aligned: "
                             f"{a.flags.aligned})")
        tab[k, 0] = a.ctypes.data
        tab[k, 1:1 + ndim] = a.shape
    tab[-1, 0] = stamp
    return tab
