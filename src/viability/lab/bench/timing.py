"""Small timing helpers: medians and percentiles of repeated wall-clock measurements."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

__all__ = ["fixed_work_jitter", "per_call_time", "summarize"]


def per_call_time(fn: Callable[[], Any], number: int, repeat: int = 7) -> float:
    """Median over ``repeat`` batches of the mean time [s] of one call of ``fn``.

    Each batch calls ``fn`` ``number`` times back to back and divides its wall time by
    ``number`` (so timer resolution and loop overhead are amortised).

    Args:
        fn: The call to time, without arguments.
        number: Calls per batch, >= 1.
        repeat: Batches, >= 1.

    Returns:
        Seconds per call (median over batches).

    Examples:
        >>> per_call_time(lambda: None, number=10, repeat=3) >= 0.0
        True
    """
    times = []
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        for _ in range(max(1, number)):
            fn()
        times.append((time.perf_counter() - t0) / max(1, number))
    return float(np.median(times))


def summarize(samples: Sequence[float]) -> dict[str, float]:
    """Median, p99, mean, min and max [s] of per-call samples (JSON-ready), plus ``count``.

    Examples:
        >>> summarize([1.0, 2.0, 3.0])["median_s"]
        2.0
    """
    arr = np.asarray(samples, dtype=float)
    if arr.size == 0:
        raise ValueError("samples must hold at least one time, got 0")
    return {"median_s": float(np.median(arr)), "p99_s": float(np.percentile(arr, 99)),
            "mean_s": float(arr.mean()), "min_s": float(arr.min()), "max_s": float(arr.max()),
            "count": int(arr.size)}


def fixed_work_jitter(target_s: float, samples: int = 1500) -> dict[str, float]:
    """How much this machine alone spreads the time of one fixed piece of work.

    The work is a chain of small numpy operations (like a control step's), calibrated to take
    about ``target_s`` at the median; it is timed ``samples`` times back to back. Identical
    work every time, so its p99 over its median is the machine's own jitter (a shared VM's
    other tenants, caches, frequency) at that duration: the floor under any step's p99/median.

    Args:
        target_s: Median duration to calibrate to [s], > 0.
        samples: Timed repetitions.

    Returns:
        :func:`summarize`'s figures plus ``ops`` (numpy operations per repetition) and
        ``p99_over_median``.

    Examples:
        >>> j = fixed_work_jitter(2e-5, samples=50)
        >>> j["p99_over_median"] >= 1.0 and j["count"] == 50
        True
    """
    a = np.zeros((6, 259))
    t0 = time.perf_counter()
    for _ in range(1000):
        np.add(a, 1.0)
    ops = max(1, round(target_s / ((time.perf_counter() - t0) / 1000)))
    times = []
    for _ in range(max(1, samples)):
        t0 = time.perf_counter()
        for _ in range(ops):
            np.add(a, 1.0)
        times.append(time.perf_counter() - t0)
    out = summarize(times)
    out["ops"] = ops
    out["p99_over_median"] = out["p99_s"] / out["median_s"]
    return out
