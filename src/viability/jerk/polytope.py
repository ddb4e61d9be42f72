"""Polytopes ``A x ≤ b`` on ``x = (q, q̇, q̈)`` with unit rows, and their robot-level stacking.

A :class:`JerkPolytope` is built as the convex hull of a finite set of states
(:meth:`JerkPolytope.hull`); the discrete-time construction of a *viable* one is
:func:`~viability.jerk.construction.sampled_polytope`, its certificate
:func:`~viability.jerk.certificate.certify_polytope`. :func:`stack_polytopes` puts one per
joint on the stacked state, the layout of :func:`viability.sets.stack` one derivative more.

Pure numpy/scipy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.errors import SetError
from viability.jerk.maximal import JerkMaximalSet
from viability.limits import JerkLimits

__all__ = ["JerkPolytope", "axis_scale", "stack_polytopes"]

Array = NDArray[np.float64]


def _merge_facets(eq: Array, tol: float) -> Array:
    """Unique facet equations ``[n, -c]`` (unit ``n``) up to ``tol``, shape (m, 4)."""
    keys = np.round(eq / tol).astype(np.int64)
    _, idx = np.unique(keys, axis=0, return_index=True)
    return eq[np.sort(idx)]


@dataclass(frozen=True, eq=False)
class JerkPolytope:
    """A convex polytope ``A x ≤ b`` in ``(q, q̇, q̈)`` with its vertices.

    Attributes:
        A: Rows ``[a_q, a_q̇, a_q̈]``, unit Euclidean norm, shape (m, 3).
        b: Offsets, shape (m,).
        vertices: Extreme points, shape (k, 3) [rad, rad/s, rad/s²].
        limits: The joint's limits.
        period: Sampling period [s] it was built for, or None.
        info: Construction details (JSON-ready).
    """

    A: Array
    b: Array
    vertices: Array
    limits: JerkLimits
    period: float | None = None
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("A", "b", "vertices"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.A.ndim != 2 or self.A.shape[1] != 3 or self.b.shape != (self.A.shape[0],):
            raise SetError(f"A must have shape (m, 3) and b (m,), got {self.A.shape} and "
                           f"{self.b.shape}")

    @classmethod
    def hull(cls, points: ArrayLike, limits: JerkLimits, period: float | None = None,
             info: dict[str, Any] | None = None) -> JerkPolytope:
        """The convex hull of ``points`` (shape (k, 3), k >= 4, not coplanar)."""
        from scipy.spatial import ConvexHull, QhullError

        pts = np.asarray(points, dtype=float)
        scale = axis_scale(limits)
        try:
            h = ConvexHull(pts / scale)
        except (QhullError, ValueError) as e:
            raise SetError(f"points must span a 3-D polytope: {e}") from e
        eq = _merge_facets(h.equations, 1e-11)
        A = eq[:, :3] / scale
        nrm = np.linalg.norm(A, axis=1)
        A = A / nrm[:, None]
        verts = pts[h.vertices]
        b = np.max(verts @ A.T, axis=0)  # every vertex inside its own hull, exactly
        return cls(A=A, b=b, vertices=verts, limits=limits, period=period,
                   info=dict(info or {}))

    def margin(self, x: ArrayLike) -> Array:
        """``max_i (A_i x - b_i)`` per state (``<= 0`` inside), shape (...,)."""
        xs = np.asarray(x, dtype=float)
        out: Array = np.max(xs @ self.A.T - self.b, axis=-1)
        return out

    def contains(self, x: ArrayLike, tol: float = 0.0) -> NDArray[np.bool_]:
        """Whether each state (shape (..., 3)) satisfies ``A x ≤ b + tol``."""
        return self.margin(x) <= tol

    @cached_property
    def volume(self) -> float:
        """Volume [rad²/s³]."""
        from scipy.spatial import ConvexHull

        scale = axis_scale(self.limits)
        return float(ConvexHull(self.vertices / scale).volume * np.prod(scale))

    @property
    def facet_counts(self) -> dict[str, int]:
        """Rows guarding ``q_max`` (``a_q > 0``), ``q_min`` (``a_q < 0``), and the others."""
        aq = self.A[:, 0]
        tiny = 1e-12
        return {"upper": int(np.sum(aq > tiny)), "lower": int(np.sum(aq < -tiny)),
                "velocity_acceleration": int(np.sum(np.abs(aq) <= tiny))}

    def volume_ratio(self) -> float:
        """Volume relative to the maximal set's (:class:`JerkMaximalSet`)."""
        return self.volume / JerkMaximalSet(self.limits).volume

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``A``, ``b``, ``vertices``, ``volume``, ``volume_ratio``, more."""
        return {"A": self.A.tolist(), "b": self.b.tolist(), "vertices": self.vertices.tolist(),
                "volume": self.volume, "volume_ratio": self.volume_ratio(),
                "facets": self.facet_counts, "rows": int(self.A.shape[0]),
                "limits": self.limits.to_dict(), "period": self.period, **self.info}


def stack_polytopes(polytopes: Sequence[JerkPolytope]) -> tuple[Array, Array, tuple[slice, ...]]:
    """Stack one polytope per joint into ``A x ≤ b`` on ``x = (q_1…q_n, q̇_1…q̇_n, q̈_1…q̈_n)``.

    Joint ``i``'s rows become rows on columns ``i``, ``n + i`` and ``2n + i``, in order (the
    layout of :func:`viability.sets.stack`, one derivative more).

    Args:
        polytopes: One :class:`JerkPolytope` per joint.

    Returns:
        ``(A, b, rows)``: shapes (Σ m_i, 3 n) and (Σ m_i,); ``rows[i]`` slices joint ``i``'s.

    Raises:
        SetError: No polytope given.

    Examples:
        >>> P = JerkPolytope.hull([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
        ...                       JerkLimits.symmetric(1, 1, 1, 10))
        >>> A, b, rows = stack_polytopes([P, P])
        >>> A.shape, rows[1]
        ((8, 6), slice(4, 8, None))
    """
    n = len(polytopes)
    if n == 0:
        raise SetError("polytopes must hold at least one polytope, got 0")
    m = [int(p.A.shape[0]) for p in polytopes]
    A = np.zeros((sum(m), 3 * n))
    rows, start = [], 0
    for i, (p, mi) in enumerate(zip(polytopes, m, strict=True)):
        A[start:start + mi, [i, n + i, 2 * n + i]] = p.A
        rows.append(slice(start, start + mi))
        start += mi
    b = np.concatenate([p.b for p in polytopes])
    A.setflags(write=False)
    b.setflags(write=False)
    return A, b, tuple(rows)


def axis_scale(limits: JerkLimits) -> Array:
    """Per-axis scale ``(q range, q̇ span, q̈ span)`` for well-conditioned hulls and cuts."""
    return np.array([limits.q_max - limits.q_min, limits.v_max - limits.v_min,
                     limits.a_max - limits.a_min])
