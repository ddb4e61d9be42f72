"""The exact optimum on a guessed active set, or nothing: a certificate for any backend's answer.

A convex QP ``min ½ zᵀ H z + fᵀ z`` s.t. ``l ≤ A z ≤ u`` is solved by ``z`` iff ``z`` is
feasible and ``H z + f + Aₐᵀ μ = 0`` for some multipliers ``μ`` on the active constraints with
the sign of their bound (positive at an upper, negative at a lower one): the KKT conditions,
which are sufficient for a convex QP. Given a guess of the active set and its sides (a
solver's multipliers, accurate or not), :func:`face_optimum` computes the minimiser on that
face exactly — null-space method: the face's point nearest the origin from the active rows
alone, plus the minimiser along the face's null space, so a vertex (active rows of rank ``N``)
does not depend on ``f`` at all and a linear term of 10¹² does not cost its digits — and
returns it only if it is feasible and some multipliers of the right signs exist (non-negative
least squares, so a degenerate vertex with more active rows than ``N`` passes). A wrong guess
gives ``None``, never a wrong answer.

Used where a solver's own answer is not good enough: DAQP's on a far reference
(:mod:`viability.mpc.rescale`), OSQP's when ADMM stopped at its iteration cap short of the
accuracy the controller's plan check asks for (:mod:`viability.mpc.osqp_`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import nnls

__all__ = ["FEAS_TOL", "face_optimum"]

#: Relative feasibility tolerance, ten times tighter than the controller's plan check (1e-9 of
#: the plan's scale ``1 + max |A z|``), so that an answer accepted here passes that check.
FEAS_TOL = 1e-10
#: Relative tolerance of stationarity with multipliers of the right signs.
_STATIONARY_TOL = 1e-9


def face_optimum(A: NDArray[np.float64], H: NDArray[np.float64], f: NDArray[np.float64],
                 lower: NDArray[np.float64], upper: NDArray[np.float64],
                 lam: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """The QP's optimum if the constraints where ``lam ≠ 0`` are its active set, else None.

    Args:
        A: Constraint matrix, shape (m, N) (DAQP's and OSQP's ``[I; G]``).
        H: Cost Hessian, shape (N, N), positive definite.
        f: Linear cost term, shape (N,).
        lower: Lower bounds, shape (m,).
        upper: Upper bounds, shape (m,).
        lam: Guessed multipliers, shape (m,): non-zero on the guessed active set, positive
            where the upper bound is active, negative where the lower one is.

    Returns:
        The exact minimiser on that face, shape (N,), when it is feasible (to :data:`FEAS_TOL`
        relative) and its multipliers have the sign of their bounds: then it is the QP's
        unique optimum. None otherwise.
    """
    N = H.shape[0]
    act = np.flatnonzero(lam)
    Aa = A[act]
    b = np.where(lam[act] > 0, upper[act], lower[act])
    if act.size:
        U, s, Vt = np.linalg.svd(Aa, full_matrices=True)
        rank = int(np.count_nonzero(s > s[0] * max(Aa.shape) * np.finfo(float).eps))
        z = Vt[:rank].T @ ((U[:, :rank].T @ b) / s[:rank])
        Z = Vt[rank:].T
    else:
        rank, z, Z = 0, np.zeros(N), np.eye(N)
    if rank < N:  # the minimiser along the face
        try:
            w = np.linalg.solve(Z.T @ H @ Z, -(Z.T @ (H @ z + f)))
        except np.linalg.LinAlgError:
            return None
        z = z + Z @ w
    if not np.isfinite(z).all():
        return None
    Az = A @ z
    scale = 1.0 + float(np.abs(Az).max())
    if (Az > upper + FEAS_TOL * scale).any() or (Az < lower - FEAS_TOL * scale).any():
        return None
    if act.size and float(np.abs(Aa @ z - b).max()) > FEAS_TOL * scale:
        return None  # dependent active rows with inconsistent bounds
    g = H @ z + f
    gscale = float(np.abs(g).max())
    if not act.size:
        ok = gscale <= _STATIONARY_TOL * (1.0 + float(np.abs(f).max()))
        return np.asarray(z, dtype=float) if ok else None
    # Multipliers with the sign of their bounds, ν ≥ 0 on the signed rows: non-negative least
    # squares, so that a degenerate vertex (more active rows than N, multipliers not unique)
    # is accepted whenever some valid multipliers exist.
    side = np.where(lam[act] > 0, 1.0, -1.0)
    M = Aa.T * side
    nu, _ = nnls(M / gscale, -g / gscale) if gscale > 0 else (np.zeros(act.size), 0.0)
    if float(np.abs(M @ nu + g).max()) > _STATIONARY_TOL * max(gscale, 1.0):
        return None
    return np.asarray(z, dtype=float)
