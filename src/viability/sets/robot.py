"""Robot-level constraints: one ``A x <= b`` for ``n`` joints.

The state is ordered ``x = (q_1, …, q_n, q̇_1, …, q̇_n)`` (all positions, then all velocities),
shape (2 n,). Joint ``i``'s rows act on columns ``i`` and ``n + i`` only, so ``A`` is stored as
a :class:`scipy.sparse.csr_matrix` with two non-zeros per row.

Any per-joint set in half-plane form ``A (q, q̇) <= b`` can be stacked (:class:`HalfPlaneSet`):
a :class:`~viability.sets.ConvexPolygon` (or :class:`~viability.sets.ViablePolygon`) for a
bounded joint, a :class:`~viability.sets.VelocityBand` for a continuous one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_reals, check_stacked, check_states
from viability.errors import SetError
from viability.limits import RobotLimits
from viability.sets.polygon import ViablePolygon, optimal_polygon

__all__ = ["HalfPlaneSet", "StackedConstraints", "halfplane_margin", "robot_polygons", "stack"]


class HalfPlaneSet(Protocol):
    """A per-joint set ``{(q, q̇): A (q, q̇) <= b}`` that :func:`stack` accepts.

    :class:`~viability.sets.ConvexPolygon`, :class:`~viability.sets.ViablePolygon` and
    :class:`~viability.sets.VelocityBand` qualify. A set that also has a ``limits``
    attribute (a :class:`~viability.limits.JointLimits`) lends it its name and its limits
    in :meth:`StackedConstraints.to_dict`.
    """

    @property
    def A(self) -> NDArray[np.float64]:
        """Rows on the joint's ``(q, q̇)``, shape (m, 2)."""
        ...

    @property
    def b(self) -> NDArray[np.float64]:
        """Offsets, shape (m,)."""
        ...


def halfplane_margin(A: ArrayLike, b: ArrayLike, x: ArrayLike) -> NDArray[np.float64]:
    """``max_i (A_i x - b_i)`` per state: ``<= 0`` inside ``{A x <= b}``.

    Args:
        A: Dense rows, shape (m, k).
        b: Offsets, shape (m,).
        x: States, shape (..., k).

    Returns:
        The largest row violation per state, shape (...,), in the units of ``b``.

    Examples:
        >>> halfplane_margin([[0.0, 1.0], [0.0, -1.0]], [3.0, 2.0], [[5.0, 1.0], [0.0, -4.0]])
        array([-2.,  2.])
    """
    A_ = np.asarray(A, dtype=float)
    xs = check_states(x, width=A_.shape[-1]) if A_.ndim == 2 else check_reals("x", x)
    return np.asarray(np.max(xs @ A_.T - np.asarray(b), axis=-1), dtype=float)


@dataclass(frozen=True, eq=False)
class StackedConstraints:
    """Per-joint sets stacked into ``A x <= b`` on ``x = (q_1…q_n, q̇_1…q̇_n)``.

    Attributes:
        A: Sparse matrix, shape (m, 2 n).
        b: Offsets, shape (m,).
        rows: ``rows[i]`` is the slice of rows that belong to joint ``i``.
        polygons: The joints' sets (polygons, velocity bands, ...), in stacked order.
        names: Joint names, in stacked order.
    """

    A: sp.csr_matrix
    b: NDArray[np.float64]
    rows: tuple[slice, ...]
    polygons: tuple[HalfPlaneSet, ...]
    names: tuple[str, ...]

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.polygons)

    def dense(self) -> NDArray[np.float64]:
        """``A`` as a dense array, shape (m, 2 n)."""
        return np.asarray(self.A.toarray())

    def margin(self, x: ArrayLike) -> NDArray[np.float64]:
        """``max(A x - b)`` per state; ``x`` has shape (..., 2 n), finite, result (...,)."""
        x = check_stacked(x, self.n)
        flat = np.asarray((self.A @ x.reshape(-1, 2 * self.n).T).T) - self.b
        out: NDArray[np.float64] = np.max(flat, axis=-1).reshape(x.shape[:-1])
        return out

    def contains(self, x: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
        """Whether each stacked state (shape (..., 2 n)) satisfies every row."""
        return self.margin(x) <= tol

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: stacked ``A`` (dense rows), ``b`` and per-joint entries."""
        joints = []
        for name, poly in zip(self.names, self.polygons, strict=True):
            entry: dict[str, Any] = {"name": name, "A": poly.A.tolist(), "b": poly.b.tolist()}
            lim = getattr(poly, "limits", None)
            if lim is not None:
                entry["limits"] = lim.to_dict()
            joints.append(entry)
        return {"A": self.dense().tolist(), "b": self.b.tolist(), "joints": joints,
                "state_order": "q_1..q_n, qd_1..qd_n"}


def stack(polygons: Sequence[HalfPlaneSet], names: Sequence[str] = ()) -> StackedConstraints:
    """Stack one set per joint into :class:`StackedConstraints`.

    Joint ``i``'s rows ``A_i`` (m_i, 2) become rows on columns ``i`` and ``n + i`` of the
    stacked ``A``, shape (Σ m_i, 2 n), in the order of ``polygons``; zero coefficients are
    kept as stored entries (two per row).

    Args:
        polygons: One :class:`HalfPlaneSet` per joint (polygons, velocity bands, mixed).
        names: Joint names, one per set; by default each set's ``limits.name``, else
            ``"joint<i>"`` (1-based).

    Returns:
        The stacked constraints (``b`` read-only, shape (Σ m_i,)).

    Raises:
        SetError: No set given, or ``names`` of the wrong length.

    Examples:
        >>> from viability.limits import RobotLimits
        >>> c = stack(robot_polygons(RobotLimits.symmetric(3, [2, 3], 3), sides=2))
        >>> c.A.shape, bool(c.contains(np.zeros(4)))
        ((12, 4), True)
        >>> from viability.sets import VelocityBand
        >>> c = stack([robot_polygons(RobotLimits.symmetric(3, 2, 3), 2)[0], VelocityBand(-1, 1)])
        >>> c.A.shape, c.names, bool(c.contains([0.0, 1e6, 0.0, 0.5]))
        ((8, 4), ('joint1', 'joint2'), True)
    """
    n = len(polygons)
    if n == 0:
        raise SetError("polygons must hold at least one polygon, got 0")
    for i, p in enumerate(polygons):
        if not (hasattr(p, "A") and hasattr(p, "b")):
            raise SetError(f"polygons[{i}] must be a set with rows A and offsets b (a polygon or "
                           f"a velocity band), got {type(p).__name__}")
    names = tuple(names) or tuple(getattr(getattr(p, "limits", None), "name", "") or
                                  f"joint{i + 1}" for i, p in enumerate(polygons))
    if len(names) != n:
        raise SetError(f"names must have {n} entries, got {len(names)}")
    blocks, rows, start = [], [], 0
    r_idx, c_idx, vals = [], [], []
    for i, p in enumerate(polygons):
        Ai = np.asarray(p.A)
        m = int(Ai.shape[0])
        rr = np.arange(start, start + m)
        r_idx += [rr, rr]
        c_idx += [np.full(m, i), np.full(m, n + i)]
        vals += [Ai[:, 0], Ai[:, 1]]
        blocks.append(p.b)
        rows.append(slice(start, start + m))
        start += m
    A = sp.csr_matrix((np.concatenate(vals), (np.concatenate(r_idx), np.concatenate(c_idx))),
                      shape=(start, 2 * n))
    b = np.concatenate(blocks)
    b.setflags(write=False)
    return StackedConstraints(A=A, b=b, rows=tuple(rows), polygons=tuple(polygons), names=names)


def robot_polygons(limits: RobotLimits, sides: int) -> list[ViablePolygon]:
    """The optimal polygon of every joint of ``limits`` (see :func:`optimal_polygon`)."""
    return [optimal_polygon(j, sides) for j in limits]
