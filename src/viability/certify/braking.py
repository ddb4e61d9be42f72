r"""The braking law: the fallback input that stops the joint, from any state.

**Inside a certified set** (:func:`~viability.certify.inside`: a polygon certified by
:func:`~viability.certify.certify_polygon`, with its round-off allowance) every state has a
non-empty admissible interval ``[u_lo, u_hi]`` (:func:`~viability.certify.admissible_interval`),
and *any* input taken from it puts the next state back in the certified set, whose interval is
again non-empty: choosing from the interval at every step keeps the joint in the set, and within
its position limits between samples, for ever. The braking law picks the admissible input
closest to the one that stops the joint at the next sample,

.. math::

    u = \operatorname{clip}(-\dot q / T,\ u_{lo},\ u_{hi}),

so the joint comes to rest as fast as the set allows, then stays there (``u = 0``).

**Outside it** (a state the user put there, a fault upstream) the interval can be empty; the
law then takes the input of *least violation*, lexicographically: the acceleration limits are
never relaxed; then the smallest uniform relaxation ``λ₁ ≥ 0`` of the position limits over the
period and the velocity limits at the next sample (in units of the range ``q_max - q_min`` and
of ``q̇_max - q̇_min``) that admits an input; then, with those, the smallest relaxation
``λ₂ ≥ 0`` of the set's rows (row ``i`` by ``λ₂ (L |A_{i,q}| + V |A_{i,q̇}|)``); and of the
inputs left, again the one closest to stopping. A state on the position limit with a round-off
outward velocity thus gets a tiny braking input that steers it back into the set — never a
full-scale bang towards the other side — and a state that cannot avoid overshooting brakes as
hard as the limits allow. Both relaxations are found by bisection on monotone interval ends
(``2 × 64`` evaluations, only for the states that need them).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_reals
from viability.certify.intervals import (
    SetLike,
    StepCall,
    call_interval,
    runtime_interval,
    step_call,
)
from viability.certify.kernels import (
    frame,
    position_bounds,
    relative,
    rows_interval,
    velocity_bounds,
)
from viability.certify.maximal import maximal_bounds
from viability.certify.scheme import position_gain
from viability.certify.tolerance import REL_TOL, RUN_LAND, RUN_LIMIT, allowance
from viability.errors import SetError
from viability.limits import JointLimits, RobotLimits
from viability.sets.maximal import MaximalSet

__all__ = ["braking_acceleration", "safe_input"]

_BISECT = 64


def _min_relaxation(feasible: Callable[[NDArray[np.float64]], NDArray[np.bool_]],
                    upper: NDArray[np.float64]) -> NDArray[np.float64]:
    """Smallest ``λ ∈ [0, upper]`` with ``feasible(λ)`` per element (``feasible`` monotone).

    Geometric bisection from ``upper · 1e-30`` (``λ`` spans many orders of magnitude), then
    arithmetic steps; the result is feasible (an upper end of the bracket).
    """
    lam = np.zeros_like(upper)
    need = ~feasible(lam)
    if not need.any():
        return lam
    lo = np.where(need, upper * 1e-30, 0.0)
    hi = np.where(need, upper, 0.0)
    tiny_ok = feasible(lo) & need
    hi = np.where(tiny_ok, lo, hi)
    lo = np.where(tiny_ok, 0.0, lo)
    for k in range(_BISECT):
        mid = np.where((lo > 0) & (k < _BISECT // 2), np.sqrt(lo * hi), 0.5 * (lo + hi))
        ok = feasible(mid)
        hi = np.where(need & ok, mid, hi)
        lo = np.where(need & ~ok, mid, lo)
    return np.where(need, hi, 0.0)


def brake_states(set_: SetLike, lim: JointLimits, xs: NDArray[np.float64], T: float,
                 integration: str, rho: float) -> NDArray[np.float64]:
    """The braking law of one joint on validated values (internal), shape ``xs.shape[:-1]``."""
    flat = xs.reshape(-1, 2)
    lo, hi = runtime_interval(set_, lim, flat, T, integration, rho)
    finite = np.isfinite(flat).all(axis=-1)
    out = np.clip(-flat[:, 1] / T, lo, hi)
    bad = ~(lo <= hi) & finite
    if bad.any():
        out[bad] = _recover(set_, lim, flat[bad], T, integration, rho)
    return np.asarray(np.where(finite, out, np.nan), dtype=float).reshape(xs.shape[:-1])


def _brake(call: StepCall) -> NDArray[np.float64]:
    parts = [brake_states(s, j, xs, call.period, call.integration, call.tol)
             for s, j, xs in call.joints]
    return np.stack(parts, axis=-1) if call.stacked else parts[0]


def _recover(set_: SetLike, lim: JointLimits, xs: NDArray[np.float64], T: float,
             integration: str, tol: float) -> NDArray[np.float64]:
    """The least-violation input of the module docstring, for states with an empty interval."""
    maximal = isinstance(set_, MaximalSet)
    eps = allowance(lim, T, 0.0 if maximal else tol)
    q, v = xs[:, 0], xs[:, 1]
    L, V = lim.q_range, lim.v_max - lim.v_min
    a_abs = max(-lim.a_min, lim.a_max)
    kq, kv = RUN_LIMIT * eps.q, RUN_LIMIT * eps.v

    def physical(lam: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        p_lo, p_hi = position_bounds(q, v, lim.q_min + kq - lam * L, lim.q_max - kq + lam * L,
                                     T, integration)
        v_lo, v_hi = velocity_bounds(v, lim.v_min + kv - lam * V, lim.v_max - kv + lam * V, T)
        return (np.maximum.reduce([p_lo, v_lo, np.full_like(q, lim.a_min)]),
                np.minimum.reduce([p_hi, v_hi, np.full_like(q, lim.a_max)]))

    reach = np.abs(q - 0.5 * (lim.q_min + lim.q_max)) + T * np.abs(v) + T * T * a_abs
    up1 = 2.0 + reach / L + (np.abs(v) + T * a_abs) / V
    lam1 = _min_relaxation(lambda lam: np.less_equal(*physical(lam)), up1)
    base_lo, base_hi = physical(lam1)
    if maximal:
        s_lo, s_hi = maximal_bounds(cast(MaximalSet, set_).limits, xs, T)
        lo, hi = np.maximum(base_lo, s_lo), np.minimum(base_hi, s_hi)
        lo, hi = np.where(lo <= hi, lo, base_lo), np.where(lo <= hi, hi, base_hi)
        return np.asarray(np.clip(-v / T, lo, hi), dtype=float)
    fr = frame(set_)  # type: ignore[arg-type]
    A, b, ys = fr.A, fr.b, relative(xs, fr.qc)  # the set's rows in its frame
    unit = L * np.abs(A[:, 0]) + V * np.abs(A[:, 1])
    base_off = RUN_LAND * eps.rows(A)
    up2 = 2.0 + np.max((np.abs(A[:, 0]) * (np.abs(ys[:, 0])[:, None] + reach[:, None])
                        + np.abs(A[:, 1]) * (np.abs(v)[:, None] + T * a_abs)
                        + np.abs(b)) / unit, axis=1)

    gq = position_gain(T, integration)

    def rows(lam: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        lo_, hi_ = rows_interval(A, b + base_off + lam[:, None] * unit, ys, T, gq)
        return np.maximum(base_lo, lo_), np.minimum(base_hi, hi_)

    lam2 = _min_relaxation(lambda lam: np.less_equal(*rows(lam)), up2)
    lo, hi = rows(lam2)
    return np.asarray(np.clip(-v / T, lo, np.maximum(lo, hi)), dtype=float)


def braking_acceleration(set_: SetLike | Sequence[SetLike],
                         limits: JointLimits | RobotLimits | Sequence[JointLimits],
                         x: ArrayLike, period: float, *, integration: str = "acceleration",
                         tol: float = REL_TOL) -> NDArray[np.float64]:
    """The input [rad/s²] that stops the joint, admissible wherever an admissible one exists.

    See the module docstring for the law and its least-violation behaviour outside the set.
    A state farther than :data:`~viability.certify.far.REACH` spans outside the limits gets
    the law at its stand-in (:mod:`viability.certify.far`): full braking towards the limits.

    Args:
        set_: A polygon, band or maximal set, or a sequence of ``n`` of them (one per joint),
            as in :func:`~viability.certify.admissible_interval`.
        limits: The matching joint limits (JointLimits, or RobotLimits / n JointLimits).
        x: States ``(q, q̇)``: shape (..., 2), or (..., n, 2) for ``n`` sets.
        period: Sampling period ``T`` [s].
        integration: ``"acceleration"`` or ``"velocity"``.
        tol: Relative tolerance of the round-off allowance.

    Returns:
        Inputs of shape ``x.shape[:-1]``, always within ``[q̈_min, q̈_max]``.

    Raises:
        SetError: Bad arguments (a non-finite state among them), or a polygon that is not
            certified for this period and scheme (:mod:`viability.certify.trust`).

    Examples:
        >>> from viability.limits import JointLimits
        >>> from viability.certify import sampled_polygon
        >>> lim = JointLimits.symmetric(1.0, 1.0, 10.0)
        >>> p = sampled_polygon(lim, 4, 0.008)
        >>> braking_acceleration(p, lim, [[0.0, 0.04], [0.0, 1.0]], 0.008).tolist()
        [-5.0, -10.0]
    """
    return _brake(step_call(set_, limits, x, period, integration, tol))


def safe_input(set_: SetLike | Sequence[SetLike],
               limits: JointLimits | RobotLimits | Sequence[JointLimits], x: ArrayLike,
               period: float, desired: ArrayLike, *, integration: str = "acceleration",
               tol: float = REL_TOL) -> NDArray[np.float64]:
    """The one-step recipe in one call: the admissible input closest to ``desired``.

    ``desired`` [rad/s²] (any controller's wish, broadcast to the states' shape) clipped to
    :func:`~viability.certify.admissible_interval`; where that is empty (a state outside the
    certified set) or ``desired`` is not finite (NaN or ``±inf``: a failed upstream
    computation), the braking law (:func:`braking_acceleration`). Inside a certified set the
    result keeps the joint in it and inside its limits for ever, whatever number ``desired``
    is. What is not a number at all (complex, a string) or does not broadcast to the states is
    a caller's error, as is a non-finite state or a polygon certified for another period.

    Args:
        set_: Polygon, band or maximal set, or one per joint (as in ``admissible_interval``).
        limits: The matching limits.
        x: States, shape (..., 2) (or (..., n, 2) for ``n`` sets).
        period: Sampling period ``T`` [s].
        desired: Wished inputs, broadcastable to ``x.shape[:-1]``.
        integration: ``"acceleration"`` or ``"velocity"``.
        tol: Relative tolerance of the round-off allowance.

    Returns:
        Inputs of shape ``x.shape[:-1]``, within the acceleration limits.

    Raises:
        SetError: Bad arguments: a non-finite state, a ``desired`` that is not real numbers or
            does not broadcast, a polygon recorded for another period or scheme or not viable
            for this call (:mod:`viability.certify.trust`).

    Examples:
        >>> from viability.limits import JointLimits
        >>> from viability.certify import sampled_polygon
        >>> lim = JointLimits.symmetric(1.0, 1.0, 10.0)
        >>> p = sampled_polygon(lim, 4, 0.008)
        >>> safe_input(p, lim, [[0.0, 0.0], [0.0, 0.5]], 0.008, [99.0, float("nan")]).tolist()
        [10.0, -10.0]
    """
    call = step_call(set_, limits, x, period, integration, tol)
    wish = check_reals("desired", desired, "a real number or an array of them")
    lo, hi = call_interval(call)
    try:
        want = np.broadcast_to(wish, lo.shape)
    except ValueError as e:
        raise SetError(f"desired must broadcast to the states' shape {lo.shape}, got shape "
                       f"{wish.shape}") from e
    ok = (lo <= hi) & np.isfinite(want)
    if bool(np.all(ok)):
        return np.asarray(np.clip(want, lo, hi), dtype=float)
    brake = _brake(call)
    return np.asarray(np.where(ok, np.clip(np.where(ok, want, 0.0), lo, hi), brake),
                      dtype=float)
