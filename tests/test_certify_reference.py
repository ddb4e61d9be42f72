"""Independent references for the certification layer (brute force and scipy LPs), and their tests.

Nothing here uses the closed forms of :mod:`viability.certify`: the inter-sample bound is a
dense grid of half-planes in ``u``, the admissible interval is two scipy LPs, the peak of a
period is found from the explicit trajectory.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from viability.limits import JointLimits
from viability.sets import ConvexPolygon

GRID = 2001


def max_position(q: np.ndarray, v: np.ndarray, u: np.ndarray, T: float) -> np.ndarray:
    """Exact max of q(t) = q + t v + t²/2 u over t in [0, T] (elementwise)."""
    q, v, u = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (q, v, u)))
    end = q + T * v + 0.5 * T**2 * u
    out = np.maximum(q, end)
    with np.errstate(divide="ignore", invalid="ignore"):
        ts = -v / u
        inside = (u < 0) & (ts > 0) & (ts < T)
        peak = q - v**2 / (2 * u)
    return np.where(inside, np.maximum(out, peak), out)


def min_position(q: np.ndarray, v: np.ndarray, u: np.ndarray, T: float) -> np.ndarray:
    """Exact min of q(t) over t in [0, T] (elementwise)."""
    return -max_position(-np.asarray(q), -np.asarray(v), -np.asarray(u), T)


def lp_interval(poly: ConvexPolygon | None, lim: JointLimits, x: np.ndarray, T: float,
                between: bool = True, integration: str = "acceleration"
                ) -> tuple[float, float] | None:
    """Admissible u for one state by two LPs; the inter-sample bound on a grid of GRID times.

    ``between=False`` keeps only the sampling instants (what a naive check would do); the
    velocity scheme (``q⁺ = q + T v⁺``) is affine between samples, so only they count there.
    Returns None when the LP is infeasible.
    """
    q, v = float(x[0]), float(x[1])
    gq = 0.5 * T**2 if integration == "acceleration" else T**2
    rows, rhs = [], []
    if poly is not None:
        A, b = np.asarray(poly.A), np.asarray(poly.b)
        rows += list(A[:, 0] * gq + A[:, 1] * T)
        rhs += list(b - A[:, 0] * (q + T * v) - A[:, 1] * v)
    if integration == "acceleration":
        ts = np.linspace(0.0, T, GRID)[1:] if between else np.array([T])
        gains = 0.5 * ts**2
    else:
        ts, gains = np.array([T]), np.array([gq])
    if not lim.q_min <= q <= lim.q_max:
        return None
    rows += list(gains) + list(-gains)
    rhs += list(lim.q_max - q - ts * v) + list(-(lim.q_min - q - ts * v))
    rows += [T, -T]
    rhs += [lim.v_max - v, -(lim.v_min - v)]
    A_ub = np.array(rows)[:, None]
    b_ub = np.array(rhs)
    out = []
    for sign in (1.0, -1.0):
        res = linprog([sign], A_ub=A_ub, b_ub=b_ub, bounds=[(lim.a_min, lim.a_max)],
                      method="highs", options={"primal_feasibility_tolerance": 1e-10})
        if res.status != 0:
            return None
        out.append(float(res.x[0]))
    return out[0], out[1]


def greedy_peak(q: float, v: float, a: float, v_back: float, T: float, steps: int = 100000
                ) -> float:
    """Simulate v_{k+1} = max(v_k - aT, -v_back) and return the highest position reached."""
    best = q
    for _ in range(steps):
        if v <= 0:
            return best
        u = max(-a, (-v_back - v) / T)
        best = max(best, float(max_position(q, v, u, T)))
        q, v = q + T * v + 0.5 * T**2 * u, v + T * u
    raise AssertionError("greedy braking did not stop")


def test_max_position_finds_the_peak_inside_the_period() -> None:
    assert float(max_position(0.0, 1.0, -10.0, 1.0)) == 0.05
    assert float(max_position(0.0, 1.0, 10.0, 1.0)) == 6.0
    assert float(min_position(0.0, 1.0, 10.0, 1.0)) == 0.0


def test_lp_interval_of_a_resting_joint_in_a_wide_box_is_the_acceleration_box() -> None:
    lim = JointLimits.symmetric(10.0, 10.0, 2.0)
    poly = ConvexPolygon.from_vertices([[-5, -5], [5, -5], [5, 5], [-5, 5]])
    lo, hi = lp_interval(poly, lim, np.array([0.0, 0.0]), 0.01)  # type: ignore[misc]
    assert (lo, hi) == (-2.0, 2.0)


def test_greedy_peak_of_full_braking_is_the_continuous_one() -> None:
    assert abs(greedy_peak(0.0, 1.0, 1.0, 10.0, 0.01) - 0.5) < 1e-12
