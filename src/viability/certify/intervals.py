r"""Admissible acceleration intervals of the sampled joint (the per-step box of a QP controller).

With a sampling period ``T`` and an input ``u`` held over the period, the next state is
``x⁺ = (q + T q̇ + g_q u, q̇ + T u)`` (``g_q = T²/2`` for the ``"acceleration"`` scheme, ``T²``
for ``"velocity"``, see :mod:`viability.certify.scheme`). Every requirement on one step is a
set of ``u`` that is an *interval*:

* **acceleration limits** ``u ∈ [q̈_min, q̈_max]``;
* **velocity at the next sample** ``q̇ + T u ∈ [q̇_min, q̇_max]`` (the velocity is affine in
  ``t``, so the samples decide it);
* **position** ``q(t) ≤ q_max``. For the velocity scheme the position is affine over the
  period: ``q ≤ q_max`` and ``q + T q̇ + T² u ≤ q_max``. For the acceleration scheme it must
  hold for every ``t ∈ [0, T]``; for fixed ``t`` it is a half-line in ``u``, so the set is an
  intersection of half-lines. With ``d = q_max - q ≥ 0``, writing ``s = 1/t``, the bound
  ``u ≤ 2 d s² - 2 q̇ s`` is a convex quadratic in ``s ∈ [1/T, ∞)`` whose minimum gives the
  closed form

  .. math::

      u \le U(d, \dot q) = \begin{cases}
          2 (d - T \dot q) / T^2 & \text{if } T \dot q \le 2 d
              \quad\text{(the sample at } t = T \text{ binds, Eq. 4)} \\
          -\dot q^2 / (2 d) & \text{otherwise (the peak } q - \dot q^2/(2u)
              \text{ falls inside the period)}
      \end{cases}

  and ``q(t) ≥ q_min`` mirrors it: ``u ≥ -U(q - q_min, -q̇)``. A state already outside the
  position limits has no admissible ``u`` (the ``t = 0`` condition fails);
* **next state in a convex polygon** ``A x⁺ ≤ b``: one half-line per row,
  ``(A_q g_q + A_q̇ T) u ≤ b - A_q (q + T q̇) - A_q̇ q̇``;
* **next state in the discrete-time maximal set** (see
  :func:`~viability.certify.maximal.maximal_interval`).

All of these constraints are jointly convex in ``(x, u)``, which is what makes the vertex
certificate of :mod:`viability.certify.certificate` exact.

**Allowances.** :func:`admissible_interval` is the *runtime* interval of
:mod:`viability.certify.tolerance`: the next state must meet the set's rows relaxed by
``1.5 h`` and the limits tightened by ``ε/2``, which holds, with room to spare, for every
state of a certified set (``A x ≤ b + 2h``, :func:`inside`). The certificate uses the same
kernels with its own multiples. Maximal sets are exact objects (their boundary is the edge of
viability, there is nothing to spare) and are always handled with ``ε = 0``.

Empty intervals are reported as ``lo > hi`` (never raised). Everything is vectorised over the
leading axes of the states. The arithmetic is that of :mod:`viability.certify.kernels` (shared
with :class:`~viability.certify.StepBounds` and the braking law); the functions here validate
their arguments once and call it. :func:`step_groups`, :func:`runtime_interval`,
:func:`call_interval` and :class:`StepCall` are internal: they take validated values.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._deprecation import moved_names
from viability._validate import check_states
from viability.certify.far import stand_in
from viability.certify.kernels import (
    Frame,
    Interval,
    acceleration_bounds,
    frame,
    intersect,
    polygon_bounds,
    position_bounds,
    relative,
    velocity_bounds,
)
from viability.certify.maximal import in_sampled_maximal, maximal_bounds
from viability.certify.scheme import check_integration, position_gain
from viability.certify.tolerance import (
    INSIDE,
    REL_TOL,
    RUN_LAND,
    RUN_LIMIT,
    Tolerance,
    allowance,
    check_period,
    check_tol,
)
from viability.certify.trust import check_certified, joint_label
from viability.errors import SetError
from viability.limits import JointLimits, RobotLimits, as_joint_limits
from viability.sets.band import VelocityBand
from viability.sets.geometry import ConvexPolygon
from viability.sets.maximal import MaximalSet

__all__ = [
    "Interval",
    "SetLike",
    "acceleration_interval",
    "admissible_interval",
    "constraint_intervals",
    "inside",
    "polygon_interval",
    "position_interval",
    "velocity_interval",
]

#: Sets accepted by :func:`admissible_interval`.
SetLike = ConvexPolygon | VelocityBand | MaximalSet

#: Group names of :func:`constraint_intervals`, in the order a witness names them.
GROUPS: tuple[str, ...] = ("acceleration limits", "velocity limits at the next sample",
                           "position limits between samples",
                           "set constraints at the next sample")

#: Names that moved to their own modules (old paths kept for one release).
__getattr__ = moved_names(__name__, {
    "maximal_interval": "viability.certify.maximal",
    "offset_vertices": "viability.certify.kernels",
    "sampled_peak": "viability.certify.maximal",
    "upper_position_bound": "viability.certify.kernels",
})


def polygon_interval(polygon: ConvexPolygon | VelocityBand, x: ArrayLike, period: float, *,
                     integration: str = "acceleration",
                     offset: ArrayLike | None = None) -> Interval:
    """Inputs that put the next sample inside ``A x ≤ b + offset``.

    Row ``i`` reads ``c_i u ≤ r_i`` with ``c_i = A_{i,q} g_q + A_{i,q̇} T`` and
    ``r_i = b_i + offset_i - A_{i,q} (q + T q̇) - A_{i,q̇} q̇``; a row with ``c_i = 0`` (a normal
    along ``(1, -g_q/T)``) does not depend on ``u`` and empties the interval when
    ``r_i < 0``. Evaluated row by row in the polygon's frame (positions relative to a
    reference position, :mod:`viability.certify.kernels`), for any number of rows.

    Args:
        polygon: Any convex polygon or velocity band (``A`` rows need not be unit).
        x: States, shape (..., 2).
        period: ``T`` [s].
        integration: ``"acceleration"`` or ``"velocity"``.
        offset: Relaxation of each row, shape (m,) (default 0).

    Returns:
        ``(lo, hi)``, shape (...,), ``±inf`` where no row binds on that side.
    """
    xs = check_states(x)
    T = check_period(period)
    gq = position_gain(T, check_integration(integration))
    fr = frame(polygon)
    return polygon_bounds(fr, relative(xs, fr.qc), T, gq,
                          None if offset is None else np.asarray(offset, dtype=float))


def position_interval(limits: JointLimits, x: ArrayLike, period: float, *,
                      integration: str = "acceleration") -> Interval:
    """Inputs keeping the position within its limits over the period (module docstring).

    Args:
        limits: Joint limits (only the position limits are used).
        x: States ``(q, q̇)``, shape (..., 2) [rad, rad/s].
        period: ``T`` [s].
        integration: ``"acceleration"`` (between samples) or ``"velocity"`` (at samples).

    Returns:
        ``(lo, hi)`` [rad/s²], each of shape (...,); infinite where a side does not bind
        from below/above, and empty (``lo > hi``) for a state outside the position limits.

    Examples:
        >>> from viability.limits import JointLimits
        >>> lim = JointLimits.symmetric(1.0, 1.0, 10.0)
        >>> lo, hi = position_interval(lim, [0.99, 1.0], 0.1)
        >>> round(float(hi), 6)  # peak at q - v²/(2u) <= 1 needs u <= -50
        -50.0
    """
    xs = check_states(x)
    lim = as_joint_limits(limits)
    return position_bounds(xs[..., 0], xs[..., 1], lim.q_min, lim.q_max, check_period(period),
                           check_integration(integration))


def velocity_interval(limits: JointLimits, x: ArrayLike, period: float) -> Interval:
    """Accelerations keeping the next sample's velocity in ``[q̇_min, q̇_max]``, shape (...,)."""
    lim = as_joint_limits(limits)
    return velocity_bounds(check_states(x)[..., 1], lim.v_min, lim.v_max, check_period(period))


def acceleration_interval(limits: JointLimits, x: ArrayLike) -> Interval:
    """The acceleration limits ``[q̈_min, q̈_max]`` broadcast to the states' shape (...,)."""
    lim = as_joint_limits(limits)
    return acceleration_bounds(lim, check_states(x).shape[:-1])


def _check_set(set_: Any) -> SetLike:
    if not isinstance(set_, (ConvexPolygon, VelocityBand, MaximalSet)):
        raise SetError(f"set_ must be a ConvexPolygon, a VelocityBand or a MaximalSet, got "
                       f"{type(set_).__name__}")
    return set_


def _check_scheme(set_: SetLike, integration: str) -> None:
    if isinstance(set_, MaximalSet) and integration != "acceleration":
        raise SetError("the discrete-time maximal set is implemented for "
                       "integration='acceleration' only; use a polygon")


def step_groups(set_: SetLike, lim: JointLimits, ys: NDArray[np.float64], T: float,
                integration: str, eps: Tolerance, land: float, limit: float,
                fr: Frame | None = None) -> dict[str, Interval]:
    """:func:`constraint_intervals` on validated values (internal).

    ``ys`` (..., 2) are the states in the set's frame ``fr`` (positions relative to
    ``fr.qc``, :func:`set_frame`; ``fr`` defaults to
    :func:`~viability.certify.kernels.frame` of a polygon or band); for a maximal set, whose
    arithmetic is absolute, the states themselves. ``eps`` is the allowance of a polygon or
    band (a maximal set always uses 0).
    """
    if isinstance(set_, MaximalSet):
        qc, e, in_set = 0.0, Tolerance(0.0, 0.0), maximal_bounds(set_.limits, ys, T)
    else:
        f = frame(set_) if fr is None else fr
        qc, e = f.qc, eps
        in_set = polygon_bounds(f, ys, T, position_gain(T, integration),
                                None if e.is_zero else land * e.rows(f.A))
    y, v = ys[..., 0], ys[..., 1]
    kq, kv = limit * e.q, limit * e.v
    return {
        GROUPS[0]: acceleration_bounds(lim, ys.shape[:-1]),
        GROUPS[1]: velocity_bounds(v, lim.v_min + kv, lim.v_max - kv, T),
        GROUPS[2]: position_bounds(y, v, (lim.q_min + kq) - qc, (lim.q_max - kq) - qc, T,
                                   integration),
        GROUPS[3]: in_set,
    }


def set_frame(set_: SetLike,
              xs: NDArray[np.float64]) -> tuple[NDArray[np.float64], Frame | None]:
    """States ``xs`` (..., 2) in the frame of ``set_``, and the frame (None: a maximal set)."""
    if isinstance(set_, MaximalSet):
        return xs, None
    fr = frame(set_)
    return relative(xs, fr.qc), fr


def constraint_intervals(set_: SetLike, limits: JointLimits, x: ArrayLike, period: float, *,
                         integration: str = "acceleration", eps: Tolerance | None = None,
                         land: float = RUN_LAND, limit: float = RUN_LIMIT,
                         ) -> dict[str, Interval]:
    """Every one-step requirement as its own interval, keyed by :data:`GROUPS`.

    Args:
        set_: Polygon, velocity band or maximal set (the next state's target).
        limits: Joint limits.
        x: States, shape (..., 2).
        period: ``T`` [s].
        integration: The scheme (:mod:`viability.certify.scheme`).
        eps: The allowance (default: :func:`~viability.certify.joint_tolerance` of the
            joint; maximal sets always use 0).
        land: Multiple of ``h`` the set's rows are relaxed by for the next state.
        limit: Multiple of ``ε`` the position and velocity limits are tightened by.

    Returns:
        ``{group: (lo, hi)}``; for the velocity scheme the position group holds the positions
        at the next sample (the same key, so that callers need not care).
    """
    _check_set(set_)
    scheme = check_integration(integration)
    T = check_period(period)
    lim = as_joint_limits(limits)
    xs = check_states(x)
    _check_scheme(set_, scheme)
    e = allowance(lim, T, REL_TOL) if eps is None else eps
    ys, fr = set_frame(set_, xs)
    return step_groups(set_, lim, ys, T, scheme, e, land, limit, fr)


def runtime_interval(set_: SetLike, lim: JointLimits, xs: NDArray[np.float64], T: float,
                     integration: str, rho: float) -> Interval:
    """:func:`admissible_interval` of one joint on validated values (internal)."""
    eps = allowance(lim, T, rho)
    ys, fr = set_frame(set_, xs)
    return intersect(*step_groups(set_, lim, ys, T, integration, eps, RUN_LAND,
                                  RUN_LIMIT, fr).values())


@dataclass(frozen=True)
class StepCall:
    """The validated arguments of a one-step function (internal; :func:`split_joints`).

    Attributes:
        joints: ``(set, limits, states (..., 2))`` per joint.
        period: ``T`` [s].
        integration: The scheme.
        tol: Relative tolerance ``ρ``.
        stacked: Whether the call gave ``n`` sets (results stack on a new last axis).
    """

    joints: tuple[tuple[SetLike, JointLimits, NDArray[np.float64]], ...]
    period: float
    integration: str
    tol: float
    stacked: bool

    @classmethod
    def of(cls, pairs: Sequence[tuple[SetLike, JointLimits]], xs: NDArray[np.float64],
           stacked: bool, period: float, integration: str, tol: float) -> StepCall:
        """Assemble from validated parts (``xs`` (..., 2), or (..., n, 2) when ``stacked``)."""
        joints = tuple((s, j, xs[..., i, :] if stacked else xs)
                       for i, (s, j) in enumerate(pairs))
        for s, _, _ in joints:
            _check_scheme(s, integration)
        return cls(joints, period, integration, tol, stacked)


def step_call(set_: SetLike | Sequence[SetLike],
              limits: JointLimits | RobotLimits | Sequence[JointLimits], x: ArrayLike,
              period: float, integration: str, tol: float) -> StepCall:
    """Validate the arguments of :func:`admissible_interval` (and :func:`safe_input`'s).

    Also the guarantee's preconditions: every set certified for this call
    (:func:`~viability.certify.trust.check_certified`), and far states replaced by their
    stand-ins (:mod:`viability.certify.far`).
    """
    pairs, xs = split_joints(set_, limits, x)
    T, rho, scheme = check_period(period), check_tol(tol), check_integration(integration)
    call = StepCall.of(pairs, check_states(x) if xs is None else xs, xs is not None, T, scheme,
                       rho)
    for i, (s, j, _) in enumerate(call.joints):
        check_certified(s, j, T, scheme, rho,
                        joint_label(j, i if call.stacked else None, "set_"))
    joints = tuple((s, j, stand_in(states, j, T)) for s, j, states in call.joints)
    return StepCall(joints, T, scheme, rho, call.stacked)


def admissible_interval(set_: SetLike | Sequence[SetLike],
                        limits: JointLimits | RobotLimits | Sequence[JointLimits],
                        x: ArrayLike, period: float, *, integration: str = "acceleration",
                        tol: float = REL_TOL) -> Interval:
    """The interval ``[u_lo, u_hi]`` of inputs that are admissible for one period.

    An admissible ``u`` respects the acceleration limits, keeps the velocity at the next sample
    and the position over the period within the limits tightened by ``ε/2``, and puts the next
    state in ``set_`` relaxed by ``1.5 h`` (the runtime column of
    :mod:`viability.certify.tolerance`). For every state of a certified set
    (:func:`inside`) it is non-empty, and any ``u`` from it keeps the joint in that set and
    inside its limits for ever. Maximal sets are exact (``ε = 0``).

    Args:
        set_: A :class:`~viability.sets.ConvexPolygon` (e.g. from
            :func:`~viability.certify.sampled_polygon`), a
            :class:`~viability.sets.VelocityBand` or a :class:`~viability.sets.MaximalSet`;
            or a sequence of ``n`` of them, one per joint.
        limits: :class:`~viability.limits.JointLimits` for one set; for ``n`` sets a
            :class:`~viability.limits.RobotLimits` or a sequence of ``n`` JointLimits.
        x: States ``(q, q̇)`` [rad, rad/s]: shape (..., 2) for one set, (..., n, 2) for ``n``.
            (For a whole robot on the stacked state ``(q_1..q_n, q̇_1..q̇_n)``, see
            :class:`~viability.certify.StepBounds`.)
        period: Sampling period ``T`` [s].
        integration: ``"acceleration"`` or ``"velocity"`` (:mod:`viability.certify.scheme`).
        tol: Relative tolerance of the allowance (0: exact, no allowance).

    Returns:
        ``(lo, hi)`` [rad/s²], each of shape ``x.shape[:-1]``. ``lo > hi`` means that no
        admissible input exists (reported, not raised); so it is for a state farther than
        :data:`~viability.certify.far.REACH` spans outside the limits (evaluated at its
        stand-in, :mod:`viability.certify.far`).

    Raises:
        SetError: Bad arguments (a non-finite state among them), or a polygon recorded for
            another period or scheme, or not viable for this call
            (:mod:`viability.certify.trust`).

    Examples:
        >>> from viability.limits import JointLimits
        >>> from viability.certify import sampled_polygon
        >>> lim = JointLimits.symmetric(1.0, 1.0, 10.0)
        >>> lo, hi = admissible_interval(sampled_polygon(lim, 4, 0.008), lim, [0.0, 0.0], 0.008)
        >>> float(lo), float(hi)
        (-10.0, 10.0)
    """
    return call_interval(step_call(set_, limits, x, period, integration, tol))


def call_interval(call: StepCall) -> Interval:
    """:func:`admissible_interval` of a validated call (internal)."""
    parts = [runtime_interval(s, j, xs, call.period, call.integration, call.tol)
             for s, j, xs in call.joints]
    if not call.stacked:
        return parts[0]
    return (np.stack([p[0] for p in parts], axis=-1), np.stack([p[1] for p in parts], axis=-1))


def inside(set_: SetLike, limits: JointLimits, x: ArrayLike, period: float, *,
           tol: float = REL_TOL, integration: str | None = None) -> NDArray[np.bool_]:
    """Whether each state is in the *certified set* of ``set_``: the one predicate of "inside".

    For a polygon or band ``A x ≤ b`` that is ``A x ≤ b + 2h`` (the round-off allowance of
    :mod:`viability.certify.tolerance`): exactly the states a certificate speaks for, the
    states from which :func:`admissible_interval` is never empty, and what the MPC's guard and
    the test-suite's oracle test. For a maximal set it is membership of the discrete-time
    maximal set (greedy braking keeps the position within limits), exact.

    Args:
        set_: Polygon, band or maximal set.
        limits: The joint's limits.
        x: States, shape (..., 2).
        period: ``T`` [s].
        tol: Relative tolerance of the allowance.
        integration: The scheme the set must be certified for (default: the one a
            :class:`~viability.sets.ViablePolygon` records, else ``"acceleration"``).

    Returns:
        Shape (...,).

    Raises:
        SetError: Bad arguments (a non-finite state among them), or a polygon that is not
            certified for this period and scheme (:mod:`viability.certify.trust`).

    Examples:
        >>> from viability.limits import JointLimits
        >>> from viability.certify import sampled_polygon
        >>> lim = JointLimits.symmetric(1.0, 1.0, 10.0)
        >>> p = sampled_polygon(lim, 4, 0.008)
        >>> inside(p, lim, [[0.0, 0.0], [1.0, 0.0]], 0.008).tolist()
        [True, False]
    """
    xs = check_states(x)
    T = check_period(period)
    lim = as_joint_limits(limits)
    rho = check_tol(tol)
    scheme = check_integration(getattr(set_, "integration", None) or "acceleration"
                               if integration is None else integration)
    check_certified(_check_set(set_), lim, T, scheme, rho, joint_label(lim))
    xs = stand_in(xs, lim, T)
    if isinstance(set_, MaximalSet):
        return in_sampled_maximal(lim, xs, T)
    finite = np.all(np.isfinite(xs), axis=-1)
    fr = frame(set_)  # type: ignore[arg-type]
    return np.asarray(finite & frame_inside(fr, relative(xs, fr.qc),
                                            INSIDE * allowance(lim, T, rho).rows(fr.A)))


def frame_inside(fr: Frame, ys: NDArray[np.float64],
                 allow: NDArray[np.float64]) -> NDArray[np.bool_]:
    """``A y ≤ b_c + allow`` per state ``ys`` (..., 2) in the frame ``fr`` (internal).

    Row by row as ``A_q y + A_q̇ q̇`` (the expression :meth:`StepBounds.inside` evaluates).
    """
    with np.errstate(invalid="ignore"):
        lhs = fr.A[:, 0] * ys[..., :1] + fr.A[:, 1] * ys[..., 1:]
        return np.asarray(np.all(lhs <= fr.b + allow, axis=-1))


def split_joints(set_: SetLike | Sequence[SetLike],
                 limits: JointLimits | RobotLimits | Sequence[JointLimits], x: ArrayLike,
                 ) -> tuple[list[tuple[SetLike, JointLimits]], NDArray[np.float64] | None]:
    """Validate the one-set or ``n``-set calling form shared by the per-step functions.

    Returns:
        ``(pairs, xs)``: one ``(set, limits)`` pair per joint, and for ``n`` sets the states
        ``x`` validated to shape (..., n, 2); for one set ``xs`` is None (``x`` not checked
        yet: each caller checks it in its own order).
    """
    if isinstance(set_, (ConvexPolygon, VelocityBand, MaximalSet)):
        return [(set_, as_joint_limits(limits))], None
    if isinstance(set_, (str, bytes)) or not isinstance(set_, Sequence):
        raise SetError(f"set_ must be a ConvexPolygon, a VelocityBand, a MaximalSet or a "
                       f"sequence of them, got {type(set_).__name__}")
    sets = [_check_set(s) for s in set_]
    if isinstance(limits, JointLimits):
        joints = [limits]
    elif isinstance(limits, (RobotLimits, Sequence)):
        joints = [as_joint_limits(j) for j in limits]
    else:
        joints = [as_joint_limits(limits)]
    xs = check_states(x)
    if len(joints) != len(sets) or xs.ndim < 2 or xs.shape[-2] != len(sets):
        raise SetError(f"{len(sets)} sets need {len(sets)} joint limits and x of shape "
                       f"(..., {len(sets)}, 2), got {len(joints)} limits and x {xs.shape}")
    return list(zip(sets, joints, strict=True)), xs
