"""Pin the BLAS libraries already loaded in this process to a number of threads.

Tiny dense problems (SLSQP's least-squares subproblems, small matrix products) gain nothing
from a multithreaded BLAS, and on a busy machine its threads wait for cores (the SLSQP
baseline of Eq. 23 suffers most). The benchmarks therefore run every library single-threaded
and record both settings in the result's ``machine`` block. This does what ``threadpoolctl``
does for OpenBLAS, with ``ctypes`` only: find the loaded OpenBLAS builds (numpy's and scipy's,
whose symbols carry a prefix) in ``/proc/self/maps`` and call their ``set_num_threads``. On
systems without ``/proc`` (or without OpenBLAS) it does nothing and says so.
"""

from __future__ import annotations

import ctypes
from typing import Any

__all__ = ["blas_threads", "limit_blas_threads", "set_blas_threads"]

_PREFIXES = ("", "scipy_")
_SUFFIXES = ("", "64_", "_64_")


def _openblas_paths() -> list[str]:
    try:
        with open("/proc/self/maps", encoding="utf-8") as fh:
            paths = {line.split()[-1] for line in fh if "openblas" in line.lower()}
    except OSError:
        return []
    return sorted(p for p in paths if p.startswith("/"))


def _symbol(lib: Any, verb: str) -> Any:
    for pre in _PREFIXES:
        for suf in _SUFFIXES:
            fn = getattr(lib, f"{pre}openblas_{verb}_num_threads{suf}", None)
            if fn is not None:
                return fn
    return None


def blas_threads() -> dict[str, int]:
    """Threads of every loaded OpenBLAS, keyed by library file name (empty if none found).

    Examples:
        >>> all(n >= 1 for n in blas_threads().values())
        True
    """
    out: dict[str, int] = {}
    for path in _openblas_paths():
        get = _symbol(ctypes.CDLL(path), "get")
        if get is not None:
            get.restype = ctypes.c_int
            out[path.rsplit("/", 1)[-1]] = int(get())
    return out


def limit_blas_threads(threads: int = 1) -> dict[str, int]:
    """Set every loaded OpenBLAS (numpy's and scipy's, loaded first) to ``threads`` threads.

    Args:
        threads: Threads per library, >= 1.

    Returns:
        :func:`blas_threads` after the change.
    """
    import scipy.linalg  # noqa: F401  (loads scipy's own OpenBLAS, used by SLSQP)

    for path in _openblas_paths():
        set_fn = _symbol(ctypes.CDLL(path), "set")
        if set_fn is not None:
            set_fn.argtypes = [ctypes.c_int]
            set_fn(max(1, int(threads)))
    return blas_threads()


def set_blas_threads(threads: dict[str, int]) -> dict[str, int]:
    """Set each loaded OpenBLAS named in ``threads`` (as :func:`blas_threads` keys them).

    Used to restore the settings :func:`limit_blas_threads` changed.
    """
    for path in _openblas_paths():
        name = path.rsplit("/", 1)[-1]
        set_fn = _symbol(ctypes.CDLL(path), "set")
        if name in threads and set_fn is not None:
            set_fn.argtypes = [ctypes.c_int]
            set_fn(max(1, int(threads[name])))
    return blas_threads()
