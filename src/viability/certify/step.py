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

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.certify.band import band_eps
from viability.certify.braking import brake_states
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
from viability.errors import SetError
from viability.limits import RobotLimits
from viability.sets.band import VelocityBand
from viability.sets.geometry import ConvexPolygon

__all__ = ["StepBounds"]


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

    def _split(self, x: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        xs = np.asarray(x, dtype=float)
        if xs.shape != (2 * self._n,):
            raise SetError(f"x must be the stacked state (q_1..q_n, qd_1..qd_n) of shape "
                           f"({2 * self._n},), got shape {xs.shape}")
        return xs[:self._n], xs[self._n:]

    def acceleration_box(self, x: ArrayLike) -> Interval:
        """Per-joint ``[u_lo, u_hi]`` [rad/s²] from the stacked state ``x`` (2 n,), each (n,).

        ``u_lo > u_hi`` marks a joint outside its certified set (no admissible input). Bit
        for bit the ends :func:`~viability.certify.admissible_interval` gives each joint.
        """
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
        lo, hi = self.acceleration_box(x)
        v = np.asarray(x, dtype=float)[self._n:]
        return v + self.period * lo, v + self.period * hi

    def inside(self, x: ArrayLike) -> NDArray[np.bool_]:
        """Whether each joint's state is in its certified set (``A x ≤ b + 2h``), shape (n,)."""
        q, v = self._split(x)
        y = q - self._qc
        viol = self._Aq * y[self._joint] + self._Av * v[self._joint] - self._inside_b
        with np.errstate(invalid="ignore"):
            worst = np.maximum.reduceat(viol, self._starts)
        return np.asarray((worst <= 0) & np.isfinite(q) & np.isfinite(v))

    def braking(self, x: ArrayLike) -> NDArray[np.float64]:
        """The braking law (:func:`~viability.certify.braking_acceleration`) per joint, (n,)."""
        lo, hi = self.acceleration_box(x)
        q, v = self._split(x)
        u = np.clip(-v / self.period, lo, hi)
        bad = ~(lo <= hi)
        for i in np.flatnonzero(bad).tolist():
            u[i] = float(brake_states(self.sets[i], self.limits.joint(i),
                                      np.array([q[i], v[i]]), self.period, self.integration,
                                      self.tol))
        return np.asarray(u, dtype=float)
