r"""Convex polygons in the phase plane ``x = (q, q̇)``, in half-plane and vertex form.

A :class:`ConvexPolygon` holds both descriptions of one bounded convex set,

.. math::

    \mathcal{P} = \{x \in \mathbb{R}^2 : A x \le b\}, \qquad \|A_i\|_2 = 1,

with its vertices listed counter-clockwise. It is built either from vertices
(:meth:`ConvexPolygon.from_vertices`) or from any half-plane description, redundant rows
included (:meth:`ConvexPolygon.from_halfplanes`, which uses :mod:`scipy.spatial`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

from viability._validate import check_reals, check_states
from viability.errors import SetError

__all__ = ["ConvexPolygon", "shoelace_area"]

_TOL = 1e-12


def shoelace_area(vertices: ArrayLike) -> float:
    """Signed area of a closed polygon (positive when counter-clockwise), vertices (m, 2)."""
    v = np.asarray(vertices, dtype=float)
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _clean_ccw(vertices: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """Drop repeated and collinear vertices of a CCW polygon."""
    v = vertices
    keep = np.linalg.norm(v - np.roll(v, 1, axis=0), axis=1) > tol
    v = v[keep] if keep.any() else v[:1]
    changed = True
    while changed and len(v) > 3:
        prev, nxt = np.roll(v, 1, axis=0), np.roll(v, -1, axis=0)
        e1, e2 = v - prev, nxt - v
        cross = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        scale = np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)
        flat = np.abs(cross) <= tol * np.maximum(scale, tol)
        changed = bool(flat.any())
        if changed:
            v = np.delete(v, int(np.argmax(flat)), axis=0)
    return v


@dataclass(frozen=True, eq=False)
class ConvexPolygon:
    """A bounded convex polygon in the ``(q, q̇)`` plane.

    Attributes:
        A: Outward unit normals of the edges, shape (m, 2), one row per edge; a row acts on
            ``x = (q, q̇)`` [rad, rad/s].
        b: Offsets, shape (m,): the polygon is ``A @ x <= b``.
        vertices: Vertices counter-clockwise, shape (m, 2); edge ``i`` runs from
            ``vertices[i]`` to ``vertices[i + 1]`` (cyclic), and ``A[i]`` is its normal.

    Examples:
        >>> sq = ConvexPolygon.from_vertices([[0, 0], [1, 0], [1, 1], [0, 1]])
        >>> sq.area, bool(sq.contains([0.5, 0.5])), sq.A.shape
        (1.0, True, (4, 2))
    """

    A: NDArray[np.float64]
    b: NDArray[np.float64]
    vertices: NDArray[np.float64]

    def __post_init__(self) -> None:
        for name in ("A", "b", "vertices"):
            arr = np.array(getattr(self, name), dtype=float)  # a private, read-only copy
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    @classmethod
    def from_vertices(cls, vertices: ArrayLike, tol: float = 1e-10) -> ConvexPolygon:
        """Build from vertices listed in order (either orientation), shape (m, 2), m >= 3.

        Repeated and collinear vertices are dropped. Raises :class:`SetError` when the points
        are not the vertices of a convex polygon with positive area.
        """
        v = np.array(check_reals("vertices", vertices, "an array of numbers of shape (m, 2)"))
        if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3 or not np.isfinite(v).all():
            raise SetError(f"vertices must be a finite array of shape (m, 2), m >= 3, "
                           f"got shape {v.shape}")
        if shoelace_area(v) < 0:
            v = v[::-1]
        v = _clean_ccw(v, tol)
        if len(v) < 3 or shoelace_area(v) <= tol:
            raise SetError("vertices must enclose a positive area, got a degenerate polygon")
        e = np.roll(v, -1, axis=0) - v
        cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
        if (cross < -tol * np.max(np.abs(v)) ** 2).any():
            raise SetError("vertices must describe a convex polygon, got a reflex vertex")
        normals = np.stack([e[:, 1], -e[:, 0]], axis=1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        return cls(A=normals, b=np.einsum("ij,ij->i", normals, v), vertices=v)

    @classmethod
    def from_halfplanes(cls, A: ArrayLike, b: ArrayLike) -> ConvexPolygon:
        """Build from ``A x <= b`` (rows need not be unit nor irredundant), A (m, 2), b (m,).

        Raises :class:`SetError` when the set is empty, unbounded or has no interior.
        """
        A_ = np.array(check_reals("A", A, "an array of numbers of shape (m, 2)"))
        b_ = np.array(check_reals("b", b, "an array of numbers of shape (m,)")).reshape(-1)
        if A_.ndim != 2 or A_.shape[1] != 2 or A_.shape[0] != b_.shape[0] or A_.shape[0] < 3:
            raise SetError(f"A must have shape (m, 2) with m >= 3 and b shape (m,), "
                           f"got A {A_.shape} and b {b_.shape}")
        if not (np.isfinite(A_).all() and np.isfinite(b_).all()):
            raise SetError("A and b must be finite")
        norms = np.linalg.norm(A_, axis=1)
        if (norms <= _TOL).any():
            raise SetError(f"A must have no zero row, got row {int(np.argmin(norms))} = 0")
        A_, b_ = A_ / norms[:, None], b_ / norms
        angles = np.sort(np.arctan2(A_[:, 1], A_[:, 0]))
        gaps = np.diff(np.concatenate([angles, angles[:1] + 2 * np.pi]))
        if gaps.max() >= np.pi - 1e-12:
            raise SetError("A x <= b must describe a bounded set, got an unbounded one")
        # Chebyshev centre: max r s.t. A x + r <= b (rows are unit), bounded box on x.
        res = linprog(c=[0.0, 0.0, -1.0], A_ub=np.hstack([A_, np.ones((len(b_), 1))]), b_ub=b_,
                      bounds=[(None, None), (None, None), (0, None)], method="highs")
        if res.status != 0 or res.x[2] <= 1e-12:
            raise SetError("A x <= b must describe a set with an interior, got an empty "
                           "or flat one")
        centre = res.x[:2]
        try:
            hs = HalfspaceIntersection(np.hstack([A_, -b_[:, None]]), centre)
            hull = ConvexHull(hs.intersections)
        except QhullError as e:  # pragma: no cover - guarded by the LP above
            raise SetError(f"A x <= b could not be intersected: {e}") from e
        return cls.from_vertices(hs.intersections[hull.vertices])

    @property
    def area(self) -> float:
        """Area of the polygon [rad²/s]."""
        return shoelace_area(self.vertices)

    @property
    def n_edges(self) -> int:
        """Number of edges (rows of ``A``)."""
        return int(self.A.shape[0])

    def margin(self, x: ArrayLike) -> NDArray[np.float64]:
        """Largest constraint value ``max_i (A_i x - b_i)`` per state; ``<= 0`` means inside.

        Args:
            x: States, shape (..., 2).

        Returns:
            Shape (...,).
        """
        x = check_states(x)
        out: NDArray[np.float64] = np.max(x @ self.A.T - self.b, axis=-1)
        return out

    def contains(self, x: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
        """Whether each state of ``x`` (shape (..., 2)) lies in the polygon, shape (...,)."""
        return self.margin(x) <= tol

    def intersect(self, A: ArrayLike, b: ArrayLike) -> ConvexPolygon:
        """The polygon cut by the extra half-planes ``A x <= b``."""
        return ConvexPolygon.from_halfplanes(np.vstack([self.A, np.atleast_2d(A)]),
                                             np.concatenate([self.b, np.ravel(b)]))

    def clip_box(self, q_lo: float, q_hi: float, v_lo: float, v_hi: float) -> float:
        """Area [rad²/s] of the part of the polygon inside ``[q_lo, q_hi] × [v_lo, v_hi]``."""
        box_A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
        box_b = np.array([q_hi, -q_lo, v_hi, -v_lo])
        try:
            return self.intersect(box_A, box_b).area
        except SetError:
            return 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict with ``A`` (rows [a_q, a_qd]), ``b``, ``vertices`` and ``area``."""
        return {"A": self.A.tolist(), "b": self.b.tolist(), "vertices": self.vertices.tolist(),
                "area": self.area}
