"""One closed loop for every controller benchmarked, so all of them see the same plant.

The plant is exact: each joint a double integrator driven by the applied acceleration held
over the period ``T``, stepped in floating point. Every step is timed from outside the
controller, in wall time (:func:`time.perf_counter`) and in CPU time
(:func:`time.process_time`), and checked by the independent oracle of
:mod:`viability.lab.campaign`: the position's extremes over the period from the explicit
parabola, the next velocity and the input against the limits, any excess ``> 0`` counted
(no tolerance).

Several controllers can run **interleaved** (:func:`run_loops`): at each step every
controller takes its own step from its own state, in an order that rotates from step to step,
so that a load spike on a shared machine hits all of them alike and their ratios stay fair.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.lab.campaign import violation
from viability.limits import RobotLimits

__all__ = ["LoopRecord", "LoopStep", "StepFn", "mpc_step_fn", "nmpc_step_fn", "run_loop",
           "run_loops", "tracking_rms"]


@dataclass(frozen=True)
class LoopStep:
    """What a controller reports for one step (solver-neutral).

    Attributes:
        u: Accelerations [rad/s²], shape (n,).
        status: The controller's status string.
        fallback: Per-joint fallback flags, shape (n,).
        infeasible: Per-joint infeasibility flags, shape (n,).
        iterations: Solver iterations per joint, shape (n,) (0 where no solver ran).
        n_solved: Joints sent to a solver.
        solver_s: The solver's own time for the step [s].
    """

    u: NDArray[np.float64]
    status: str
    fallback: NDArray[np.bool_]
    infeasible: NDArray[np.bool_]
    iterations: NDArray[np.int_]
    n_solved: int
    solver_s: float


#: A controller step: ``(x (2 n,), q_ref (N, n)) -> LoopStep``.
StepFn = Callable[[NDArray[np.float64], NDArray[np.float64]], LoopStep]


def mpc_step_fn(mpc: Any) -> StepFn:
    """Wrap a :class:`~viability.mpc.JointSpaceMPC` as a :data:`StepFn`."""
    def step(x: NDArray[np.float64], ref: NDArray[np.float64]) -> LoopStep:
        r = mpc.step(x, ref)
        return LoopStep(u=r.u, status=r.status, fallback=r.joint_fallback,
                        infeasible=r.joint_infeasible, iterations=r.joint_iterations,
                        n_solved=r.n_solved, solver_s=r.solver_time_s)

    return step


def nmpc_step_fn(nmpc: Any) -> StepFn:
    """Wrap an :class:`~viability.lab.bench.nmpc.ExactNMPC` as a :data:`StepFn` (input clipped)."""
    lim: RobotLimits = nmpc.limits

    def step(x: NDArray[np.float64], ref: NDArray[np.float64]) -> LoopStep:
        r = nmpc.step(x, ref)
        n = lim.n
        u = np.clip(np.where(np.isfinite(r.u), r.u, 0.0), lim.a_min, lim.a_max)
        return LoopStep(u=u, status=r.status, fallback=np.zeros(n, bool),
                        infeasible=np.full(n, not r.success),
                        iterations=np.full(n, r.iterations), n_solved=n,
                        solver_s=r.solve_time_s)

    return step


@dataclass(frozen=True, eq=False)
class LoopRecord:
    """One closed-loop run of ``K`` steps.

    Attributes:
        states: State handed to the controller at each step ``(q, q̇)``, shape (K + 1, 2 n)
            (the last row is the final state).
        u: Applied accelerations [rad/s²], shape (K, n).
        wall_s: Wall time of each controller call [s], shape (K,).
        cpu_s: CPU time of each call [s], shape (K,).
        solver_s: The solver's own time per step [s], shape (K,).
        iterations: Solver iterations per step and joint, shape (K, n).
        n_solved: Joints sent to a solver per step, shape (K,).
        fallback: Per-step, per-joint fallback flags, shape (K, n).
        infeasible: Per-step, per-joint infeasibility flags, shape (K, n).
        violation: Largest excess over a limit per step and joint, at or between samples
            (0 when none) [rad, rad/s or rad/s²], shape (K, n).
        status: Status per step.
    """

    states: NDArray[np.float64]
    u: NDArray[np.float64]
    wall_s: NDArray[np.float64]
    cpu_s: NDArray[np.float64]
    solver_s: NDArray[np.float64]
    iterations: NDArray[np.int_]
    n_solved: NDArray[np.int_]
    fallback: NDArray[np.bool_]
    infeasible: NDArray[np.bool_]
    violation: NDArray[np.float64]
    status: tuple[str, ...] = field(repr=False)

    @property
    def q(self) -> NDArray[np.float64]:
        """Positions [rad], shape (K + 1, n)."""
        return self.states[:, :self.u.shape[1]]

    @property
    def qd(self) -> NDArray[np.float64]:
        """Velocities [rad/s], shape (K + 1, n)."""
        return self.states[:, self.u.shape[1]:]

    def summary(self) -> dict[str, Any]:
        """JSON-ready timing, safety and solver figures of the run.

        Keys: ``steps``, ``median_s``, ``p99_s``, ``max_s`` (wall), ``cpu_median_s``,
        ``cpu_p99_s``, ``cpu_max_s``, ``solver_median_s``, ``fallback_steps``,
        ``infeasible_steps``, ``violation_steps``, ``max_violation``,
        ``solver_joint_fraction`` (share of joint-steps sent to the solver),
        ``iterations_median``, ``iterations_max`` (per joint solve, over joint solves that
        iterated), ``statuses``.
        """
        w, c = self.wall_s, self.cpu_s
        n = self.u.shape[1]
        it = self.iterations[self.iterations > 0]
        return {
            "steps": int(w.size), "median_s": float(np.median(w)),
            "p99_s": float(np.percentile(w, 99)), "max_s": float(w.max()),
            "cpu_median_s": float(np.median(c)), "cpu_p99_s": float(np.percentile(c, 99)),
            "cpu_max_s": float(c.max()), "solver_median_s": float(np.median(self.solver_s)),
            "fallback_steps": int(self.fallback.any(axis=1).sum()),
            "infeasible_steps": int(self.infeasible.any(axis=1).sum()),
            "violation_steps": int((self.violation > 0).any(axis=1).sum()),
            "max_violation": float(self.violation.max()),
            "solver_joint_fraction": float(self.n_solved.sum() / (n * w.size)),
            "iterations_median": float(np.median(it)) if it.size else 0.0,
            "iterations_max": int(it.max()) if it.size else 0,
            "statuses": {s: self.status.count(s) for s in sorted(set(self.status))},
        }


class _Recorder:
    """Accumulates one controller's loop (see :class:`LoopRecord`)."""

    def __init__(self, x0: NDArray[np.float64], limits: RobotLimits, period: float) -> None:
        self.x, self.lim, self.T = np.asarray(x0, dtype=float).copy(), limits, period
        self.rows: dict[str, list[Any]] = {k: [] for k in (
            "states", "u", "wall_s", "cpu_s", "solver_s", "iterations", "n_solved",
            "fallback", "infeasible", "violation", "status")}

    def step(self, fn: StepFn, ref: NDArray[np.float64]) -> None:
        x = self.x
        c0, t0 = time.process_time(), time.perf_counter()
        r = fn(x, ref)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        n, T = self.lim.n, self.T
        u = np.asarray(r.u, dtype=float)
        q, v = x[:n], x[n:]
        nxt = np.concatenate([q + T * v + 0.5 * T * T * u, v + T * u])
        excess = [violation(self.lim.joint(i), float(q[i]), float(v[i]), float(u[i]),
                            float(nxt[n + i]), T, "acceleration") for i in range(n)]
        for key, val in (("states", x), ("u", u), ("wall_s", wall), ("cpu_s", cpu),
                         ("solver_s", r.solver_s), ("iterations", r.iterations),
                         ("n_solved", r.n_solved), ("fallback", r.fallback),
                         ("infeasible", r.infeasible), ("violation", excess),
                         ("status", r.status)):
            self.rows[key].append(val)
        self.x = nxt

    def record(self) -> LoopRecord:
        r = self.rows
        return LoopRecord(
            states=np.array([*r["states"], self.x]), u=np.array(r["u"]),
            wall_s=np.array(r["wall_s"]), cpu_s=np.array(r["cpu_s"]),
            solver_s=np.array(r["solver_s"]), iterations=np.array(r["iterations"], dtype=int),
            n_solved=np.array(r["n_solved"], dtype=int), fallback=np.array(r["fallback"], bool),
            infeasible=np.array(r["infeasible"], bool), violation=np.array(r["violation"]),
            status=tuple(r["status"]))


def run_loops(controllers: Mapping[str, StepFn], q_all: NDArray[np.float64],
              limits: RobotLimits, period: float, horizon: int,
              x0: NDArray[np.float64] | None = None,
              steps: int | None = None) -> dict[str, LoopRecord]:
    """Run several controllers interleaved, each on its own exact plant (module docstring).

    Args:
        controllers: Name -> controller step.
        q_all: Reference positions at ``t = k T`` for ``k = 0 … K + N`` [rad], shape
            (K + N + 1, n).
        limits: Robot limits (the oracle's).
        period: ``T`` [s].
        horizon: ``N`` [steps]: step ``k`` sees ``q_all[k + 1 : k + 1 + N]``.
        x0: Start state, shape (2 n,); default at rest at ``q_all[0]``.
        steps: ``K`` (default ``len(q_all) - N - 1``).

    Returns:
        Name -> :class:`LoopRecord`.
    """
    n = limits.n
    K = len(q_all) - horizon - 1 if steps is None else steps
    start = np.concatenate([q_all[0], np.zeros(n)]) if x0 is None else np.asarray(x0, float)
    recs = {name: _Recorder(start, limits, period) for name in controllers}
    names = list(controllers)
    for k in range(K):
        ref = q_all[k + 1:k + 1 + horizon]
        shift = k % len(names)
        for name in names[shift:] + names[:shift]:
            recs[name].step(controllers[name], ref)
    return {name: rec.record() for name, rec in recs.items()}


def run_loop(step: StepFn, q_all: NDArray[np.float64], limits: RobotLimits, period: float,
             horizon: int, x0: NDArray[np.float64] | None = None) -> LoopRecord:
    """:func:`run_loops` with one controller."""
    return run_loops({"c": step}, q_all, limits, period, horizon, x0)["c"]


def tracking_rms(q: NDArray[np.float64], q_des: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per-joint RMS of ``q - q_des`` [rad] over the samples, shapes (K + 1, n) -> (n,)."""
    return np.asarray(np.sqrt(np.mean((q - q_des) ** 2, axis=0)), dtype=float)
