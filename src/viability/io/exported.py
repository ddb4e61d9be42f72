"""The constraints container: ``A x <= b`` read back from a file, and name matching.

:class:`ExportedConstraints` is what :func:`~viability.io.load_json` and
:func:`~viability.io.load_npz` return; the layout is documented in :mod:`viability.io.export`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from viability.errors import DescriptionError, SetError
from viability.sets.robot import halfplane_margin

__all__ = ["SCHEMA", "Constraints", "ExportedConstraints", "as_arrays", "check_names"]

#: Identifier of the layout written here (also in :data:`viability.io.robot.SCHEMA`).
SCHEMA = "viability.robot_constraints/1"


class Constraints(Protocol):
    """Anything with ``A`` (m, k) and ``b`` (m,) describing ``A x <= b``."""

    @property
    def A(self) -> Any:
        """Constraint matrix, dense or sparse, shape (m, k)."""

    @property
    def b(self) -> Any:
        """Offsets, shape (m,)."""


def check_names(names: Sequence[str], available: Sequence[str], what: str,
                complete: bool = False) -> list[int]:
    """Indices of ``names`` in ``available``; no silent guess.

    Args:
        names: Requested joint names (exact), each once.
        available: The joint names on the other side.
        what: Caller name for the message (``"select"``).
        complete: Require ``names`` to be a permutation of ``available``.

    Returns:
        ``available.index(name)`` for each name, in the order of ``names``.

    Raises:
        DescriptionError: An unknown or repeated name, or (``complete``) a missing one; the
            message lists the names on both sides.
    """
    names = [str(n) for n in names]
    unknown = [n for n in names if n not in available]
    repeated = sorted({n for n in names if names.count(n) > 1})
    missing = [n for n in available if n not in names] if complete else []
    if unknown or repeated or missing or not names:
        why = "; ".join(w for w in (
            f"unknown {', '.join(map(repr, unknown))}" if unknown else "",
            f"repeated {', '.join(map(repr, repeated))}" if repeated else "",
            f"missing {', '.join(map(repr, missing))}" if missing else "",
            "no name given" if not names else "") if w)
        raise DescriptionError(f"{what}: joint names do not match ({why}); given: "
                               f"{', '.join(names) or '(none)'}; available: "
                               f"{', '.join(available) or '(none)'}")
    return [list(available).index(n) for n in names]


def as_arrays(constraints: Constraints) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``A`` dense (m, k) and ``b`` (m,) as fresh float64 arrays.

    Examples:
        >>> from viability.sets import ConvexPolygon
        >>> A, b = as_arrays(ConvexPolygon.from_vertices([[0, 0], [1, 0], [0, 1]]))
        >>> A.shape, b.shape
        ((3, 2), (3,))
    """
    A = constraints.A
    A = A.toarray() if sp.issparse(A) else A
    A_ = np.array(A, dtype=float)
    b_ = np.array(constraints.b, dtype=float).reshape(-1)
    if A_.ndim != 2 or A_.shape[0] != b_.shape[0]:
        raise SetError(f"A must have shape (m, k) and b shape (m,), got A {A_.shape} and b "
                       f"{b_.shape}")
    return A_, b_


@dataclass(frozen=True, eq=False)
class ExportedConstraints:
    """Constraints read back from JSON or NPZ (or converted from any ``to_dict()``).

    Attributes:
        A: Dense matrix, shape (m, k).
        b: Offsets, shape (m,).
        names: Joint names, shape (n,) as a tuple.
        rows: ``rows[i]`` is the slice of rows of joint ``i``.
        joints: Per-joint JSON entries (schema: :mod:`viability.io.export`).
        meta: Every other top-level key (``schema``, ``sides``, ``period``, ...).
    """

    A: NDArray[np.float64]
    b: NDArray[np.float64]
    names: tuple[str, ...]
    rows: tuple[slice, ...]
    joints: tuple[dict[str, Any], ...] = ()
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("A", "b"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ExportedConstraints:
        """Build from a ``to_dict()`` / JSON document (schema: :mod:`viability.io.export`)."""
        if not isinstance(data, dict) or "A" not in data or "b" not in data:
            raise DescriptionError("constraints document must be an object with 'A' and 'b'")
        joints = tuple(dict(j) for j in data.get("joints", ()))
        cols = 2 * len(data.get("names") or joints)
        A = np.array(data["A"], dtype=float).reshape(len(data["b"]), -1 if data["b"] else cols)
        b = np.array(data["b"], dtype=float)
        names = tuple(data.get("names") or (j.get("name", f"joint{i + 1}")
                                            for i, j in enumerate(joints)))
        if "rows" in data:
            rows = tuple(slice(int(s), int(e)) for s, e in data["rows"])
        elif joints:
            ends = np.cumsum([len(j["b"]) for j in joints])
            rows = tuple(slice(int(e - len(j["b"])), int(e)) for e, j in zip(ends, joints,
                                                                              strict=True))
        else:
            rows = (slice(0, len(b)),)
        meta = {k: v for k, v in data.items() if k not in ("A", "b", "joints", "names", "rows")}
        return cls(A=A, b=b, names=names, rows=rows, joints=joints, meta=meta)

    @property
    def n(self) -> int:
        """Number of joints (blocks of rows)."""
        return len(self.rows)

    @property
    def certified(self) -> bool | None:
        """Whether the file says every joint was certified (None if it does not say)."""
        val = self.meta.get("certified")
        return None if val is None else bool(val)

    def joint_rows(self, i: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joint ``i``'s rows on its own ``(q_i, q̇_i)``: A_i (m_i, 2), b_i (m_i,)."""
        r, n = self.rows[i], self.A.shape[1] // 2
        return self.A[r][:, [i, n + i]], self.b[r]

    def margin(self, x: ArrayLike) -> NDArray[np.float64]:
        """``max(A x - b)`` per state; ``x`` shape (..., k), result (...,)."""
        return halfplane_margin(self.A, self.b, x)

    def select(self, names: Sequence[str]) -> ExportedConstraints:
        """The rows of the joints ``names`` only, on ``x = (q_names, q̇_names)``, in that order.

        Raises:
            DescriptionError: A name is unknown or repeated (the message lists both sides).
        """
        idx = check_names(names, self.names, "select")
        n = self.A.shape[1] // 2
        cols = idx + [n + i for i in idx]
        rows = [np.arange(self.rows[i].start, self.rows[i].stop) for i in idx]
        order = np.concatenate(rows) if rows else np.zeros(0, dtype=int)
        ends = np.cumsum([len(r) for r in rows])
        meta = {**self.meta, "n": len(idx)}
        return ExportedConstraints(
            A=self.A[np.ix_(order, np.asarray(cols, dtype=int))], b=self.b[order],
            names=tuple(self.names[i] for i in idx),
            rows=tuple(slice(int(e - len(r)), int(e)) for e, r in zip(ends, rows, strict=True)),
            joints=tuple(self.joints[i] for i in idx) if self.joints else (), meta=meta)

    def reorder(self, names: Sequence[str]) -> ExportedConstraints:
        """The same rows with the joints in the order ``names`` (a permutation of ``names``)."""
        check_names(names, self.names, "reorder", complete=True)
        return self.select(names)

    def contains(self, x: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
        """Whether each state (shape (..., k)) satisfies every row."""
        return self.margin(x) <= tol

    def to_dict(self) -> dict[str, Any]:
        """The JSON document this was read from (key order may differ)."""
        out: dict[str, Any] = dict(self.meta)
        out.update(A=self.A.tolist(), b=self.b.tolist(), names=list(self.names),
                   rows=[[r.start, r.stop] for r in self.rows], joints=[dict(j)
                                                                     for j in self.joints])
        return out
