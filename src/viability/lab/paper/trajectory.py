r"""The reference of the paper's experiments: a joint-space line with a trapezoidal timing law.

.. math::

    Q_{des}(t) = Q_{start} + (Q_{end} - Q_{start})\, r(t)  \qquad \text{(Eq. 33)}

where ``r`` rises from 0 to 1 over ``[0, t_end]`` with a trapezoidal velocity profile: constant
acceleration for ``f t_end``, constant speed, then a symmetric deceleration (Fig. 6). The paper
does not give ``f``; :data:`DEFAULT_ACCEL_FRACTION` documents our choice.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_positive, check_real
from viability.errors import SetError

__all__ = ["DEFAULT_ACCEL_FRACTION", "LineReference", "trapezoid"]

#: Acceleration-phase fraction ``f`` of the trapezoid (see :mod:`viability.lab.paper.experiments`
#: for why 0.3: it lies in one of the two windows of ``f`` where the reference of joint 1 has
#: every property the paper states of it, in both experiments).
DEFAULT_ACCEL_FRACTION = 0.3


def trapezoid(t: ArrayLike, t_end: float, f: float) -> tuple[NDArray[np.float64], ...]:
    """Trapezoidal timing law ``r(t)`` and its derivatives.

    Args:
        t: Times [s], any shape; clamped to ``[0, t_end]`` (``r = 0`` before, 1 after).
        t_end: Duration [s], > 0.
        f: Acceleration-phase length as a fraction of ``t_end``, in ``(0, 0.5]``.

    Returns:
        ``(r, ṙ, r̈)`` [1, 1/s, 1/s²], each the shape of ``t``.

    Examples:
        >>> r, rd, _ = trapezoid([0.0, 1.0, 2.0], t_end=2.0, f=0.25)
        >>> r.tolist(), rd.tolist()
        ([0.0, 0.5, 1.0], [0.0, 0.6666666666666666, 0.0])
    """
    t_end = check_positive("t_end", t_end)
    f = check_real("f", f)
    if not 0.0 < f <= 0.5:
        raise SetError(f"f must be in (0, 0.5], got {f!r}")
    ta = f * t_end
    v = 1.0 / (t_end - ta)
    a = v / ta
    tt = np.clip(np.asarray(t, dtype=float), 0.0, t_end)
    back = t_end - tt
    r = np.where(tt < ta, 0.5 * a * tt**2,
                 np.where(back < ta, 1.0 - 0.5 * a * back**2, v * (tt - 0.5 * ta)))
    rd = np.where(tt < ta, a * tt, np.where(back < ta, a * back, v))
    rdd = np.where(tt < ta, a, np.where(back < ta, -a, 0.0))
    inside = (np.asarray(t, dtype=float) > 0) & (np.asarray(t, dtype=float) < t_end)
    return r, np.where(inside, rd, 0.0), np.where(inside, rdd, 0.0)


@dataclass(frozen=True, eq=False)
class LineReference:
    """The reference of Eq. 33 for ``n`` joints.

    Attributes:
        q_start: Start positions [rad], shape (n,).
        q_end: End positions [rad], shape (n,).
        t_end: Duration [s].
        f: Acceleration-phase fraction of the trapezoid.
    """

    q_start: NDArray[np.float64]
    q_end: NDArray[np.float64]
    t_end: float
    f: float = DEFAULT_ACCEL_FRACTION

    def __post_init__(self) -> None:
        for name in ("q_start", "q_end"):
            arr = np.array(getattr(self, name), dtype=float, ndmin=1)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.q_start.shape != self.q_end.shape or self.q_start.ndim != 1:
            raise SetError(f"q_start and q_end must have one shape (n,), got "
                           f"{self.q_start.shape} and {self.q_end.shape}")
        trapezoid(0.0, self.t_end, self.f)  # validates t_end and f

    def __call__(self, t: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        """Desired ``(q, q̇, q̈)`` at times ``t`` (shape (k,)): each of shape (k, n)."""
        r, rd, rdd = trapezoid(np.atleast_1d(np.asarray(t, dtype=float)), self.t_end, self.f)
        dq = self.q_end - self.q_start
        return (self.q_start + r[:, None] * dq, rd[:, None] * dq, rdd[:, None] * dq)
