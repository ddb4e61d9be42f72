"""One closed-loop run of the paper's experiments (:class:`RunResult`) and its metrics."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.lab.paper.trajectory import LineReference
from viability.limits import RobotLimits
from viability.mpc import MPCConfig
from viability.sets import MaximalSet
from viability.sets.geometry import ConvexPolygon

__all__ = ["RunResult"]


def _inside(sets: Sequence[ConvexPolygon | None], limits: RobotLimits, mode: str,
            q: NDArray[np.float64], qd: NDArray[np.float64]) -> list[bool]:
    """Whether each joint's states (K, n) stay in the run's set (box for box, v-band for none)."""
    out = []
    for i, s in enumerate(sets):
        x = np.stack([q[:, i], qd[:, i]], axis=1)
        if s is not None:
            ok = s.margin(x).max() <= 1e-9
        else:
            ok = bool(((qd[:, i] <= limits.v_max[i] + 1e-9)
                       & (qd[:, i] >= limits.v_min[i] - 1e-9)).all())
            if mode == "box":
                ok = ok and bool(((q[:, i] <= limits.q_max[i] + 1e-9)
                                  & (q[:, i] >= limits.q_min[i] - 1e-9)).all())
        out.append(bool(ok))
    return out


def _exit_positions(sets: Sequence[ConvexPolygon | None], q: NDArray[np.float64],
                    qd: NDArray[np.float64]) -> list[float | None]:
    """Per joint, the position [rad] of the first state (K, n) outside its set (else None)."""
    out: list[float | None] = []
    for i, s in enumerate(sets):
        if s is None:
            out.append(None)
            continue
        outside = np.flatnonzero(s.margin(np.stack([q[:, i], qd[:, i]], axis=1)) > 1e-9)
        out.append(float(q[outside[0], i]) if outside.size else None)
    return out


def _violation(q: NDArray[np.float64], limits: RobotLimits) -> NDArray[np.float64]:
    """Largest position-limit violation per joint [rad] (0 when none), q shape (K, n)."""
    out: NDArray[np.float64] = np.maximum(0.0, np.maximum(q - limits.q_max,
                                                          limits.q_min - q).max(axis=0))
    return out


@dataclass(eq=False)
class RunResult:
    """One closed-loop run: time series (samples ``k = 0..K``) and its metrics.

    Attributes:
        experiment: ``exp1``/``exp2`` (or a custom name).
        mode: Position mode label (``none``, ``box``, ``eq8``, ``h3``...).
        limits: Robot limits.
        config: The MPC configuration.
        reference: The reference of Eq. 33.
        sets: Per-joint set of the run (``None`` for ``none``/``box``).
        t: Sample times [s], shape (K + 1,).
        q_ref: Desired positions [rad], shape (K + 1, n); ``qd_ref`` velocities [rad/s].
        q_mpc: The MPC's own positions [rad], shape (K + 1, n); ``qd_mpc`` velocities.
        q_meas: Measured positions [rad], shape (K + 1, n); ``qd_meas`` velocities.
        u: Applied accelerations [rad/s²], shape (K, n).
        status: Step statuses, length K.
        iterations: QP solver iterations per step (the largest over the joints), shape (K,).
        solve_time_s: Wall time of each MPC step [s], shape (K,).
        n_solved: Joints sent to the QP solver per step, shape (K,).
        joint_infeasible: Per-step, per-joint infeasibility flags, shape (K, n).
        joint_fallback: Per-step, per-joint fallback flags, shape (K, n).
        lag: Velocity-tracking lag of the low-level loop [s].
        n_screened: Joints answered by screening (their unconstrained minimiser, no solver
            call) per step, shape (K,); ``None`` when not recorded (counted as none).
    """

    experiment: str
    mode: str
    limits: RobotLimits
    config: MPCConfig
    reference: LineReference
    sets: tuple[ConvexPolygon | None, ...]
    t: NDArray[np.float64]
    q_ref: NDArray[np.float64]
    qd_ref: NDArray[np.float64]
    q_mpc: NDArray[np.float64]
    qd_mpc: NDArray[np.float64]
    q_meas: NDArray[np.float64]
    qd_meas: NDArray[np.float64]
    u: NDArray[np.float64]
    status: list[str]
    iterations: NDArray[np.int_]
    solve_time_s: NDArray[np.float64]
    n_solved: NDArray[np.int_]
    joint_infeasible: NDArray[np.bool_]
    joint_fallback: NDArray[np.bool_]
    lag: float = 0.0
    n_screened: NDArray[np.int_] | None = None
    _metrics: dict[str, Any] | None = field(default=None, repr=False)

    @property
    def infeasible_steps(self) -> int:
        """Steps at which a QP was infeasible."""
        return int(self.joint_infeasible.any(axis=1).sum())

    @property
    def fallback_steps(self) -> int:
        """Steps at which the braking law (or the box mode's braking) replaced the QP."""
        return int(self.joint_fallback.any(axis=1).sum())

    def violation(self, measured: bool = True) -> NDArray[np.float64]:
        """Largest position-limit violation per joint [rad], shape (n,)."""
        return _violation(self.q_meas if measured else self.q_mpc, self.limits)

    def tracking_error(self) -> NDArray[np.float64]:
        """Measured minus desired position [rad], shape (K + 1, n)."""
        return self.q_meas - self.q_ref

    def metrics(self) -> dict[str, Any]:
        """JSON-ready metrics (per-joint lists are in joint order).

        Keys: ``steps`` and ``duration_s`` (simulated time [s]), ``infeasible_steps``,
        ``fallback_steps`` (ints, and ``*_per_joint`` lists), ``max_violation`` (measured, over
        all joints, rad), ``max_violation_per_joint`` and ``max_violation_mpc_per_joint``,
        ``rms_tracking_error`` and ``max_tracking_error`` (measured, per joint, rad),
        ``final_position_per_joint`` [rad] and ``final_velocity_per_joint`` [rad/s] (measured,
        last sample), ``min_position_per_joint`` and ``max_position_per_joint`` (measured,
        rad), ``max_measured_minus_mpc`` (largest ``|q_meas - q_mpc|`` [rad]),
        ``solve_time_median_s``, ``solve_time_p99_s``, ``solve_time_max_s`` [s],
        ``iterations_median``, ``iterations_max``, ``joint_solves`` (joint QPs sent to the
        solver, all steps), ``solver_steps`` (steps that called the QP solver),
        ``screened_steps`` (steps where screening answered at least one joint),
        ``solver_step_fraction`` (share of steps that called the QP solver),
        ``reference_inside_set`` and ``reference_inside_maximal`` (per joint booleans),
        ``reference_exit_position_per_joint`` (the reference's position [rad] at its first
        sample outside the run's set; ``None`` where it stays inside or the run has no set),
        ``first_infeasible_time_s`` [s].
        """
        if self._metrics is not None:
            return self._metrics
        self._metrics = {**self._step_metrics(), **self._position_metrics(),
                         **self._solver_metrics(), **self._reference_metrics()}
        return self._metrics

    def _step_metrics(self) -> dict[str, Any]:
        """Steps, duration, and the infeasible and fallback counts of :meth:`metrics`."""
        inf_rows = np.flatnonzero(self.joint_infeasible.any(axis=1))
        return {
            "mode": self.mode,
            "steps": len(self.status),
            "duration_s": float(self.t[-1]),
            "infeasible_steps": self.infeasible_steps,
            "fallback_steps": self.fallback_steps,
            "infeasible_steps_per_joint": self.joint_infeasible.sum(axis=0).tolist(),
            "fallback_steps_per_joint": self.joint_fallback.sum(axis=0).tolist(),
            "first_infeasible_time_s": (float(self.t[inf_rows[0]]) if inf_rows.size
                                        else None),
        }

    def _position_metrics(self) -> dict[str, Any]:
        """Violations, tracking errors and positions of :meth:`metrics` (and joint solves)."""
        err = self.tracking_error()
        viol, viol_mpc = self.violation(True), self.violation(False)
        return {
            "max_violation": float(viol.max()),
            "max_violation_per_joint": viol.tolist(),
            "max_violation_mpc_per_joint": viol_mpc.tolist(),
            "rms_tracking_error": np.sqrt(np.mean(err**2, axis=0)).tolist(),
            "max_tracking_error": np.abs(err).max(axis=0).tolist(),
            "joint_solves": int(self.n_solved.sum()),
            "final_position_per_joint": self.q_meas[-1].tolist(),
            "final_velocity_per_joint": self.qd_meas[-1].tolist(),
            "min_position_per_joint": self.q_meas.min(axis=0).tolist(),
            "max_position_per_joint": self.q_meas.max(axis=0).tolist(),
            "max_measured_minus_mpc": float(np.abs(self.q_meas - self.q_mpc).max()),
        }

    def _solver_metrics(self) -> dict[str, Any]:
        """Solve times, iterations and solver / screened steps of :meth:`metrics`."""
        st = self.solve_time_s
        screened = (np.zeros(len(self.status), int) if self.n_screened is None
                    else self.n_screened)
        return {
            "solve_time_median_s": float(np.median(st)),
            "solve_time_p99_s": float(np.percentile(st, 99)),
            "solve_time_max_s": float(st.max()),
            "iterations_median": float(np.median(self.iterations)),
            "iterations_max": int(self.iterations.max()),
            "solver_steps": int(np.count_nonzero(self.n_solved > 0)),
            "screened_steps": int(np.count_nonzero(screened > 0)),
            "solver_step_fraction": float(np.mean(self.n_solved > 0)),
        }

    def _reference_metrics(self) -> dict[str, Any]:
        """Where the reference lies: in the run's set, where it leaves it, in the maximal set."""
        maximal = [MaximalSet(j) for j in self.limits]
        in_max = [bool(m.margin(np.stack([self.q_ref[:, i], self.qd_ref[:, i]], 1)).max()
                       <= 1e-9) for i, m in enumerate(maximal)]
        return {
            "reference_inside_set": _inside(self.sets, self.limits, self.mode,
                                            self.q_ref, self.qd_ref),
            "reference_exit_position_per_joint": _exit_positions(self.sets, self.q_ref,
                                                                 self.qd_ref),
            "reference_inside_maximal": in_max,
        }
