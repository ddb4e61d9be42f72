"""Shared by the jerk tests: random jerk limits, a small test joint, the brute forces they use."""

from __future__ import annotations

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from scipy.optimize import linprog

from viability.jerk import JerkLimits


@st.composite
def jerk_limits(draw: st.DrawFn) -> JerkLimits:
    """Random asymmetric jerk limits (ranges long enough for the braking distances)."""
    v_max = draw(st.floats(0.2, 3.0))
    a_max = draw(st.floats(1.0, 20.0))
    j_max = draw(st.floats(20.0, 5000.0))
    q_min = draw(st.floats(-3.0, 0.0))
    return JerkLimits(q_min=q_min, q_max=q_min + draw(st.floats(2.0, 6.0)), v_min=-v_max
                      * draw(st.floats(0.3, 3.0)), v_max=v_max,
                      a_min=-a_max * draw(st.floats(0.3, 3.0)), a_max=a_max,
                      j_min=-j_max * draw(st.floats(0.3, 3.0)), j_max=j_max)

def _state_in_w(draw: st.DrawFn, lim: JerkLimits) -> tuple[float, float]:
    a = draw(st.floats(lim.a_min, lim.a_max))
    v_hi = lim.v_max + (a * a / (2 * lim.j_min) if a > 0 else 0.0)
    v_lo = lim.v_min + (a * a / (2 * lim.j_max) if a < 0 else 0.0)
    assume(v_lo <= v_hi)  # W has states at this acceleration
    v = v_lo + (v_hi - v_lo) * draw(st.floats(0.0, 1.0))
    return v, a

def lp_min_peak(lim: JerkLimits, v0: float, a0: float, dt: float, K: int) -> float | None:
    """Smallest peak of q over K steps of held jerk (bounds at the samples), by LP."""
    # variables: jerks j_0..j_{K-1}, then the peak s
    idx = np.arange(K)
    rows_q, rows_v, rows_a = [], [], []
    for k in range(1, K + 1):
        n = k - idx - 1
        on = idx < k
        rows_q.append(np.where(on, dt**3 * (1 / 6 + n / 2 + n * n / 2), 0.0))
        rows_v.append(np.where(on, dt * dt * (k - idx - 0.5), 0.0))
        rows_a.append(np.where(on, dt, 0.0))
    Gq, Gv, Ga = map(np.array, (rows_q, rows_v, rows_a))
    t = dt * np.arange(1, K + 1)
    q_free, v_free, a_free = v0 * t + a0 * t * t / 2, v0 + a0 * t, a0 + 0 * t
    A_ub = np.vstack([np.hstack([Gq, -np.ones((K, 1))]),
                      np.hstack([Gv, np.zeros((K, 1))]), np.hstack([-Gv, np.zeros((K, 1))]),
                      np.hstack([Ga, np.zeros((K, 1))]), np.hstack([-Ga, np.zeros((K, 1))])])
    b_ub = np.concatenate([-q_free, lim.v_max - v_free, v_free - lim.v_min,
                           lim.a_max - a_free, a_free - lim.a_min])
    A_eq = np.vstack([np.append(Gv[-1], 0.0), np.append(Ga[-1], 0.0)])  # rest at the end
    b_eq = np.array([-v_free[-1], -a_free[-1]])
    # scale: jerks by J, rows to unit norm (HiGHS dislikes dt^3-sized coefficients)
    J = max(-lim.j_min, lim.j_max)
    A_ub[:, :K] *= J
    A_eq[:, :K] *= J
    nu, ne = np.linalg.norm(A_ub, axis=1), np.linalg.norm(A_eq, axis=1)
    c = np.zeros(K + 1)
    c[-1] = 1.0
    res = linprog(c, A_ub=A_ub / nu[:, None], b_ub=b_ub / nu, A_eq=A_eq / ne[:, None],
                  b_eq=b_eq / ne, bounds=[(lim.j_min / J, lim.j_max / J)] * K + [(0.0, None)],
                  method="highs")
    return float(res.x[-1]) if res.status == 0 else None


#: A small asymmetric joint whose polytope builds in well under a second (T = 10 ms).
TEST_JOINT = JerkLimits(q_min=-0.4, q_max=1.2, v_min=-0.8, v_max=1.5, a_min=-6.0, a_max=4.0,
                        j_min=-80.0, j_max=120.0)

T = 0.01

def _dense_ok(lim: JerkLimits, x: np.ndarray, j: float, T: float, n: int = 20001) -> bool:
    t = np.linspace(0.0, T, n)
    q = x[0] + x[1] * t + x[2] * t * t / 2 + j * t**3 / 6
    v = x[1] + x[2] * t + j * t * t / 2
    a = x[2] + j * t
    e = 1e-12  # round-off of evaluating the polynomials
    return bool(lim.q_min - e <= q.min() and q.max() <= lim.q_max + e
                and lim.v_min - e <= v.min() and v.max() <= lim.v_max + e
                and lim.a_min - e <= a.min() and a.max() <= lim.a_max + e
                and lim.j_min <= j <= lim.j_max)
