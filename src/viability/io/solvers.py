"""Hand-offs of ``A x <= b`` to qpsolvers, cvxpy and CasADi (each imported only when used)."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from viability.errors import SetError
from viability.io.exported import Constraints, as_arrays

__all__ = ["to_casadi", "to_cvxpy", "to_qpsolvers"]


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
