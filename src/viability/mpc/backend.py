"""The QP backend protocol: what the controller asks of a solver, and nothing more.

A backend is built once from the QPs, a :class:`~viability.mpc.qp.BatchQP` (the second-order
:class:`~viability.mpc.build.CondensedQP` or the jerk MPC's
:class:`~viability.mpc.jerk.JerkQP`; it may factorise, allocate workspaces, keep a hot start
per joint) and then, each step, solves the QPs of the joints it is given with that step's
:class:`~viability.mpc.qp.QPVectors`. It answers with a :class:`BatchSolution`: one plan and
one solver-neutral status per joint. A failed solve is a status, never an exception (an
exception that escapes a backend anyway is turned into the status ``"error"`` by the
controller, and an answer of the wrong form into ``"invalid"`` by :func:`checked_solution`).

Backends are found by name in an explicit registry: :func:`register_backend` maps a name to a
factory (a class with this constructor and these methods, :class:`QPBackend`, or any callable
building one), or to ``"module:attribute"`` imported on first use; then
``MPCConfig(solver="<name>")`` uses it (:func:`load_backend`). Shipped: ``"daqp"``
(:mod:`viability.mpc.daqp_`, DAQP, dual active set, the default) and ``"osqp"``
(:mod:`viability.mpc.osqp_`, OSQP, ADMM).

:class:`Screened` needs no more than that protocol, the optional :class:`ReportsActive` part of
it, and the QP's public ``H`` and :meth:`~viability.mpc.qp.BatchQP.violation`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from viability.errors import SetError, SolverError
from viability.mpc.qp import BatchQP, QPVectors

__all__ = ["STATUSES", "BackendFactory", "BatchSolution", "QPBackend", "ReportsActive",
           "Screened", "checked_solution", "load_backend", "register_backend",
           "registered_backends"]

#: Solver-neutral statuses of one joint's solve. ``"error"``: the backend raised;
#: ``"invalid"``: its answer was malformed (not a :class:`BatchSolution`, a plan of the wrong
#: type, dtype or shape, a status that is none of these), see :func:`checked_solution`.
STATUSES: tuple[str, ...] = ("solved", "infeasible", "iteration_limit", "failed", "error",
                             "invalid")
_KNOWN = frozenset(STATUSES)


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


def _known(status: tuple[object, ...]) -> bool:
    """Whether every entry of ``status`` is one of :data:`STATUSES`."""
    try:
        return _KNOWN.issuperset(status)
    except TypeError:  # an unhashable entry
        return False


def _fits(value: object, k: int, kind: str) -> bool:
    """Whether an optional field is None or an array of ``k`` entries of dtype ``kind``."""
    return value is None or (isinstance(value, np.ndarray) and value.shape == (k,)
                             and value.dtype.kind == kind)


def _flags(value: object, k: int) -> NDArray[np.bool_] | None:
    """``value`` as k flags where it is an array of that shape, else None."""
    if isinstance(value, np.ndarray) and value.shape == (k,) and value.dtype.kind in "biuf":
        return np.asarray(value, dtype=bool)
    return None


def checked_solution(sol: object, k: int, horizon: int
                     ) -> tuple[BatchSolution, str | None]:
    """A backend's answer for ``k`` joints in the form the controller reads, whatever it was.

    A plan must be a NumPy array of real floating point, shape (k, N) (converted to float64;
    its values are the plan check's business: NaN, inf or 1e308 fail it there, without a
    warning); a status must be one of :data:`STATUSES`. Anything else makes the joints it
    concerns ``"invalid"``, with NaN plans: the whole batch for an answer that is not a
    :class:`BatchSolution` or whose plan or status list has the wrong form, the one joint for
    an unknown status. Optional fields of the wrong form are dropped (iterations become 0).

    Args:
        sol: What the backend's ``solve`` returned.
        k: Joints it was asked to solve.
        horizon: ``N``.

    Returns:
        ``(solution, message)``: the message says what was malformed (None when nothing was).

    Examples:
        >>> sol, why = checked_solution(None, 2, 3)
        >>> sol.status, sol.z.shape, why
        (('invalid', 'invalid'), (2, 3), 'the backend returned NoneType, not a BatchSolution')
    """
    shape = (k, horizon)
    if not isinstance(sol, BatchSolution):
        why = f"the backend returned {type(sol).__name__}, not a BatchSolution"
        return _invalid(k, horizon), why
    z, status = sol.z, sol.status
    if not (isinstance(z, np.ndarray) and z.dtype.kind == "f" and z.shape == shape):
        what = (f"an array of dtype {z.dtype} and shape {z.shape}" if isinstance(z, np.ndarray)
                else type(z).__name__)
        return _invalid(k, horizon), f"the backend's plan z is {what}, not floats of shape {shape}"
    if not (isinstance(status, tuple) and len(status) == k):
        return _invalid(k, horizon), (f"the backend's status must be a tuple of {k} statuses, "
                                      f"got {status!r:.80}")
    it = sol.iterations
    fine = (z.dtype == np.float64 and _known(status) and isinstance(it, np.ndarray)
            and it.shape == (k,) and it.dtype.kind in "iu" and type(sol.solve_time_s) is float
            and _fits(sol.screened, k, "b") and _fits(sol.violation, k, "f")
            and _fits(sol.active, k, "b"))
    if fine:  # the shipped backends' usual answer: nothing to convert
        return sol, None
    return _repaired(sol, k, horizon)


def _repaired(sol: BatchSolution, k: int, horizon: int) -> tuple[BatchSolution, str | None]:
    """:func:`checked_solution` for an answer of the right form with parts to convert."""
    z = np.array(sol.z, dtype=np.float64)
    status = list(sol.status)
    why = None
    for i, s in enumerate(status):
        if not (isinstance(s, str) and s in _KNOWN):
            why = why or f"the backend's status {s!r:.40} is none of {', '.join(STATUSES)}"
            status[i] = "invalid"
            z[i] = np.nan
    it = sol.iterations
    iters = (np.asarray(it, dtype=int) if isinstance(it, np.ndarray) and it.shape == (k,)
             and it.dtype.kind in "iuf" and np.isfinite(it).all() and np.abs(it).max(initial=0)
             < 2**62 else np.zeros(k, dtype=int))
    t = sol.solve_time_s
    t = float(t) if isinstance(t, (int, float, np.floating, np.integer)) and not isinstance(
        t, bool) else float("nan")
    viol = sol.violation
    viol = (np.asarray(viol, dtype=float) if isinstance(viol, np.ndarray) and viol.shape == (k,)
            and viol.dtype.kind == "f" else None)
    return BatchSolution(z=z, status=tuple(status), iterations=iters, solve_time_s=t,
                         screened=_flags(sol.screened, k), violation=viol,
                         active=_flags(sol.active, k)), why


def _invalid(k: int, horizon: int) -> BatchSolution:
    return BatchSolution(z=np.full((k, horizon), np.nan), status=("invalid",) * k,
                         iterations=np.zeros(k, dtype=int), solve_time_s=float("nan"))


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


@runtime_checkable
class ReportsActive(Protocol):
    """The optional part of :class:`QPBackend`: reporting active constraints when asked.

    A backend with it says which solutions have an active constraint (``BatchSolution.active``)
    once ``report_active`` is set True, as :class:`Screened` does. A backend without the
    attribute either fills ``active`` anyway or leaves it None (every solution then counts as
    constrained).
    """

    report_active: bool


#: The registry: backend name -> factory, or ``"module:attribute"`` of one (imported on use).
_REGISTRY: dict[str, BackendFactory | str] = {
    "daqp": "viability.mpc.daqp_:DAQPBackend",
    "osqp": "viability.mpc.osqp_:OSQPBackend",
}


def register_backend(name: str, factory: BackendFactory | str) -> None:
    """Make ``MPCConfig(solver=name)`` use ``factory`` (a new name, or one to replace).

    Args:
        name: The backend's name, an identifier (``MPCConfig.solver`` accepts no other).
        factory: A callable ``(qp, settings) -> backend`` (a :class:`QPBackend` class, or a
            wrapper), or ``"module:attribute"`` naming one, imported on first use.

    Raises:
        SetError: ``name`` not an identifier, or ``factory`` neither callable nor a
            ``"module:attribute"`` string.

    Examples:
        >>> from viability.mpc.daqp_ import DAQPBackend
        >>> register_backend("daqp_again", DAQPBackend)
        >>> load_backend("daqp_again") is DAQPBackend
        True
    """
    if not isinstance(name, str) or not name.isidentifier():
        raise SetError(f"name must be a backend name such as 'daqp' (an identifier), got "
                       f"{name!r}")
    path_like = isinstance(factory, str) and factory.count(":") == 1 and all(
        factory.split(":"))
    if not (path_like or (callable(factory) and not isinstance(factory, str))):
        raise SetError(f"factory must be a callable (qp, settings) -> backend or a "
                       f"'module:attribute' string, got {factory!r}")
    _REGISTRY[name] = factory


def registered_backends() -> tuple[str, ...]:
    """The names :func:`load_backend` knows, sorted.

    Examples:
        >>> {"daqp", "osqp"} <= set(registered_backends())
        True
    """
    return tuple(sorted(_REGISTRY))


def load_backend(name: str) -> BackendFactory:
    """The factory registered as ``name`` (:func:`register_backend`).

    Raises:
        SolverError: No such backend, or its module or solver package cannot be imported
            (naming the package to install).

    Examples:
        >>> load_backend("daqp").name
        'daqp'
    """
    entry = _REGISTRY.get(name)
    if entry is None:
        raise SolverError(f"solver must name a registered backend "
                          f"({', '.join(registered_backends())}; add one with "
                          f"viability.mpc.register_backend), got {name!r}")
    if not isinstance(entry, str):
        return entry
    module, _, attr = entry.partition(":")
    try:
        factory: BackendFactory = getattr(importlib.import_module(module), attr)
    except ModuleNotFoundError as e:
        hint = ": pip install 'viability[mpc]'" if module.startswith("viability.") else ""
        raise SolverError(f"solver {name!r} needs the {e.name} package{hint}") from e
    except AttributeError as e:
        raise SolverError(f"solver {name!r}: {module} has no {attr}") from e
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
        if isinstance(inner, ReportsActive):
            inner.report_active = True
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
            vs = qp.violation(zs, vec, joints=sel)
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
