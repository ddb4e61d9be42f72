"""Constraints out: numpy, JSON and NPZ files that load back, and solver hand-offs.

Every function takes any *constraints* object with ``A`` (dense or :mod:`scipy.sparse`, shape
(m, k)) and ``b`` (shape (m,)): a :class:`~viability.io.RobotConstraints`, a
:class:`~viability.sets.StackedConstraints`, a single :class:`~viability.sets.ConvexPolygon`
(``k = 2``) or an :class:`ExportedConstraints` read back from a file. The constraint is always
``A x <= b``; for a robot ``x = (q_1…q_n, q̇_1…q̇_n)`` [rad, rad/s].

**JSON schema** (``viability.robot_constraints/1``, written by :func:`save_json`): the object's
``to_dict()``. Keys always present: ``A`` (list of m rows of k numbers), ``b`` (m numbers).
For a robot also: ``schema``, ``state_order`` (``"q_1..q_n, qd_1..qd_n"``), ``n``, ``names``,
``sides``, ``period`` (s, or null for continuous time), ``certified`` (all joints),
``rows`` (n ``[start, stop)`` pairs into A), ``skipped`` (URDF joint -> reason), and
``joints``: in stacked order, objects with ``name``, ``type`` (revolute / prismatic /
continuous), ``limits`` (``q_min``…``a_max``, null where the joint has none, and ``effort``
[N m] or null), ``A`` (the
joint's own rows on its ``(q, q̇)``, m_i × 2), ``b``, ``set`` (``polygon`` or
``velocity_band``), ``vertices``, ``area``, ``area_ratio``, ``quarter_area_ratio``,
``certified``, ``certificate`` (``viable``, ``worst_margin`` [rad/s²], ``vertices_checked``,
``witness``, ``mode``, ``period``, ``margins``…) and ``sources`` (quantity -> file,
``default``, ``default PATTERN`` or ``torque``). With accelerations from torque limits, also
``torque`` (``a_max``, ``effort``, ``b_bar``, ``M_bar_diag``, ``samples``, ``margin``,
``convergence``, ``check_ratio``, ``guarantee``). ``skipped`` holds every joint without rows
and why (fixed, mimic, passive, no range, ``velocity="0"``, excluded…); a robot whose movable
joints are all skipped has ``n`` = 0 and no row. Non-finite numbers are written as null.
:meth:`ExportedConstraints.select` / :meth:`~ExportedConstraints.reorder` pick joints by
name, as :class:`~viability.io.RobotConstraints` does; :mod:`viability.io.pinocchio` maps
either onto a pinocchio model's ``q`` / ``v``.

**NPZ schema** (:func:`save_npz`, loads with ``allow_pickle=False``): ``A`` float64 (m, k)
dense, ``b`` float64 (m,), ``names`` str (n,), ``rows`` int64 (n, 2), ``types`` str (n,),
``limits`` float64 (n, 6) in ``q_min, q_max, v_min, v_max, a_min, a_max`` order (NaN where
the joint has none), ``certified`` bool (n,), ``period`` float64 () (NaN: continuous time),
``sides`` int64 () (-1: unknown), ``schema`` and ``state_order`` str (), and ``metadata``
str (): the JSON document without ``A`` and ``b``, from which :func:`load_npz` restores
everything else exactly.

Examples:
    >>> from viability.limits import RobotLimits
    >>> from viability.sets import robot_polygons, stack
    >>> c = stack(robot_polygons(RobotLimits.symmetric(3.0, [2.0, 3.0], 3.0), sides=2))
    >>> back = ExportedConstraints.from_dict(c.to_dict())
    >>> back.A.shape, back.names, back.joint_rows(1)[0].shape
    ((12, 4), ('joint1', 'joint2'), (6, 2))
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from viability.errors import DescriptionError, SetError
from viability.limits import FIELDS
from viability.sets.robot import halfplane_margin

__all__ = [
    "SCHEMA",
    "Constraints",
    "ExportedConstraints",
    "as_arrays",
    "load_json",
    "load_npz",
    "save_json",
    "save_npz",
    "to_casadi",
    "to_cvxpy",
    "to_qpsolvers",
]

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


def _finite(obj: Any) -> Any:
    """Replace non-finite floats by None, recursively (JSON has no inf/nan)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    if isinstance(obj, np.generic):
        return _finite(obj.item())
    return obj


@dataclass(frozen=True, eq=False)
class ExportedConstraints:
    """Constraints read back from JSON or NPZ (or converted from any ``to_dict()``).

    Attributes:
        A: Dense matrix, shape (m, k).
        b: Offsets, shape (m,).
        names: Joint names, shape (n,) as a tuple.
        rows: ``rows[i]`` is the slice of rows of joint ``i``.
        joints: Per-joint JSON entries (see the module docstring).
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
        """Build from a ``to_dict()`` / JSON document (see the module docstring)."""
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


def _document(constraints: Constraints) -> dict[str, Any]:
    to_dict = getattr(constraints, "to_dict", None)
    if to_dict is not None:
        doc = dict(to_dict())
    else:
        doc = {}
    A, b = as_arrays(constraints)
    doc.update(A=A.tolist(), b=b.tolist())
    if "names" not in doc and doc.get("joints"):
        doc["names"] = [j.get("name", f"joint{i + 1}") for i, j in enumerate(doc["joints"])]
    doc.setdefault("schema", SCHEMA)
    return dict(_finite(doc))


def save_json(constraints: Constraints, path: str | Path | None = None) -> str:
    """The constraints as a JSON document (module docstring schema); written to ``path``.

    Args:
        constraints: Any constraints object (see the module docstring).
        path: File to write, or None to only return the text.

    Returns:
        The JSON text.
    """
    text = json.dumps(_document(constraints), indent=2, allow_nan=False)
    if path is not None:
        Path(path).write_text(text + "\n", encoding="utf-8")
    return text


def load_json(path: str | Path) -> ExportedConstraints:
    """Read a file written by :func:`save_json` (or ``viability robot --json``)."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError as e:
        raise DescriptionError(f"constraints file not found: {p}") from e
    except (OSError, json.JSONDecodeError) as e:
        raise DescriptionError(f"{p}: cannot read constraints JSON: {e}") from e
    return ExportedConstraints.from_dict(data)


def _joint_arrays(doc: dict[str, Any], n: int) -> dict[str, NDArray[Any]]:
    joints = doc.get("joints") or [{} for _ in range(n)]
    lim = np.full((n, 6), np.nan)
    for i, j in enumerate(joints):
        for c, f in enumerate(FIELDS):
            val = (j.get("limits") or {}).get(f)
            lim[i, c] = np.nan if val is None else float(val)
    return {"types": np.array([str(j.get("type", "")) for j in joints], dtype=str),
            "limits": lim,
            "certified": np.array([bool(j.get("certified", False)) for j in joints])}


def save_npz(constraints: Constraints, path: str | Path) -> None:
    """Write the constraints as an ``.npz`` archive (module docstring schema) at ``path``.

    The file is written exactly at ``path`` (no ``.npz`` suffix is appended).
    """
    doc = _document(constraints)
    back = ExportedConstraints.from_dict(doc)
    meta = {k: v for k, v in doc.items() if k not in ("A", "b")}
    period = doc.get("period")
    arrays: dict[str, Any] = {
        "A": back.A, "b": back.b, "names": np.array(back.names, dtype=str),
        "rows": np.array([[r.start, r.stop] for r in back.rows], dtype=np.int64).reshape(-1, 2),
        **_joint_arrays(doc, back.n),
        "period": np.float64(np.nan if period is None else period),
        "sides": np.int64(doc.get("sides") or -1),
        "schema": np.array(str(doc.get("schema", SCHEMA))),
        "state_order": np.array(str(doc.get("state_order", ""))),
        "metadata": np.array(json.dumps(meta, allow_nan=False)),
    }
    with open(path, "wb") as f:
        np.savez(f, **arrays)


def load_npz(path: str | Path) -> ExportedConstraints:
    """Read a file written by :func:`save_npz` (no pickle is loaded)."""
    p = Path(path)
    if not p.is_file():
        raise DescriptionError(f"constraints file not found: {p}")
    try:
        with np.load(p, allow_pickle=False) as z:
            A, b = np.array(z["A"]), np.array(z["b"])
            meta = json.loads(str(z["metadata"])) if "metadata" in z.files else {}
    except (OSError, ValueError, KeyError) as e:
        raise DescriptionError(f"{p}: cannot read constraints NPZ: {e}") from e
    return ExportedConstraints.from_dict({**meta, "A": A.tolist(), "b": b.tolist()})


def _optional(module: str, helper: str) -> Any:
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ImportError(f"{helper} needs the optional package {module!r}: "
                          f"pip install {module} (or pip install 'viability[qp]')") from e


def to_qpsolvers(constraints: Constraints, M: ArrayLike | None = None,
                 offset: ArrayLike | None = None,
                 sparse: bool = False) -> tuple[Any, NDArray[np.float64]]:
    """``G``, ``h`` for :func:`qpsolvers.solve_qp` (``G z <= h``), optionally through a map.

    With ``x = M z + offset`` (the state as an affine function of the QP's variables ``z``)
    the rows become ``G = A M``, ``h = b - A offset``. For a one-step controller whose
    variables are the accelerations ``u`` (shape (n,)), the next state is
    ``x⁺ = (q + T q̇ + T²/2 u, q̇ + T u)``: ``M = [[T²/2 I], [T I]]``,
    ``offset = (q + T q̇, q̇)``.

    Args:
        constraints: Any constraints object (``A`` (m, k), ``b`` (m,)).
        M: Map, shape (k, p); None for the identity (``z = x``).
        offset: Shape (k,); None for zero.
        sparse: Return ``G`` as :class:`scipy.sparse.csc_matrix` (for sparse solvers).

    Returns:
        ``(G, h)``: G (m, p) ndarray or csc_matrix, h (m,).

    Examples:
        >>> import numpy as np
        >>> from viability.sets import ConvexPolygon
        >>> sq = ConvexPolygon.from_vertices([[0, 0], [1, 0], [1, 1], [0, 1]])
        >>> G, h = to_qpsolvers(sq, M=np.array([[1.0], [1.0]]))  # x = (z, z)
        >>> G.shape, h.shape
        ((4, 1), (4,))
    """
    A, b = as_arrays(constraints)
    k = A.shape[1]
    M_ = np.eye(k) if M is None else np.array(M, dtype=float)
    off = np.zeros(k) if offset is None else np.array(offset, dtype=float).reshape(-1)
    if M_.ndim != 2 or M_.shape[0] != k:
        raise SetError(f"M must have shape ({k}, p), got {M_.shape}")
    if off.shape != (k,):
        raise SetError(f"offset must have shape ({k},), got {off.shape}")
    G = A @ M_
    h = b - A @ off
    return (sp.csc_matrix(G) if sparse else G), h


def _check_length(x: Any, k: int, helper: str) -> None:
    shape = tuple(int(s) for s in getattr(x, "shape", ()))
    if shape not in ((k,), (k, 1)):
        raise SetError(f"{helper}: x must have shape ({k},) or ({k}, 1), got {shape}")


def to_cvxpy(constraints: Constraints, x: Any) -> Any:
    """The constraint ``A @ x <= b`` on a cvxpy expression ``x`` of shape (k,).

    Args:
        constraints: Any constraints object (``A`` (m, k), ``b`` (m,)).
        x: A ``cvxpy.Variable`` or affine expression of shape (k,), e.g. the next state
            ``cp.hstack([q + T*qd + T**2/2*u, qd + T*u])``.

    Returns:
        A ``cvxpy.Constraint`` to put in a ``cvxpy.Problem``'s constraint list.

    Raises:
        ImportError: cvxpy is not installed.
    """
    _optional("cvxpy", "to_cvxpy")
    A, b = as_arrays(constraints)
    _check_length(x, A.shape[1], "to_cvxpy")
    x_ = x if len(x.shape) == 1 else x[:, 0]
    return sp.csr_matrix(A) @ x_ <= b


def to_casadi(constraints: Constraints, x: Any) -> Any:
    """The constraint ``A x <= b`` on a CasADi column ``x`` (SX, MX or DM) of length k.

    Use it with ``casadi.Opti().subject_to(...)``. For ``nlpsol`` / ``qpsol`` take
    ``g = casadi.mtimes(casadi.DM(A), x)`` with ``ubg = b`` instead (``A, b = as_arrays(c)``).

    Args:
        constraints: Any constraints object (``A`` (m, k), ``b`` (m,)).
        x: CasADi expression of shape (k, 1).

    Returns:
        The CasADi constraint expression ``mtimes(A, x) <= b``.

    Raises:
        ImportError: casadi is not installed.
    """
    ca = _optional("casadi", "to_casadi")
    A, b = as_arrays(constraints)
    _check_length(x, A.shape[1], "to_casadi")
    return ca.mtimes(ca.DM(sp.csc_matrix(A)), x) <= ca.DM(b)
