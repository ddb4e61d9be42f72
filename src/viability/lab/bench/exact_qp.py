"""An independent exact solve of one joint's condensed QP, by Clarabel (interior point).

The reference the MPC's answers are checked against (``tests/test_mpc_exact.py``): the same
QP as the controller's (:class:`~viability.mpc.build.CondensedQP` and the step's
:class:`~viability.mpc.build.QPVectors`) handed to Clarabel's own API at tolerances of
:data:`TIGHT` (no cvxpy in between), its rows with a finite bound as ``G z ≤ u`` and
``-G z ≤ -l``, the simple bounds as identity rows, the cost scaled to entries of at most one
(the linear cost reaches 1e9 for a far reference; scaling changes no minimiser).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.mpc.build import FREE, CondensedQP, QPVectors

__all__ = ["TIGHT", "binding_joints", "clarabel_plan"]

#: Clarabel settings of the reference solve.
TIGHT: dict[str, Any] = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10,
                         "tol_ktratio": 1e-10, "max_iter": 200, "verbose": False}


def clarabel_plan(qp: CondensedQP, vec: QPVectors, joint: int,
                  settings: dict[str, Any] | None = None) -> tuple[NDArray[np.float64], str]:
    """Joint ``joint``'s optimal plan ``z`` (scaled inputs, shape (N,)) and Clarabel's status.

    Examples:
        >>> from viability.mpc import JointSpaceMPC, MPCConfig
        >>> from viability.paper import ur10_limits
        >>> mpc = JointSpaceMPC(ur10_limits(), MPCConfig())
        >>> x, ref = np.zeros(12), np.full((20, 6), 5.0)
        >>> vec = mpc.qp.vectors(x, ref, mpc.bounds.acceleration_box(x))
        >>> z, status = clarabel_plan(mpc.qp, vec, 0)
        >>> status, bool(abs(z[0] * mpc.qp.a_scale[0] - mpc.step(x, ref).u[0]) < 1e-6)
        ('Solved', True)
    """
    import clarabel
    import scipy.sparse as sp

    i, N = joint, qp.horizon
    r = int(qp.rows[i])
    G = np.vstack([np.eye(N), qp.G[i, :r]])
    up = np.concatenate([vec.ub[i], vec.ru[i, :r]])
    lo = np.concatenate([vec.lb[i], vec.rl[i, :r]])
    fu, fl = up < FREE / 10, lo > -FREE / 10
    A = sp.csc_matrix(np.vstack([G[fu], -G[fl]]))
    b = np.concatenate([up[fu], -lo[fl]])
    s = clarabel.DefaultSettings()
    for key, val in {**TIGHT, **(settings or {})}.items():
        setattr(s, key, val)
    f = np.asarray(vec.f[i], float)
    c = 1.0 / max(float(np.abs(qp.H[i]).max()), float(np.abs(f).max()), 1.0)  # same minimiser
    P = sp.csc_matrix(np.triu(qp.H[i] * c))
    solver = clarabel.DefaultSolver(P, f * c, A, b, [clarabel.NonnegativeConeT(b.size)], s)
    sol = solver.solve()
    return np.asarray(sol.x, dtype=float), str(sol.status)


def binding_joints(qp: CondensedQP, vec: QPVectors, x0: NDArray[np.float64],
                   q_ref: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Joints whose unconstrained minimiser breaks a bound or row (some constraint binds)."""
    return np.asarray(qp.violation(qp.unconstrained(x0, q_ref), vec) > 0)
