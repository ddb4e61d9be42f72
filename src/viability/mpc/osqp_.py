"""The OSQP backend: one ADMM workspace per joint, warm-started from the shifted plan.

OSQP (B. Stellato et al., "OSQP: an operator splitting solver for quadratic programs",
Math. Prog. Comp. 2020) on the same condensed per-joint QPs as the default backend, for
comparison and for users who already trust it. :class:`OSQPBackend` hands ``P = H`` and
``A = [I; G]`` (the simple bounds as identity rows) to OSQP once per joint (which factorises
its KKT matrix there); each step updates ``q``, ``l``, ``u`` and warm-starts from the
previous solution shifted one stage, primal and dual (each constraint's multiplier that of
the same constraint one stage later, :attr:`~viability.mpc.qp.BatchQP.shift`). Written
against the ``osqp`` 1.x Python API (``polishing``, ``warm_starting``,
``solve(raise_error=False)``, ``info.status``).

OSQP 1.x prints "Polishing not needed - no active set detected at optimal point" from C on
every solve whose optimum has no active constraint, whatever ``verbose`` says (reported upstream as
osqp/osqp#785); the adapter silences the process's standard output around its solve calls for
that reason (a file-descriptor swap, a few µs).

Defaults: ``eps_abs = eps_rel = 1e-9`` and polishing on, because the controller checks every
plan at a relative 1e-9 (a looser OSQP answer is rejected by that check); ``max_iter``
:data:`MAX_ITER` (so that a step is bounded). On these condensed, dense QPs ADMM needs
thousands of iterations under stress (median 294 ms a step at 1e-9, ``viability bench``):
this backend is for comparison and for users who already trust OSQP, not for real time; the
default backend is DAQP. Statuses: ``"solved"`` and ``"solved inaccurate"`` are ``"solved"``
(the controller's plan check, not OSQP's own verdict, then decides whether the plan is
accurate enough); ``"primal infeasible"`` (and its inaccurate variant) ``"infeasible"``;
``"maximum iterations reached"`` ``"iteration_limit"``; everything else ``"failed"``.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from viability._numeric import FREE
from viability.errors import SolverError
from viability.mpc.backend import BatchSolution
from viability.mpc.kkt import face_optimum
from viability.mpc.qp import BatchQP, QPVectors

__all__ = ["BACKEND", "MAX_ITER", "POLISH_CUTS", "POLISH_GAPS", "OSQPBackend"]

#: Iteration cap of each joint's solve. ADMM converges linearly, and on QPs with many nearly
#: parallel rows and the optimum at a vertex (joints at their limits) it needs 4,000 to more
#: than 20,000 iterations to reach 1e-9: in random closed loops (26,000 joint solves) a cap of
#: 4,000 ended 19 % of them, 20,000 with the dual warm start 11.6 % (``docs/mpc.md``).
MAX_ITER = 20_000
#: Where OSQP's own polishing did not succeed (an iteration cap, an inaccurate answer), exact
#: solves on guessed active sets are tried in turn (:func:`~viability.mpc.kkt.face_optimum`,
#: which certifies or refuses): the constraints whose multiplier exceeds each of these fractions
#: of the largest, ...
POLISH_CUTS: tuple[float, ...] = (1e-6, 1e-9, 1e-3)
#: ... then those with a multiplier whose bound OSQP's plan meets within each of these
#: fractions of the plan's scale.
POLISH_GAPS: tuple[float, ...] = (1e-7, 1e-5)

_STATUS = {"solved": "solved", "solved inaccurate": "solved", "primal infeasible": "infeasible",
           "primal infeasible inaccurate": "infeasible",
           "maximum iterations reached": "iteration_limit"}


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Send file descriptor 1 to ``/dev/null`` for the duration (C-level prints included)."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        fd = 1
    sys.stdout.flush()
    saved = os.dup(fd)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)
        os.close(null)


class OSQPBackend:
    """OSQP on the condensed per-joint QPs (module docstring).

    Args:
        qp: The QPs.
        settings: Any OSQP setting (``eps_abs``, ``max_iter``, ``rho``, ...).

    Raises:
        SolverError: ``osqp`` missing, or a QP rejected at setup.
    """

    name = "osqp"

    def __init__(self, qp: BatchQP, settings: Mapping[str, Any]) -> None:
        try:
            import osqp
        except ImportError as e:  # pragma: no cover - osqp is a declared extra
            raise SolverError("the osqp backend needs osqp: pip install 'viability[mpc]'") from e
        opts: dict[str, Any] = dict(verbose=False, eps_abs=1e-9, eps_rel=1e-9, polishing=True,
                                    warm_starting=True, max_iter=MAX_ITER)
        opts.update(settings)
        self.qp = qp
        N = qp.horizon
        self._solvers = []
        self._rows = [int(r) for r in qp.rows]
        for i, r in enumerate(self._rows):
            P = sp.triu(sp.csc_matrix(qp.H[i]), format="csc")
            A = sp.vstack([sp.identity(N, format="csc"), sp.csc_matrix(qp.G[i, :r])],
                          format="csc")
            s = osqp.OSQP()
            try:
                s.setup(P, np.zeros(N), A, np.full(N + r, -FREE), np.full(N + r, FREE), **opts)
            except (ValueError, TypeError) as e:
                raise SolverError(f"OSQP rejected the QP of joint {i}: {e}") from e
            self._solvers.append(s)
        self._prev: list[NDArray[np.float64] | None] = [None] * qp.n
        self._prev_y: list[NDArray[np.float64] | None] = [None] * qp.n
        self._A = [np.vstack([np.eye(N), qp.G[i, :r]]) for i, r in enumerate(self._rows)]
        #: Steps on which each joint's answer is our exact optimum on OSQP's active set.
        self.polished = np.zeros(qp.n, dtype=int)

    def reset(self, joints: NDArray[np.intp] | None = None) -> None:
        """Forget the warm starts of ``joints`` (default: all)."""
        for i in range(self.qp.n) if joints is None else joints.tolist():
            self._prev[i] = None
            self._prev_y[i] = None

    def solve(self, joints: NDArray[np.intp], vec: QPVectors) -> BatchSolution:
        """Solve the QPs of ``joints`` (module docstring)."""
        N = self.qp.horizon
        z = np.full((len(joints), N), np.nan)
        status: list[str] = []
        iters = np.zeros(len(joints), dtype=int)
        active = np.ones(len(joints), dtype=bool)
        t_solve = 0.0
        for k, i in enumerate(joints.tolist()):
            r = self._rows[i]
            s = self._solvers[i]
            s.update(q=vec.f[i], l=np.concatenate([vec.lb[i], vec.rl[i, :r]]),
                     u=np.concatenate([vec.ub[i], vec.ru[i, :r]]))
            prev, prev_y = self._prev[i], self._prev_y[i]
            if prev is not None and prev_y is not None:  # both shifted one stage
                s.warm_start(x=np.concatenate([prev[1:], prev[-1:]]),
                             y=prev_y[self.qp.shift[i, :N + r]])
            with _quiet_stdout():
                res = s.solve(raise_error=False)
            t_solve += float(res.info.solve_time + res.info.update_time
                             + res.info.polish_time)
            st = _STATUS.get(str(res.info.status), "failed")
            iters[k] = int(res.info.iter)
            x = np.asarray(res.x, dtype=float)
            y = np.asarray(res.y, dtype=float)
            if getattr(res.info, "status_polish", 0) != 1 and y.shape == (N + r,) \
                    and np.isfinite(y).all():
                exact = self._polished(i, vec, r, x, y)
                if exact is not None:
                    x, st = exact, "solved"
                    self.polished[i] += 1
            status.append(st)
            if x.shape == (N,) and np.all(np.isfinite(x)):
                z[k] = x
            keep = st == "solved" and np.isfinite(z[k]).all() and y.shape == (N + r,) \
                and np.isfinite(y).all()
            self._prev[i] = z[k].copy() if keep else None
            self._prev_y[i] = y.copy() if keep else None
            if st == "solved" and y.shape == (N + r,):
                active[k] = bool(np.any(np.abs(y) > 1e-12 * (1.0 + np.abs(y).max())))
        return BatchSolution(z=z, status=tuple(status), iterations=iters, solve_time_s=t_solve,
                             active=active)

    def _polished(self, i: int, vec: QPVectors, r: int, x: NDArray[np.float64],
                  y: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """The exact optimum on the active set OSQP's multipliers ``y`` point to, or None.

        Args:
            i: The joint.
            vec: This step's vectors.
            r: Rows of joint ``i``.
            x: OSQP's plan, shape (N,).
            y: OSQP's multipliers, shape (N + r,) (the simple bounds first).

        Returns:
            The optimum certified by :func:`~viability.mpc.kkt.face_optimum` on the first
            guess it certifies (:data:`POLISH_CUTS`, then :data:`POLISH_GAPS`), or None.
        """
        lower = np.concatenate([vec.lb[i], vec.rl[i, :r]])
        upper = np.concatenate([vec.ub[i], vec.ru[i, :r]])
        big = float(np.abs(y).max())
        guesses = [np.abs(y) > cut * big for cut in POLISH_CUTS]
        if x.shape == (self.qp.horizon,) and np.isfinite(x).all():
            Ax = self._A[i] @ x
            gap = np.abs(np.where(y > 0, upper - Ax, Ax - lower)) / (1.0 + np.abs(Ax).max())
            guesses += [(y != 0) & (gap <= tol) for tol in POLISH_GAPS]
        for active in guesses:
            z = face_optimum(self._A[i], self.qp.H[i], vec.f[i], lower, upper,
                             np.where(active, y, 0.0))
            if z is not None:
                return z
        return None


BACKEND = OSQPBackend
