"""Far targets: solve with the linear term scaled down, then prove the answer optimal as posed.

When the reference is far beyond anything the joint can reach within the horizon (a target
10⁸ rad away on a joint that moves 0.06 rad in ``N`` periods), the QP's unconstrained
minimiser ``z* = −H⁻¹ f`` lies 10¹⁰–10¹⁴ times the input box away from the feasible set. The
cost is then a linear program with a quadratic term at 10⁻¹² of its size, and DAQP's dual
active-set iterations, which start from ``z*``, end at the iteration cap, report the problem
infeasible, or stop with an undocumented exit flag (measured in random closed loops: every
step of such a joint fell back). More iterations, a cold start or a rescaled input do not
help.

The remedy is exact, not an approximation. The optimum of such a QP is a vertex of the
feasible polytope: ``N`` independent active constraints determine it whatever ``f`` is. So the
QP is solved with ``f`` scaled by ``s < 1`` (the minimiser then ``ρ_s`` box sizes away, where
DAQP converges in 12–30 iterations), and its active set is kept only as a guess: the optimum
of the *original* QP on that face is computed exactly and accepted only if it is feasible and
its multipliers for the original ``f`` have the sign of their bounds
(:func:`~viability.mpc.kkt.face_optimum`: the KKT conditions of the QP as posed, sufficient
for a convex QP). Then it is the unique optimum of the QP as posed. A scale that gives no such
certificate is not used; where none does, the ordinary solve runs and its status stands.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["FAR_RATIO", "LADDER", "FarTest", "far_ratio", "far_test"]

#: Solve with the linear term scaled down where the unconstrained minimiser is more than this
#: many input boxes away: far beyond what any reachable target gives.
FAR_RATIO = 1e6
#: How far (in input boxes) the scaled minimiser is put, tried in this order: each try is
#: certified or discarded (:func:`~viability.mpc.kkt.face_optimum`). 1e4 served most
#: far-target steps measured; some needed 1e2 (a quadratic term still at 10⁻⁴ of the cost
#: changed DAQP's path), others 1e6 (at 1e2 the face was not yet the optimum's); 1e3 and 1e5
#: last.
LADDER: tuple[float, ...] = (1e4, 1e2, 1e6, 1e3, 1e5)


def far_ratio(hinv: NDArray[np.float64], f: NDArray[np.float64],
              box: NDArray[np.float64]) -> NDArray[np.float64]:
    """How many input boxes away each joint's unconstrained minimiser lies.

    Args:
        hinv: Inverse cost Hessians, shape (k, N, N).
        f: Linear cost terms, shape (k, N).
        box: Largest magnitude of each joint's input bounds in ``z``, shape (k,), > 0.

    Returns:
        ``‖H⁻¹ f‖∞ / box`` per joint, shape (k,).
    """
    z = np.einsum("kab,kb->ka", hinv, f)
    return np.asarray(np.abs(z).max(axis=1) / box, dtype=float)


class FarTest(NamedTuple):
    """What the far-target test needs of a batch of QPs, computed once (:func:`far_test`).

    Attributes:
        hinv: Inverse cost Hessians, shape (n, N, N).
        box: Largest magnitude of each joint's input bounds in ``z``, shape (n,).
        hinv_norm: ``‖H⁻¹‖∞ / box`` per joint, shape (n,): ``hinv_norm · ‖f‖∞`` bounds
            :func:`far_ratio` from above (the cheap test; the exact ratio only where it says
            the minimiser may be far).
    """

    hinv: NDArray[np.float64]
    box: NDArray[np.float64]
    hinv_norm: NDArray[np.float64]


def far_test(H: NDArray[np.float64], z_lo: NDArray[np.float64],
             z_hi: NDArray[np.float64]) -> FarTest:
    """The :class:`FarTest` of QPs with Hessians ``H`` (n, N, N) and input bounds (n,) in ``z``.

    Both the DAQP backend and the compiled steps take their far test from here, so that a
    joint is far on one path exactly where it is far on the other.
    """
    hinv = np.linalg.inv(np.asarray(H, dtype=float))
    box = np.maximum(np.abs(z_lo), np.abs(z_hi)).astype(float)
    return FarTest(hinv, box, np.abs(hinv).sum(axis=2).max(axis=1) / box)
