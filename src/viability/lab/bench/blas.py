"""Pin the BLAS libraries already loaded in this process to a number of threads.

Tiny dense problems (SLSQP's least-squares subproblems, small matrix products) gain nothing
from a multithreaded BLAS, and on a busy machine its threads wait for cores (the SLSQP
baseline of Eq. 23 suffers most). The benchmarks therefore run every library single-threaded
and record both settings in the result's ``machine`` block, keyed by library file name.
:mod:`threadpoolctl` (the ``bench`` extra) finds the loaded BLAS libraries — numpy's and
scipy's OpenBLAS builds, MKL, BLIS — and sets their threads; without it nothing is changed
and no library is reported.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["blas_threads", "limit_blas_threads", "set_blas_threads"]


def _blas_libraries() -> list[dict[str, Any]]:
    """What threadpoolctl reports of every loaded BLAS library (empty without it)."""
    try:
        from threadpoolctl import threadpool_info
    except ImportError:  # pragma: no cover - the bench extra installs it
        return []
    return [lib for lib in threadpool_info() if lib.get("user_api") == "blas"]


def blas_threads() -> dict[str, int]:
    """Threads of every loaded BLAS library, keyed by library file name (empty if none found).

    Examples:
        >>> all(n >= 1 for n in blas_threads().values())
        True
    """
    return {Path(lib["filepath"]).name: int(lib["num_threads"]) for lib in _blas_libraries()}


def limit_blas_threads(threads: int = 1) -> dict[str, int]:
    """Set every loaded BLAS library (numpy's and scipy's, loaded first) to ``threads`` threads.

    Args:
        threads: Threads per library, >= 1.

    Returns:
        :func:`blas_threads` after the change.
    """
    import scipy.linalg  # noqa: F401  (loads scipy's own OpenBLAS, used by SLSQP)

    if _blas_libraries():
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=max(1, int(threads)), user_api="blas")
    return blas_threads()


def set_blas_threads(threads: dict[str, int]) -> dict[str, int]:
    """Set each loaded BLAS library named in ``threads`` (as :func:`blas_threads` keys them).

    Used to restore the settings :func:`limit_blas_threads` changed.
    """
    limits = {lib["filepath"]: max(1, int(threads[Path(lib["filepath"]).name]))
              for lib in _blas_libraries() if Path(lib["filepath"]).name in threads}
    if limits:
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=limits)
    return blas_threads()
