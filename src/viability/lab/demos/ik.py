r"""The IK demo: the Panda driven into joint 4's limit and back, in three stacks, three ways.

**The robot.** The Franka Panda of ``example-robot-data`` (its URDF: positions, velocities),
with the acceleration limits of Franka's datasheet in a MoveIt ``joint_limits.yaml``
(:data:`PANDA_LIMITS_YAML`); the seven arm joints are constrained, the fingers are held.
pink runs on the pinocchio model of that URDF; mink on a MuJoCo model compiled from the same
URDF (:func:`panda_mujoco_model`, :func:`viability.io.mjcf.mujoco_from_urdf`), so both see the
same kinematics and limits.

**The motion.** A joint-space reference (:func:`reference`), tracked by each stack's posture
task at ``T = 8 ms``: joint 4 swings ``-1.5 + 1.75 sin(2t)`` rad, beyond its upper limit
(-0.0698 rad, reached at about 2 rad/s) and its lower one (-3.0718 rad); the other joints move
gently inside their ranges.

**The stacks.**

* ``qp`` — an acceleration-level QP (decision variable ``u``, cost ``|u - u_des|²`` with
  ``u_des = q̈_ref + K_d (q̇_ref - q̇) + K_p (q_ref - q)``, solved by DAQP through qpsolvers),
  integrated with constant acceleration: ``integration="acceleration"``;
* ``pink`` — ``pink.solve_ik`` with a ``PostureTask``; ``mink`` — ``mink.solve_ik`` with a
  ``PostureTask``; both integrate ``q⁺ = q + T v⁺``: ``integration="velocity"``.

**The limits.**

* ``own`` — pink: ``ConfigurationLimit`` + ``VelocityLimit`` + ``AccelerationLimit`` (its
  braking-distance bound ``v ≤ √(2 a (q_max - q))``); mink: ``ConfigurationLimit`` +
  ``VelocityLimit`` (mink has no acceleration limit); qp: Eqs. 4–6 plus the same
  continuous-time braking-distance bound on the next velocity (Flacco 2015, Del Prete 2018);
* ``box`` — the one-step boxes of the paper's Eqs. 4–6: position at the next sample (with the
  stack's position update), velocity, acceleration;
* ``viability`` — ours: :class:`~viability.certify.StepBounds` ``.acceleration_box`` for qp,
  :class:`viability.integrations.pink.ViabilityLimit`, :class:`viability.integrations.mink.
  ViabilityLimit`; the solver's answer is then projected onto the certified box
  (``StepBounds.project_acceleration``, ``ViabilityLimit.project``), so that the guarantee
  does not rest on the solver's tolerance.

When a QP has no solution the step is counted *infeasible* and every joint brakes at its
acceleration limit towards rest (as the paper's box MPC does). Violations are measured on the
seven arm joints, at and between samples: with constant acceleration from the exact peak of
each period, with the velocity scheme at the samples (the position is affine between them).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.certify import StepBounds
from viability.errors import DescriptionError
from viability.io import RobotConstraints, example_robots, robot_constraints
from viability.io.mjcf import mujoco_from_urdf
from viability.io.moveit import parse_joint_limits_yaml
from viability.limits import RobotLimits

__all__ = [
    "JOINTS",
    "LIMITED",
    "PANDA_ACCELERATIONS",
    "PANDA_LIMITS_YAML",
    "PERIOD",
    "STACKS",
    "VARIANTS",
    "IKDemo",
    "IKRun",
    "format_table",
    "panda_constraints",
    "panda_mujoco_model",
    "panda_urdf",
    "reference",
    "run_demo",
    "run_stack",
]

#: Sampling period [s].
PERIOD = 0.008
#: The constrained joints, and the one driven into its limits.
JOINTS: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))
LIMITED = "panda_joint4"
#: Franka Panda datasheet acceleration limits, joints 1–7 [rad/s²].
PANDA_ACCELERATIONS: tuple[float, ...] = (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0)
#: The same as a MoveIt ``joint_limits.yaml``.
PANDA_LIMITS_YAML = "joint_limits:\n" + "".join(
    f"  {n}:\n    has_acceleration_limits: true\n    max_acceleration: {a}\n"
    for n, a in zip(JOINTS, PANDA_ACCELERATIONS, strict=True))
STACKS: tuple[str, ...] = ("qp", "pink", "mink")
VARIANTS: tuple[str, ...] = ("own", "box", "viability")
#: Scheme each stack integrates with.
SCHEME = {"qp": "acceleration", "pink": "velocity", "mink": "velocity"}
#: Start configuration of the arm joints [rad]; fingers at 0.02 m.
Q0 = np.array([0.0, -0.3, 0.0, -1.5, 0.0, 1.6, 0.8])
FINGERS = 0.02
#: Steps of a full run and of ``--quick`` (6.4 s: two swings; 2.4 s: the upper limit and back).
STEPS, QUICK_STEPS = 800, 300
#: Gains of the acceleration-level posture task [1/s², 1/s].
KP, KD = 400.0, 40.0
#: QP solver of every stack, and its options: DAQP accepts rows violated by up to
#: ``primal_tol`` (1e-6 by default), so it is set to meet them to round-off.
SOLVER = "daqp"
SOLVER_OPTIONS: dict[str, Any] = {"primal_tol": 1e-12}

_Arr = NDArray[np.float64]


def _times(steps: int) -> _Arr:
    """Sample times ``k T``, k = 0…steps [s]."""
    return np.asarray(np.arange(steps + 1) * PERIOD, dtype=np.float64)


def reference(t: ArrayLike) -> tuple[_Arr, _Arr, _Arr]:
    """Joint-space reference at times ``t`` (k,) [s]: positions, velocities, accelerations (k, 7).

    Joint 4 swings ``-1.5 + 1.75 sin(2t)`` [rad]; joint ``i ≠ 4`` moves ``0.3 sin(0.8 t + i)``
    about :data:`Q0`.
    """
    tt = np.asarray(t, dtype=float)[:, None]
    w = np.where(np.arange(7) == 3, 2.0, 0.8)
    amp = np.where(np.arange(7) == 3, 1.75, 0.3)
    phase = np.where(np.arange(7) == 3, 0.0, np.arange(7.0))
    s = np.sin(w * tt + phase) - np.sin(phase)
    c = np.cos(w * tt + phase)
    return Q0 + amp * s, amp * w * c, -amp * w**2 * (s + np.sin(phase))


def panda_urdf() -> Path:
    """The Panda URDF of ``example-robot-data``, or a DescriptionError naming the extra."""
    path = example_robots().get("panda.urdf")
    if path is None:
        raise DescriptionError("the IK demo needs the Panda of example-robot-data: pip install "
                               "'viability[robots]'")
    return path


def panda_constraints(integration: str, sides: int = 4) -> RobotConstraints:
    """Certified constraints of the seven arm joints for ``integration`` at :data:`PERIOD`."""
    return robot_constraints(panda_urdf(), parse_joint_limits_yaml(PANDA_LIMITS_YAML, "demo"),
                             sides=sides, period=PERIOD, integration=integration,
                             joints=list(JOINTS))


def panda_mujoco_model(urdf: Path | None = None) -> Any:
    """A ``mujoco.MjModel`` of the Panda compiled from its URDF (meshes dropped, bodies kept).

    :func:`viability.io.mjcf.mujoco_from_urdf` on :func:`panda_urdf` (or ``urdf``): MuJoCo
    reads the joints, ranges, inertias and the finger ``<mimic>`` (as an equality).
    """
    return mujoco_from_urdf(urdf or panda_urdf())


@dataclass(frozen=True, eq=False)
class IKRun:
    """One closed-loop run.

    Attributes:
        stack: ``"qp"``, ``"pink"`` or ``"mink"``.
        limits: ``"own"``, ``"box"`` or ``"viability"``.
        t: Sample times [s], shape (k + 1,).
        q: Arm joint positions [rad], shape (k + 1, 7).
        v: Arm joint velocities [rad/s], shape (k + 1, 7).
        q_ref: Reference positions [rad], shape (k + 1, 7).
        infeasible: Whether step ``i``'s QP had no solution, shape (k,).
        step_s: Wall time of each controller step (limits, QP build and solve) [s], (k,).
        scheme: ``"acceleration"`` or ``"velocity"``.
        limits_lo: Lower limits (q, v, a) of the arm joints, shape (3, 7).
        limits_hi: Upper limits, shape (3, 7).
    """

    stack: str
    limits: str
    t: _Arr
    q: _Arr
    v: _Arr
    q_ref: _Arr
    infeasible: NDArray[np.bool_]
    step_s: _Arr
    scheme: str
    limits_lo: _Arr
    limits_hi: _Arr

    @property
    def u(self) -> _Arr:
        """The accelerations applied [rad/s²], shape (k, 7)."""
        return np.diff(self.v, axis=0) / PERIOD

    def _reach(self) -> tuple[_Arr, _Arr]:
        """Highest and lowest arm positions [rad] at each sample and in the period before it.

        Constant acceleration: the exact extremum of each period; velocity scheme: the samples
        (the position is affine between them). Each of shape (k + 1, 7).
        """
        q, v, u = self.q[:-1], self.v[:-1], self.u
        hi, lo = self.q[1:].copy(), self.q[1:].copy()
        if self.scheme == "acceleration":
            with np.errstate(divide="ignore", invalid="ignore"):
                ts = np.clip(-v / u, 0.0, PERIOD)
            ts = np.where(np.isfinite(ts), ts, 0.0)
            peak = q + ts * v + 0.5 * ts**2 * u
            hi, lo = np.maximum(hi, peak), np.minimum(lo, peak)
        return np.vstack([self.q[:1], hi]), np.vstack([self.q[:1], lo])

    def position_excess(self) -> _Arr:
        """Worst position excess [rad] beyond the limits per joint, at and between samples (7,).

        Never negative: 0 for a joint that never passed a limit (:meth:`limit_clearance` says
        how close it came).
        """
        hi, lo = self._reach()
        excess = np.maximum(hi - self.limits_hi[0], self.limits_lo[0] - lo)
        return np.asarray(np.maximum(excess.max(axis=0), 0.0), dtype=float)

    def limit_clearance(self) -> _Arr:
        """Closest approach to a position limit [rad] per joint, at and between samples (7,).

        Never negative: 0 for a joint that reached or passed a limit (:meth:`position_excess`
        says by how much).
        """
        hi, lo = self._reach()
        gap = np.minimum(self.limits_hi[0] - hi, lo - self.limits_lo[0])
        return np.asarray(np.maximum(gap.min(axis=0), 0.0), dtype=float)

    def metrics(self) -> dict[str, Any]:
        """The JSON entry: infeasible steps, violations, closest approach, RMS error, step time.

        ``max_violation`` is the largest excursion past a position limit [rad] (0 when none),
        ``limit_clearance`` the closest approach to one [rad] (0 when one was reached).
        """
        vx = np.maximum(self.v - self.limits_hi[1], self.limits_lo[1] - self.v)
        ax = np.maximum(self.u - self.limits_hi[2], self.limits_lo[2] - self.u)
        bad = np.flatnonzero(self.infeasible)
        return {"stack": self.stack, "limits": self.limits,
                "infeasible_steps": int(self.infeasible.sum()),
                "max_violation": float(self.position_excess().max()),
                "limit_clearance": float(self.limit_clearance().min()),
                "rms_error": float(np.sqrt(np.mean((self.q - self.q_ref) ** 2))),
                "step_median_s": float(np.median(self.step_s)),
                "max_velocity_excess": float(max(vx.max(), 0.0)),
                "max_acceleration_excess": float(max(ax.max(), 0.0)),
                "first_infeasible_s": None if bad.size == 0 else float(self.t[bad[0]]),
                "integration": self.scheme}


# ---------------------------------------------------------------------------------------------
# One-step boxes shared by the variants (per arm joint, vectorised).


def _box(lim: RobotLimits, q: _Arr, v: _Arr, gq: float) -> tuple[_Arr, _Arr]:
    """Eqs. 4–6: accelerations keeping the next sample's position and velocity in the limits."""
    T = PERIOD
    lo = np.maximum.reduce([lim.a_min, (lim.v_min - v) / T, (lim.q_min - q - T * v) / gq])
    hi = np.minimum.reduce([lim.a_max, (lim.v_max - v) / T, (lim.q_max - q - T * v) / gq])
    return lo, hi


def _braking_distance(lim: RobotLimits, q: _Arr, v: _Arr) -> tuple[_Arr, _Arr]:
    """Continuous-time braking-distance bounds on the next velocity (pink's AccelerationLimit)."""
    up = np.sqrt(2.0 * -lim.a_min * np.maximum(lim.q_max - q, 0.0))
    down = np.sqrt(2.0 * lim.a_max * np.maximum(q - lim.q_min, 0.0))
    return (-down - v) / PERIOD, (up - v) / PERIOD


def _brake(lim: RobotLimits, v: _Arr) -> _Arr:
    """Fallback after an infeasible step: every joint at its acceleration limit towards rest."""
    return np.asarray(np.clip(-v / PERIOD, lim.a_min, lim.a_max), dtype=float)


class _Clock:
    """Per-step wall time and infeasibility flags of a run."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self.failed: list[bool] = []

    @contextmanager
    def step(self) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.times.append(time.perf_counter() - t0)


def _run(stack: str, variant: str, lim: RobotLimits, t: _Arr, q: _Arr, v: _Arr,
         clock: _Clock) -> IKRun:
    ref = reference(t)[0]
    return IKRun(stack=stack, limits=variant, t=t, q=q, v=v, q_ref=ref,
                 infeasible=np.array(clock.failed, dtype=bool),
                 step_s=np.array(clock.times, dtype=float), scheme=SCHEME[stack],
                 limits_lo=np.stack([lim.q_min, lim.v_min, lim.a_min]),
                 limits_hi=np.stack([lim.q_max, lim.v_max, lim.a_max]))


# ---------------------------------------------------------------------------------------------
# The acceleration-level QP.


def _qp_rows(variant: str, lim: RobotLimits, bounds: StepBounds, q: _Arr, v: _Arr
             ) -> tuple[_Arr, _Arr]:
    if variant == "viability":
        return bounds.acceleration_box(np.r_[q, v])
    lo, hi = _box(lim, q, v, 0.5 * PERIOD**2)
    if variant == "own":
        b_lo, b_hi = _braking_distance(lim, q, v)
        lo, hi = np.maximum(lo, b_lo), np.minimum(hi, b_hi)
    return lo, hi


def _run_qp(variant: str, steps: int) -> IKRun:
    import qpsolvers

    rc = panda_constraints("acceleration")
    lim = rc.description.robot_limits()
    bounds = StepBounds(rc.polygons, lim, PERIOD, integration="acceleration")
    T, eye = PERIOD, np.eye(7)
    G = np.vstack([eye, -eye])
    t = _times(steps)
    q_ref, v_ref, a_ref = reference(t)
    q, v = np.zeros((steps + 1, 7)), np.zeros((steps + 1, 7))
    q[0] = Q0
    clock = _Clock()
    for k in range(steps):
        with clock.step():
            u_des = a_ref[k] + KD * (v_ref[k] - v[k]) + KP * (q_ref[k] - q[k])
            lo, hi = _qp_rows(variant, lim, bounds, q[k], v[k])
            u = qpsolvers.solve_qp(eye, -u_des, G, np.r_[hi, -lo], solver=SOLVER,
                                   **SOLVER_OPTIONS)
            if variant == "viability" and u is not None:  # onto the certified box
                u = bounds.project_acceleration(np.r_[q[k], v[k]], u)[0]
        clock.failed.append(u is None)
        u = _brake(lim, v[k]) if u is None else u
        q[k + 1] = q[k] + T * v[k] + 0.5 * T**2 * u
        v[k + 1] = v[k] + T * u
    return _run("qp", variant, lim, t, q, v, clock)


# ---------------------------------------------------------------------------------------------
# pink and mink: the box limit (Eqs. 4–6, velocity scheme) in each stack's Limit form.


def run_stack(stack: str, variant: str, steps: int = STEPS) -> IKRun:
    """One run of ``stack`` with ``variant`` limits for ``steps`` periods."""
    if stack == "qp":
        return _run_qp(variant, steps)
    from viability.lab.demos.ik_velocity import run_velocity_stack  # it imports this module

    return run_velocity_stack(stack, variant, steps)


# ---------------------------------------------------------------------------------------------
# The whole demo.


@dataclass(frozen=True, eq=False)
class IKDemo:
    """All runs of the demo.

    Attributes:
        runs: One :class:`IKRun` per (stack, limits) pair run.
        skipped: Stack -> why it was not run (its package missing).
        quick: Whether the short run was used.
    """

    runs: tuple[IKRun, ...]
    skipped: dict[str, str] = field(default_factory=dict)
    quick: bool = False

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``{"runs": [...], "skipped", "period", "joint", "steps", "quick"}``."""
        steps = len(self.runs[0].infeasible) if self.runs else 0
        return {"runs": [r.metrics() for r in self.runs], "skipped": dict(self.skipped),
                "period": PERIOD, "joint": LIMITED, "steps": steps, "quick": self.quick,
                "units": {"max_violation": "rad", "limit_clearance": "rad", "rms_error": "rad",
                          "step_median_s": "s",
                          "max_velocity_excess": "rad/s",
                          "max_acceleration_excess": "rad/s^2"}}


#: Packages each stack's runs import (DAQP is the QP solver of all three).
_NEEDS = {"pink": ("pink", "pinocchio", "daqp"), "mink": ("mink", "mujoco", "daqp"),
          "qp": ("qpsolvers", "daqp")}


def _missing(stack: str) -> str | None:
    import importlib.util

    gone = [m for m in _NEEDS[stack] if importlib.util.find_spec(m) is None]
    extra = "qp,mpc" if stack == "qp" else stack
    return f"needs {', '.join(gone)}: pip install 'viability[{extra}]'" if gone else None


def run_demo(quick: bool = False, stacks: Sequence[str] = STACKS,
             progress: Callable[[str], None] | None = None) -> IKDemo:
    """Run every (stack, limits) pair; a stack whose package is missing is skipped, with why."""
    panda_urdf()
    steps = QUICK_STEPS if quick else STEPS
    runs, skipped = [], {}
    for stack in stacks:
        why = _missing(stack)
        if why is not None:
            skipped[stack] = why
            continue
        for variant in VARIANTS:
            if progress is not None:
                progress(f"{stack} / {variant}")
            runs.append(run_stack(stack, variant, steps))
    return IKDemo(runs=tuple(runs), skipped=skipped, quick=quick)


def format_table(demo: IKDemo) -> str:
    """The demo's table: one row per run, violations in mrad, step time in µs."""
    head = (f"{'stack':<6} {'limits':<10} {'infeasible':>10} {'overshoot':>10} "
            f"{'|u| excess':>11} {'rms error':>10} {'step':>8}")
    lines = [head, f"{'':<6} {'':<10} {'steps':>10} {'[mrad]':>10} {'[rad/s^2]':>11} "
             f"{'[mrad]':>10} {'[us]':>8}", "-" * len(head)]
    for r in demo.runs:
        m = r.metrics()
        lines.append(f"{m['stack']:<6} {m['limits']:<10} {m['infeasible_steps']:>10d} "
                     f"{m['max_violation'] * 1e3:>10.3f} {m['max_acceleration_excess']:>11.3g} "
                     f"{m['rms_error'] * 1e3:>10.1f} {m['step_median_s'] * 1e6:>8.0f}")
    lines += [f"skipped {s}: {why}" for s, why in demo.skipped.items()]
    return "\n".join(lines)
