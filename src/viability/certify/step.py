r"""One-step bounds for a whole robot, on the stacked state, vectorised over joints.

A one-step QP controller (QP-IK at the acceleration or the velocity level) needs, at every
step, the box of next inputs that keep every joint in its certified set: that box is the
product of the joints' admissible intervals (:func:`~viability.certify.admissible_interval`,
the runtime column of :mod:`viability.certify.tolerance`), and any input in it keeps every
joint inside its set and its limits for ever. :class:`StepBounds` precomputes every
per-joint array once, so that a step is a few numpy operations on all joints at once, on the
stacked state ``x = (q_1..q_n, q̇_1..q̇_n)`` used everywhere else:

* :meth:`StepBounds.acceleration_box` — ``[u_lo, u_hi]`` for an acceleration-level QP;
* :meth:`StepBounds.velocity_box` — ``[v⁺_lo, v⁺_hi] = q̇ + T [u_lo, u_hi]`` for a velocity-level
  QP (pink, mink: the step variable is the velocity held over the next period);
* :meth:`StepBounds.inside` — the certified-set predicate per joint;
* :meth:`StepBounds.braking` — the braking law per joint.

The same arithmetic as the one-joint functions: the same expressions of
:mod:`viability.certify.kernels`, in each set's frame, evaluated on the stacked rows of all
joints at once, so that every joint's box is bit for bit its
:func:`~viability.certify.admissible_interval` (a test checks it at large offsets and 50 sides).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._compiled import compiled_core
from viability._validate import check_reals, first_non_finite
from viability.certify.band import band_eps
from viability.certify.braking import brake_states
from viability.certify.far import reach_box
from viability.certify.kernels import (
    Interval,
    frame,
    input_gain,
    position_bounds,
    position_cap,
    row_limits,
    row_value,
)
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
from viability.limits import RobotLimits
from viability.sets.band import VelocityBand
from viability.sets.geometry import ConvexPolygon

if TYPE_CHECKING:
    from viability.certify.compiled import StepCore

__all__ = ["StepBounds"]

_T = TypeVar("_T")

_F64 = np.dtype(np.float64)


class StepBounds:
    """Admissible one-step inputs of ``n`` joints (see the module docstring).

    Args:
        sets: One certified set per joint: a polygon (e.g. from
            :func:`~viability.certify.sampled_polygon`) or, for a continuous joint, a
            :class:`~viability.sets.VelocityBand` (its position is unbounded).
        limits: The joints' limits, in the same order (a velocity band's position limits
            are not read).
        period: Sampling period ``T`` [s].
        integration: ``"acceleration"`` or ``"velocity"`` (:mod:`viability.certify.scheme`).
        tol: Relative tolerance of the round-off allowance.

    Raises:
        SetError: Bad arguments; a polygon recorded for another period or scheme, or one that
            is not viable for this call (:mod:`viability.certify.trust`).

    Every method takes the stacked state ``x`` of shape (2 n,), finite (else a
    :class:`~viability.errors.SetError` naming ``x``); a state farther than
    :data:`~viability.certify.far.REACH` spans outside a joint's limits is evaluated at its
    stand-in (:mod:`viability.certify.far`): an empty box, a finite braking input.

    Examples:
        >>> import numpy as np
        >>> from viability.certify import sampled_polygon
        >>> from viability.paper import ur10_limits
        >>> lim = ur10_limits()
        >>> sb = StepBounds([sampled_polygon(j, 4, 0.008) for j in lim], lim, 0.008)
        >>> lo, hi = sb.acceleration_box(np.zeros(12))
        >>> lo.tolist() == [-3.0] * 6, hi.tolist() == [3.0] * 6
        (True, True)
    """

    def __init__(self, sets: Sequence[ConvexPolygon | VelocityBand], limits: RobotLimits,
                 period: float, *, integration: str = "acceleration",
                 tol: float = REL_TOL) -> None:
        if not isinstance(limits, RobotLimits):
            raise SetError(f"limits must be a RobotLimits, got {type(limits).__name__}")
        sets = tuple(sets)
        if len(sets) != limits.n:
            raise SetError(f"sets must hold one set per joint ({limits.n}), got {len(sets)}")
        for i, s in enumerate(sets):
            if not isinstance(s, (ConvexPolygon, VelocityBand)):
                raise SetError(f"sets[{i}] must be a ConvexPolygon or a VelocityBand, got "
                               f"{type(s).__name__}")
        self.sets = sets
        self.limits = limits
        self.period = T = check_period(period)
        self.integration = scheme = check_integration(integration)
        self.tol = rho = check_tol(tol)
        self._n = n = limits.n
        for i, (s, j) in enumerate(zip(sets, limits, strict=True)):
            check_certified(s, j, T, scheme, rho, joint_label(j, i))
        box = np.array([reach_box(j, T) for j in limits]).T
        self._x_lo = np.concatenate([box[0], box[2]])
        self._x_hi = np.concatenate([box[1], box[3]])
        # A ball around 0 inside every joint's box (the fast test of _split), when there is one.
        self._x_ball = float(np.min(np.minimum(-self._x_lo, self._x_hi)))
        eps = [Tolerance(0.0, band_eps(j.v_min, j.v_max, j.a_min, j.a_max, T, rho))
               if isinstance(s, VelocityBand) else allowance(j, T, rho)
               for s, j in zip(sets, limits, strict=True)]
        eq = np.array([e.q for e in eps])
        ev = np.array([e.v for e in eps])
        band = np.array([isinstance(s, VelocityBand) for s in sets])
        self._q_lo = np.where(band, -np.inf, limits.q_min + RUN_LIMIT * eq)
        self._q_hi = np.where(band, np.inf, limits.q_max - RUN_LIMIT * eq)
        self._v_lo = limits.v_min + RUN_LIMIT * ev
        self._v_hi = limits.v_max - RUN_LIMIT * ev
        self._a_lo, self._a_hi = limits.a_min.copy(), limits.a_max.copy()
        self._rows(eq, ev, position_gain(T, scheme))
        # Position over the period, both sides at once: distance d and speed w towards each
        # bound, for the upper bounds (first n) and the lower ones (last n).
        ar = np.arange(n)
        self._twice = np.concatenate([ar, ar])
        self._sign = np.concatenate([np.ones(n), -np.ones(n)])
        self._bound = np.concatenate([self._q_hi, -self._q_lo])
        self._T2 = T * T
        self._core: StepCore | None = None
        if compiled_core("StepBounds"):
            from viability.certify.compiled import StepCore

            self._core = StepCore(self)
            self._core.warm_up()

    def _rows(self, eq: NDArray[np.float64], ev: NDArray[np.float64], gq: float) -> None:
        """The set rows of every joint, stacked, in each set's frame (``__init__``).

        Every bound on ``u`` is one expression of :mod:`viability.certify.kernels`
        (:func:`~viability.certify.kernels.row_value`, the one
        :func:`~viability.certify.admissible_interval` evaluates), so the two agree bit for
        bit: a set row ``(b_c + 1.5 h - A_q p - A_q̇ q̇) / c`` with ``p = (q - q_c) + T q̇``; the
        velocity limits at the next sample as the rows ``±q̇ ≤ ±q̇_lim`` (``c = ±T``, giving
        ``(q̇_lim - q̇) / T``); the acceleration limits as constant rows (``c = 1``), which
        also keep every joint's group non-empty. Upper sides first, then lower ones, each
        grouped by joint. The position limits move into the frames too.
        """
        T, n, limits = self.period, self._n, self.limits
        frames = [frame(s) for s in self.sets]
        self._qc = np.array([f.qc for f in frames])
        A = np.vstack([f.A for f in frames])
        b = np.concatenate([f.b for f in frames])
        counts = np.array([len(f.b) for f in frames])
        joint = np.repeat(np.arange(n), counts)
        h = eq[joint] * np.abs(A[:, 0]) + ev[joint] * np.abs(A[:, 1])
        c = input_gain(A[:, 0], A[:, 1], T, gq)
        pos, neg = row_limits(c, np.linalg.norm(A, axis=1), T)
        if not (pos | neg).all():
            raise SetError("a set row does not act on the input (normal along the input "
                           "direction); use admissible_interval for such a set")
        self._Aq, self._Av, self._joint = A[:, 0], A[:, 1], joint
        self._inside_b = b + INSIDE * h
        self._starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.intp)
        beta = b + RUN_LAND * h
        ar, zero, one = np.arange(n), np.zeros(n), np.ones(n)
        parts = []
        for mask, sign, v_lim, a_lim in ((pos, 1.0, self._v_hi, limits.a_max),
                                         (neg, -1.0, self._v_lo, limits.a_min)):
            j = np.concatenate([joint[mask], ar, ar])
            order = np.argsort(j, kind="stable")
            cols = [np.concatenate(x)[order] for x in (
                [A[mask, 0], zero, zero], [A[mask, 1], sign * one, zero],
                [beta[mask], sign * v_lim, a_lim], [c[mask], sign * T * one, one])]
            parts.append((j[order], cols, np.searchsorted(j[order], ar).astype(np.intp)))
        (jp, cp, sp), (jn, cn, sn) = parts
        self._split_at = len(jp)
        self._rj = np.concatenate([jp, jn])
        self._rAq, self._rAv, self._rbeta, self._rc = (np.concatenate([x, y])
                                                       for x, y in zip(cp, cn, strict=True))
        self._sp, self._sn = sp, sn + len(jp)
        # The position limits in each joint's frame (a band's stay infinite).
        self._q_lo = self._q_lo - self._qc
        self._q_hi = self._q_hi - self._qc

    @property
    def n(self) -> int:
        """Number of joints."""
        return self._n

    @property
    def compiled(self) -> bool:
        """Whether the methods run on the compiled core (:mod:`viability.certify.compiled`)."""
        return self._core is not None

    def _checked(self, x: ArrayLike) -> NDArray[np.float64]:
        """``x`` as a contiguous float64 array of shape (2 n,) (finiteness not checked)."""
        xs = x if type(x) is np.ndarray and x.dtype is _F64 else check_reals(
            "x", x, "an array of numbers (q_1..q_n, qd_1..qd_n)")
        if xs.shape != (2 * self._n,):
            raise SetError(f"x must be the stacked state (q_1..q_n, qd_1..qd_n) of shape "
                           f"({2 * self._n},), got shape {xs.shape}")
        return xs if xs.flags.c_contiguous else np.ascontiguousarray(xs)

    def _compiled(self, kernel: Callable[[NDArray[np.float64]], _T],
                  xs: NDArray[np.float64]) -> _T:
        """``kernel(xs)`` on a :meth:`_checked` state; a non-finite entry: the Python error.

        The kernels signal a non-finite entry with a ValueError; :meth:`_split` then raises
        the :class:`SetError` naming it, exactly as the Python path does.
        """
        try:
            return kernel(xs)
        except ValueError:
            self._split(xs)
            raise

    def _split(self, x: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(q, q̇)`` (n,) each from a validated ``x`` (far states at their stand-in)."""
        xs = x if type(x) is np.ndarray and x.dtype is _F64 else check_reals(
            "x", x, "an array of numbers (q_1..q_n, qd_1..qd_n)")
        if xs.shape != (2 * self._n,):
            raise SetError(f"x must be the stacked state (q_1..q_n, qd_1..qd_n) of shape "
                           f"({2 * self._n},), got shape {xs.shape}")
        # One pass for NaN, inf and far states alike (hypot neither overflows nor warns);
        # the exact test only when the state leaves the ball.
        if not math.hypot(*xs.tolist()) <= self._x_ball:
            bad = first_non_finite(xs)
            if bad is not None:
                raise SetError(f"x must hold finite numbers (q_1..q_n, qd_1..qd_n), got {bad}")
            if not ((xs >= self._x_lo) & (xs <= self._x_hi)).all():
                xs = np.clip(xs, self._x_lo, self._x_hi)
        return xs[:self._n], xs[self._n:]

    def acceleration_box(self, x: ArrayLike) -> Interval:
        """Per-joint ``[u_lo, u_hi]`` [rad/s²] from the stacked state ``x`` (2 n,), each (n,).

        ``u_lo > u_hi`` marks a joint outside its certified set (no admissible input). Bit
        for bit the ends :func:`~viability.certify.admissible_interval` gives each joint.
        """
        if self._core is not None:
            out = self._compiled(self._core.box, self._checked(x))
            return out[0], out[1]
        return self._acceleration_box(x)

    def _acceleration_box(self, x: ArrayLike) -> Interval:
        """:meth:`acceleration_box` on the Python path (the reference)."""
        q, v = self._split(x)
        y = q - self._qc
        j = self._rj
        vals = row_value(self._rAq, self._rAv, self._rbeta, self._rc, (y + self.period * v)[j],
                         v[j])
        hi = np.minimum.reduceat(vals[:self._split_at], self._sp)
        lo = np.maximum.reduceat(vals, self._sn)
        n = self._n
        if self.integration == "acceleration":
            sign = self._sign
            U = self._between(self._bound - sign * y[self._twice], sign * v[self._twice])
            np.minimum(hi, U[:n], out=hi)
            np.maximum(lo, -U[n:], out=lo)
        else:
            p_lo, p_hi = position_bounds(y, v, self._q_lo, self._q_hi, self.period,
                                         self.integration)
            np.minimum(hi, p_hi, out=hi)
            np.maximum(lo, p_lo, out=lo)
        return lo, hi

    def _between(self, d: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        """``U(d, v)`` of :func:`~viability.certify.kernels.upper_position_bound` (its kernel)."""
        return position_cap(d, v, self.period)

    def velocity_box(self, x: ArrayLike) -> Interval:
        """Per-joint ``[v⁺_lo, v⁺_hi]`` [rad/s]: the next velocities of :meth:`acceleration_box`.

        For a velocity-level QP whose step variable ``v⁺`` is held over the next period
        (``q⁺ = q + T v⁺``, ``integration="velocity"``).
        """
        if self._core is not None:
            out = self._compiled(self._core.velocity_box, self._checked(x))
            return out[0], out[1]
        return self._velocity_box(x)

    def _velocity_box(self, x: ArrayLike) -> Interval:
        """:meth:`velocity_box` on the Python path (the reference)."""
        lo, hi = self._acceleration_box(x)
        v = np.asarray(x, dtype=float)[self._n:]
        return v + self.period * lo, v + self.period * hi

    def inside(self, x: ArrayLike) -> NDArray[np.bool_]:
        """Whether each joint's state is in its certified set (``A x ≤ b + 2h``), shape (n,)."""
        if self._core is not None:
            return self._compiled(self._core.inside, self._checked(x))
        return self._inside(x)

    def _inside(self, x: ArrayLike) -> NDArray[np.bool_]:
        """:meth:`inside` on the Python path (the reference)."""
        q, v = self._split(x)
        y = q - self._qc
        viol = self._Aq * y[self._joint] + self._Av * v[self._joint] - self._inside_b
        with np.errstate(invalid="ignore"):
            worst = np.maximum.reduceat(viol, self._starts)
        return np.asarray((worst <= 0) & np.isfinite(q) & np.isfinite(v))

    def braking(self, x: ArrayLike) -> NDArray[np.float64]:
        """The braking law (:func:`~viability.certify.braking_acceleration`) per joint, (n,).

        Compiled, the clip of the joints with a box runs in the kernel; the least-violation
        search of the joints without one (outside their set: rare) stays in Python.
        """
        if self._core is None:
            return self._braking(x)
        xs = self._checked(x)
        u = self._compiled(self._core.braking, xs)
        n = self._n
        if u[n]:  # joints with an empty box (NaN)
            self._recover(xs, u, np.isnan(u[:n]))
        return u[:n]

    def _braking(self, x: ArrayLike) -> NDArray[np.float64]:
        """:meth:`braking` on the Python path (the reference)."""
        lo, hi = self._acceleration_box(x)
        u = np.clip(-self._split(x)[1] / self.period, lo, hi)
        return self._recover(x, u, ~(lo <= hi))

    def _recover(self, x: ArrayLike, u: NDArray[np.float64],
                 bad: NDArray[np.bool_]) -> NDArray[np.float64]:
        """``u`` with the least-violation input of each ``bad`` joint (``brake_states``)."""
        if not bad.any():
            return np.asarray(u, dtype=float)
        q, v = self._split(x)
        for i in np.flatnonzero(bad).tolist():
            u[i] = float(brake_states(self.sets[i], self.limits.joint(i),
                                      np.array([q[i], v[i]]), self.period, self.integration,
                                      self.tol))
        return np.asarray(u, dtype=float)

    def project_acceleration(self, x: ArrayLike, u: ArrayLike
                             ) -> tuple[NDArray[np.float64], float, NDArray[np.bool_]]:
        """A solver's input clipped to :meth:`acceleration_box`: the post-solve safety net.

        A first-order QP solver (OSQP, SCS, Clarabel at default tolerances) meets its
        inequalities only to its tolerance, and an input a little outside the box can, step
        after step, carry a joint past its limits. Clipping the solution to the box before it
        is applied makes the guarantee independent of the solver's accuracy::

            u, moved, braked = bounds.project_acceleration(x, u)

        Args:
            x: The stacked state ``(q_1..q_n, q̇_1..q̇_n)`` [rad, rad/s], shape (2 n,).
            u: The solver's acceleration [rad/s²], shape (n,).

        Returns:
            ``(u_safe, moved, braked)``: ``u_safe`` [rad/s²], shape (n,), each joint's
            ``u`` clipped to its ``[u_lo, u_hi]``; ``moved`` = ``max |u_safe - u|``
            [rad/s²] (the ∞-norm, 0.0 when ``u`` was already in the box); ``braked``, shape
            (n,), True for the joints outside their certified set (empty box) and those
            whose ``u`` is not finite (a failed solve: NaN or ±inf), whose ``u_safe`` is the
            braking law's input (:meth:`braking`) instead; ``moved`` is ``inf`` when any
            ``u`` was not finite.

        Raises:
            SetError: ``x`` or ``u`` of the wrong shape, or ``u`` not real numbers.
        """
        lo, hi = self.acceleration_box(x)
        return self._clip_to(x, u, "u", lo, hi, velocity=False)

    def project_velocity(self, x: ArrayLike, v_next: ArrayLike
                         ) -> tuple[NDArray[np.float64], float, NDArray[np.bool_]]:
        """A solver's next velocity clipped to :meth:`velocity_box`: the post-solve safety net.

        The velocity-level form of :meth:`project_acceleration`, for a QP whose step variable
        is the velocity ``v⁺`` held over the next period (pink, mink, a velocity-level
        QP-IK)::

            v, moved, braked = bounds.project_velocity(x, v)

        Args:
            x: The stacked state ``(q_1..q_n, q̇_1..q̇_n)`` [rad, rad/s], shape (2 n,).
            v_next: The solver's next velocity ``v⁺`` [rad/s], shape (n,).

        Returns:
            ``(v_safe, moved, braked)``: ``v_safe`` [rad/s], shape (n,), each joint's ``v⁺``
            clipped to its ``[v⁺_lo, v⁺_hi]``; ``moved`` = ``max |v_safe - v_next|`` [rad/s]
            (the ∞-norm); ``braked``, shape (n,), True for the joints outside their certified
            set and those whose ``v⁺`` is not finite (a failed solve), whose ``v_safe`` is
            ``q̇ + T u`` with ``u`` the braking law's input; ``moved`` is ``inf`` when any
            ``v⁺`` was not finite.

        Raises:
            SetError: ``x`` or ``v_next`` of the wrong shape, or ``v_next`` not real numbers.
        """
        lo, hi = self.velocity_box(x)
        return self._clip_to(x, v_next, "v_next", lo, hi, velocity=True)

    def _clip_to(self, x: ArrayLike, w: ArrayLike, name: str, lo: NDArray[np.float64],
                 hi: NDArray[np.float64], *, velocity: bool
                 ) -> tuple[NDArray[np.float64], float, NDArray[np.bool_]]:
        """``w`` clipped to ``[lo, hi]``; braked joints get the braking input (or velocity)."""
        try:
            if np.iscomplexobj(w):
                raise TypeError("complex")
            ws = np.array(w, dtype=float)
        except (TypeError, ValueError) as e:
            raise SetError(f"{name} must be an array of {self._n} real numbers, got "
                           f"{w!r:.60}") from e
        if ws.shape != (self._n,):
            raise SetError(f"{name} must be an array of shape ({self._n},), got shape "
                           f"{ws.shape}")
        failed = ~np.isfinite(ws)  # a failed solve: its joints brake
        out = np.minimum(np.maximum(ws, lo), hi)
        braked = np.asarray(~(lo <= hi) | failed)
        if braked.any():
            stop = self.braking(x)
            if velocity:
                stop = np.asarray(x, dtype=float)[self._n:] + self.period * stop
            out = np.where(braked, stop, out)
        if failed.any():
            return out, math.inf, braked
        moved = float(np.max(np.abs(out - ws))) if self._n else 0.0
        return out, moved, braked
