"""Backend wrappers that measure the MPC from inside, without changing what it computes.

Each wraps a real :class:`~viability.mpc.QPBackend` and is handed to
:class:`~viability.mpc.JointSpaceMPC` through its ``backend=`` factory argument (or put in
place of ``mpc.backend`` / ``mpc.backend.inner``):

* :class:`RecordingBackend` solves the joints one call each and records, per joint solve, the
  iterations, the solver's own time (for the cost of one DAQP iteration) and the whole call's
  (the difference is the backend adapter's Python work);
* :class:`TimingBackend` records the wall time of each batch call (adapter + solver);
* :class:`StalledBackend` answers ``"iteration_limit"`` for every joint without solving, so
  that the controller's fallback path can be timed.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from time import perf_counter
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.mpc import BatchSolution, QPBackend, load_backend
from viability.mpc.build import CondensedQP, QPVectors

__all__ = ["RecordingBackend", "SolveLog", "StalledBackend", "TimingBackend", "recording"]


@dataclass
class SolveLog:
    """Per joint solve: joint, iterations, the solver's own time and the call's [s], status."""

    joint: list[int] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)
    time_s: list[float] = field(default_factory=list)
    call_s: list[float] = field(default_factory=list)
    status: list[str] = field(default_factory=list)

    def arrays(self) -> tuple[NDArray[np.int_], NDArray[np.float64]]:
        """``(iterations, time_s)`` as arrays, each shape (solves,)."""
        return np.array(self.iterations, dtype=int), np.array(self.time_s, dtype=float)

    def adapter_s(self) -> NDArray[np.float64]:
        """The backend's own work around each solve (call time minus solver time) [s]."""
        out: NDArray[np.float64] = np.subtract(self.call_s, self.time_s, dtype=float)
        return out


class RecordingBackend:
    """Solve each joint in its own call to ``inner`` and log it (module docstring).

    Args:
        inner: The real backend.
        log: Where to append.
    """

    def __init__(self, inner: QPBackend, log: SolveLog) -> None:
        self.inner, self.log = inner, log
        self.name = f"recording({inner.name})"
        self.qp: CondensedQP = inner.qp  # type: ignore[attr-defined]

    def reset(self, joints: NDArray[np.intp] | None = None) -> None:
        """Forget ``inner``'s hot starts."""
        self.inner.reset(joints)

    def solve(self, joints: NDArray[np.intp], vec: QPVectors) -> BatchSolution:
        """Solve joint by joint, logging each."""
        parts, calls = [], []
        for k in range(len(joints)):
            t0 = perf_counter()
            parts.append(self.inner.solve(joints[k:k + 1], vec))
            calls.append(perf_counter() - t0)
        for i, p, c in zip(joints.tolist(), parts, calls, strict=True):
            self.log.joint.append(int(i))
            self.log.call_s.append(c)
            self.log.iterations.append(int(p.iterations[0]))
            self.log.time_s.append(float(p.solve_time_s))
            self.log.status.append(p.status[0])
        N = self.qp.horizon
        return BatchSolution(
            z=np.vstack([p.z for p in parts]) if parts else np.zeros((0, N)),
            status=tuple(p.status[0] for p in parts),
            iterations=np.array([int(p.iterations[0]) for p in parts], dtype=int),
            solve_time_s=float(sum(p.solve_time_s for p in parts)))


def recording(solver: str, log: SolveLog) -> Callable[[CondensedQP, Mapping[str, Any]],
                                                      QPBackend]:
    """A ``backend=`` factory: ``solver``'s backend wrapped in a :class:`RecordingBackend`."""
    base = load_backend(solver)

    def factory(qp: CondensedQP, settings: Mapping[str, Any]) -> QPBackend:
        return RecordingBackend(base(qp, settings), log)

    return factory


class TimingBackend:
    """Pass every call to ``inner`` and keep the wall time of the last one [s]."""

    def __init__(self, inner: QPBackend) -> None:
        self.inner = inner
        self.name = f"timing({inner.name})"
        self.qp: CondensedQP = inner.qp  # type: ignore[attr-defined]
        self.last_s = 0.0

    def reset(self, joints: NDArray[np.intp] | None = None) -> None:
        """Forget ``inner``'s hot starts."""
        self.inner.reset(joints)

    def solve(self, joints: NDArray[np.intp], vec: QPVectors) -> BatchSolution:
        """Solve with ``inner``, timing the call."""
        t0 = perf_counter()
        sol = self.inner.solve(joints, vec)
        self.last_s = perf_counter() - t0
        return sol


class StalledBackend:
    """A backend whose every joint stops at its iteration cap (no plan): forces the fallback.

    Args:
        qp: The QPs.
        settings: Ignored.
    """

    name = "stalled"

    def __init__(self, qp: CondensedQP, settings: Mapping[str, Any]) -> None:
        del settings
        self.qp = qp

    def reset(self, joints: NDArray[np.intp] | None = None) -> None:
        """Nothing to forget."""

    def solve(self, joints: NDArray[np.intp], vec: QPVectors) -> BatchSolution:
        """``"iteration_limit"`` for every joint, NaN plans."""
        del vec
        k = len(joints)
        return BatchSolution(z=np.full((k, self.qp.horizon), np.nan),
                             status=("iteration_limit",) * k, iterations=np.zeros(k, int),
                             solve_time_s=0.0)
