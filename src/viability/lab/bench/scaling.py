"""Scaling: step time against the number of joints, every joint constrained, both backends.

The UR10's six joints are replicated ``n / 6`` times (``n = 6 … 48``) and driven by the
stress scenario with every target beyond a limit
(:func:`~viability.lab.bench.scenario.stress_reference` with ``beyond=True``), so that every
joint is constrained at almost every step (``solver_joint_fraction`` reports the share of
joint-steps that needed the solver). Both backends run side by side
(:func:`~viability.lab.bench.stress.side_by_side`); OSQP on fewer steps (its step is far slower:
the results give its time). The growth is summarised by the least-squares slope of ``log(time)``
against ``log(n)``: 1 is linear growth.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from viability.lab.bench.scenario import replicated
from viability.lab.bench.stress import BACKENDS, side_by_side

__all__ = ["bench_scaling", "loglog_slope"]


def loglog_slope(x: Sequence[float], y: Sequence[float]) -> float:
    """Least-squares slope of ``log y`` against ``log x``.

    Examples:
        >>> round(loglog_slope([1, 2, 4], [3, 6, 12]), 6)
        1.0
    """
    return float(np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)[0])


def bench_scaling(joints: Sequence[int] = (6, 12, 24, 48), steps: int = 500,
                  slow_steps: int = 20, backends: Sequence[str] = BACKENDS) -> dict[str, Any]:
    """Step times of both backends for every ``n`` (module docstring).

    Args:
        joints: Numbers of joints (multiples of 6).
        steps: Steps of the default backend per ``n``.
        slow_steps: Steps of the side-by-side run (all backends) per ``n``.
        backends: Backends, the default first.

    Returns:
        JSON-ready: ``rows`` (one per ``n``: :func:`side_by_side`'s summaries), ``slope``
        (backend -> slope of the median step time against ``n``), ``n48_p99_s`` (the default
        backend's p99 at the largest ``n``).
    """
    rows = []
    for n in joints:
        if n % 6:
            raise ValueError(f"joints must be multiples of 6, got {n}")
        rows.append({"n": n, **side_by_side(replicated(n // 6), steps, slow_steps, backends,
                                            beyond=True)})
    slope = ({b: loglog_slope([r["n"] for r in rows], [r[b]["median_s"] for r in rows])
              for b in backends} if len(rows) > 1 else {})
    return {"steps": steps, "slow_steps": slow_steps, "targets": "beyond a limit", "rows": rows,
            "slope": slope, "largest_n": rows[-1]["n"],
            "largest_n_p99_s": rows[-1][backends[0]]["p99_s"]}
