r"""Each row of a condensed QP as a few numbers: a combination of the predicted states at a stage.

A condensed MPC's rows bound predicted states: row ``r`` of joint ``i`` reads ``g_r z`` with

.. math::

    g_r = \sum_b c_{r,b}\, B_b[s_r] + c_{r,\mathrm{next}}\, e_{s_r + 1},

``B_b`` the horizon's maps (position, velocity, and acceleration for the jerk MPC; shared by
every joint), ``s_r`` the row's stage and ``e_{s+1}`` the next input (the acceleration MPC's
mid-period rows). :func:`stage_rows` finds ``s_r`` and the coefficients of every row from the
rows themselves (least squares on each stage's few columns, the best stage kept) and says
whether they reproduce every row of a joint. A compiled plan check
(:func:`viability.mpc.kernel.solve_joints`) then evaluates ``G z`` from the maps' responses
``B_b z`` (computed once per plan) in a few operations per row, and reads a few numbers per
row instead of its ``N`` entries: the whole of ``G`` is 38 KB per joint in the paper's MPC
(239 rows, ``N = 20``), these numbers 9.5 KB.

The values differ from ``G z`` in rounding only (each row's reconstruction error is at most
:data:`FIT_TOL` times its 1-norm, and its terms cancel by at most :data:`CANCEL_MAX`, both
checked); a joint whose rows do not all fit keeps the dense product. Pure numpy: no solver.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["CANCEL_MAX", "FIT_TOL", "StageRows", "stage_rows"]

#: A row fits when its reconstruction differs from it by at most this times its 1-norm,
#: entry by entry summed (so ``|Δ(g z)| ≤ FIT_TOL ‖g‖₁ max |z|``: far below a plan check's
#: tolerance of ``1e-9`` for every plan within its bounds).
FIT_TOL = 1e-13
#: ... and when its terms do not cancel by more than this: ``Σ_b |c_b| ‖B_b[s]‖₁ + |c_next|``
#: at most this times ``‖g‖₁`` (so that the evaluation's own round-off, which grows with the
#: terms, stays that small too; every row the builders make has a factor of 1).
CANCEL_MAX = 1e3


class StageRows(NamedTuple):
    """The rows of every joint as stage combinations (:func:`stage_rows`).

    Attributes:
        stage: Per joint and row its stage ``s``, shape (n, m) (0 for padding rows).
        coef: Per joint and row ``[c_1 .. c_nb, c_next]`` (``c_next = 0`` at the last stage),
            shape (n, m, nb + 1); zero for padding rows.
        ok: Whether every real row of the joint fits, shape (n,).
        error: The largest relative reconstruction error of each joint's real rows, shape (n,).
    """

    stage: NDArray[np.intp]
    coef: NDArray[np.float64]
    ok: NDArray[np.bool_]
    error: NDArray[np.float64]


def stage_rows(G: NDArray[np.float64], rows: NDArray[np.intp], basis: NDArray[np.float64],
               tol: float = FIT_TOL) -> StageRows:
    """Fit every real row of ``G`` as a combination of the maps ``basis`` at one stage.

    Args:
        G: The rows, (n, m, N) (joint ``i``'s real rows are its first ``rows[i]``).
        rows: Real rows per joint, (n,).
        basis: The maps ``B_b``, (nb, N, N), lower triangular (each stage depends on the
            inputs up to itself), scaled to entries of order one.
        tol: :data:`FIT_TOL`.

    Returns:
        The :class:`StageRows`; no joint fits where ``basis`` is not lower triangular.

    Examples:
        >>> from viability.mpc.build import horizon_maps
        >>> Gq, Gv, _ = horizon_maps(1.0, 3)
        >>> G = np.array([[Gv[2], Gq[1] + 0.5 * Gv[1] + [0, 0, 0.125]]])  # q̇_3, a mid-period q
        >>> fit = stage_rows(G, np.array([2]), np.stack([Gq, Gv]))
        >>> fit.stage.tolist(), np.round(fit.coef, 12).tolist(), fit.ok.tolist()
        ([[2, 1]], [[[0.0, 1.0, 0.0], [1.0, 0.5, 0.125]]], [True])
    """
    n, m, N = G.shape
    nb = basis.shape[0]
    stage, coef = np.zeros((n, m), np.intp), np.zeros((n, m, nb + 1))
    if not all(np.array_equal(np.tril(b), b) for b in basis):
        return StageRows(stage, coef, np.zeros(n, np.bool_), np.full(n, np.inf))
    best = np.full((n, m), np.inf)
    norm = np.maximum(np.abs(G).sum(axis=2), np.finfo(float).tiny)
    for s in range(N):
        cols = np.zeros((N, nb + 1))
        cols[:, :nb] = basis[:, s, :].T
        if s + 1 < N:
            cols[s + 1, nb] = 1.0
        c = G @ np.linalg.pinv(cols).T                           # (n, m, nb + 1)
        err = np.abs(c @ cols.T - G).sum(axis=2) / norm          # (n, m)
        terms = np.abs(c) @ np.abs(cols).sum(axis=0)             # Σ |c_k| ‖column k‖₁
        err = np.where(terms <= CANCEL_MAX * norm, err, np.inf)  # cancelling: no fit
        better = err < best
        best[better] = err[better]
        stage[better] = s
        coef[better] = c[better]
    real = np.arange(m)[None, :] < np.asarray(rows)[:, None]
    stage[~real], coef[~real] = 0, 0.0
    worst = np.where(real, best, 0.0).max(axis=1, initial=0.0)
    return StageRows(stage, coef, worst <= tol, worst)
