"""The QP backend protocol: what the controller asks of a solver, and nothing more.

A backend is built once from the QPs, a :class:`~viability.mpc.qp.BatchQP` (the second-order
:class:`~viability.mpc.build.CondensedQP` or the jerk MPC's
:class:`~viability.mpc.jerk.JerkQP`; it may factorise, allocate workspaces, keep a hot start
per joint) and then, each step, solves the QPs of the joints it is given with that step's
:class:`~viability.mpc.qp.QPVectors`. It answers with a :class:`BatchSolution`: one plan and
one solver-neutral status per joint. A failed solve is a status, never an exception (an
exception that escapes a backend anyway is turned into the status ``"error"`` by the
controller).

Adding a backend is one file: a module ``viability/mpc/<name>_.py`` that defines ``BACKEND``,
a class with this constructor and these methods (:class:`QPBackend`); then
``MPCConfig(solver="<name>")`` finds it (:func:`load_backend`). Shipped: ``daqp_`` (DAQP,
dual active set, the default) and ``osqp_`` (OSQP, ADMM).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from viability.errors import SolverError
from viability.mpc.qp import BatchQP, QPVectors, _violation

__all__ = ["STATUSES", "BackendFactory", "BatchSolution", "QPBackend", "Screened", "load_backend"]

#: Solver-neutral statuses of one joint's solve.
STATUSES: tuple[str, ...] = ("solved", "infeasible", "iteration_limit", "failed", "error")


@dataclass(frozen=True, eq=False)
class BatchSolution:
    """The solves of ``k`` joints.

    Attributes:
        z: Plans (scaled inputs, see :mod:`viability.mpc.build`), shape (k, N); NaN where a
            solver returned none.
        status: One of :data:`STATUSES` per joint.
        iterations: Solver iterations per joint, shape (k,).
        solve_time_s: The solver's own time for all ``k`` solves [s] (as it reports it, or
            the wall time of its calls).
        screened: Joints whose unconstrained minimiser was their exact optimum, so that no
            solver ran for them (:class:`Screened`), shape (k,).
        violation: Each plan's largest violation where the backend already measured it
            (:meth:`~viability.mpc.qp.BatchQP.violation`; NaN where it did not), (k,).
        active: Whether each solution has an active constraint (a non-zero multiplier),
            where the backend knows, shape (k,); :class:`Screened` uses it.
    """

    z: NDArray[np.float64]
    status: tuple[str, ...]
    iterations: NDArray[np.int_]
    solve_time_s: float
    screened: NDArray[np.bool_] | None = None
    violation: NDArray[np.float64] | None = None
    active: NDArray[np.bool_] | None = None


class QPBackend(Protocol):
    """What a backend module's ``BACKEND`` class provides (module docstring)."""

    name: str

    def __init__(self, qp: BatchQP, settings: Mapping[str, Any]) -> None:
        """Build: hand the fixed matrices to the solver, once."""

    def solve(self, joints: NDArray[np.intp], vec: QPVectors) -> BatchSolution:
        """Solve the QPs of ``joints`` (indices into the ``n`` joints) with ``vec``."""

    def reset(self, joints: NDArray[np.intp] | None = None) -> None:
        """Forget the hot starts of ``joints`` (default: all; a new run, a jumped state)."""


#: Anything that builds a backend from a QP and settings (a ``BACKEND`` class, or a wrapper).
BackendFactory = Callable[[BatchQP, Mapping[str, Any]], QPBackend]


def load_backend(name: str) -> BackendFactory:
    """The ``BACKEND`` of module ``viability.mpc.<name>_``.

    Raises:
        SolverError: No such module, or its solver package is not installed (naming the
            extra to install).

    Examples:
        >>> load_backend("daqp").name
        'daqp'
    """
    try:
        module = importlib.import_module(f"viability.mpc.{name}_")
    except ModuleNotFoundError as e:
        if e.name is not None and e.name.startswith("viability"):
            raise SolverError(f"solver must name a backend module viability/mpc/<name>_.py "
                              f"(shipped: daqp, osqp), got {name!r}") from e
        raise SolverError(f"solver {name!r} needs the {e.name} package: pip install "
                          f"'viability[mpc]'") from e
    factory: BackendFactory = module.BACKEND
    return factory


class Screened:
    """A backend that first tries each joint's unconstrained minimiser, then asks ``inner``.

    Where ``z* = -H⁻¹ f`` meets every bound and row of a joint's QP (checked exactly, no
    tolerance), it *is* that joint's optimum; the joint is answered without a solver call and
    ``inner``'s hot start for it is reset (its active set is empty). The other joints go to
    ``inner`` unchanged. Screening is adaptive: a joint whose last solve had an active
    constraint goes straight to ``inner`` (its unconstrained minimiser would almost surely
    fail again; measured on the stress benchmark, screening such joints costs 13 % of a step),
    and is screened again once a solve of it has no active constraint.

    Args:
        inner: The backend for the joints that need one.
        qp: The QPs (for ``H`` and the rows).
    """

    def __init__(self, inner: QPBackend, qp: BatchQP) -> None:
        self.inner = inner
        if hasattr(inner, "report_active"):
            setattr(inner, "report_active", True)  # noqa: B010 - optional, not in the protocol
        self.name = f"{inner.name}+screen"
        self.qp = qp
        self._Hinv = np.linalg.inv(qp.H)
        self._tight = np.zeros(qp.n, dtype=bool)

    def reset(self, joints: NDArray[np.intp] | None = None) -> None:
        """Forget ``inner``'s hot starts (and which joints were constrained)."""
        self.inner.reset(joints)
        if joints is None:
            self._tight[:] = False
        else:
            self._tight[joints] = False

    def solve(self, joints: NDArray[np.intp], vec: QPVectors) -> BatchSolution:
        """Answer the screened joints, ask ``inner`` for the others."""
        qp = self.qp
        k = len(joints)
        z = np.full((k, qp.horizon), np.nan)
        viol = np.full(k, np.nan)
        ok = np.zeros(k, dtype=bool)
        try_ = ~self._tight[joints]
        if np.count_nonzero(try_):
            sel = joints[try_]
            zs = -np.matmul(self._Hinv[sel], vec.f[sel][:, :, None])[:, :, 0]
            vs = _violation(qp._Gb[sel], zs, vec.lower[sel], vec.upper[sel])
            idx = np.flatnonzero(try_)
            z[idx], viol[idx], ok[idx] = zs, vs, vs <= 0.0
        status = ["solved"] * k
        iters = np.zeros(k, dtype=int)
        t = 0.0
        n_ok = np.count_nonzero(ok)
        if n_ok:
            self.inner.reset(joints[ok])
        if n_ok < k:
            rest = np.flatnonzero(~ok)
            sol = self.inner.solve(joints[rest], vec)
            z[rest] = sol.z
            for j, st in zip(rest.tolist(), sol.status, strict=True):
                status[j] = st
            iters[rest] = sol.iterations
            t = sol.solve_time_s
            active = sol.active if sol.active is not None else np.ones(len(rest), bool)
            self._tight[joints[rest]] = active
        self._tight[joints[ok]] = False
        return BatchSolution(z=z, status=tuple(status), iterations=iters, solve_time_s=t,
                             screened=ok, violation=np.where(ok, viol, np.nan))
