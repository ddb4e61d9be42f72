r"""The parallel-simulation demo: thousands of robots, one policy, four ways to legal actions.

``viability demo rl`` steps ``N`` environments of one arm (the Franka Panda of
``example-robot-data`` with Franka's datasheet accelerations, or the UR10 this package ships
with the paper's limits) for ``K`` steps at ``T = 8 ms``, driven by a policy that does not
know the limits, and lets a filter make each action legal before the simulator applies it.

**The simulator.** Every joint is the double integrator the certificate is for, stepped in
float64 on the whole batch at once (numpy): with acceleration actions (``integration=
"acceleration"``) ``q⁺ = q + T q̇ + T²/2 u``, ``q̇⁺ = q̇ + T u``; with velocity actions and
position-delta actions (``"velocity"``: the command is the next velocity ``v⁺``, or
``Δq = T v⁺``) ``q⁺ = q + T v⁺``, ``q̇⁺ = v⁺``. No contact, gravity or actuator model: this
demo measures what the filters do to the limits, not a robot's dynamics.

**The policies** (:data:`POLICIES`), both ignorant of the limits, commanding up to 1.5 times the
acceleration limits (acceleration actions) or the velocity limits (velocity actions):

* ``random``: per joint, a command drawn uniformly in ``±1.5`` times the limit, held for 1 to
  50 steps (drawn) before the next draw;
* ``adversarial``: per joint, ``1.5`` times the limit towards the *nearest* position limit
  (the one ``q`` is closer to), switching on 2 % of the steps (drawn) to the other limit and
  back, so that joints arrive at their limits at full speed and keep pushing.

Every filter is run on the same policy with the same random draws (one generator per run
from the same seed): the random policy's actions are then identical across filters, and the
adversarial policy's differ only where the states differ.

**The filters** (:data:`FILTERS`):

* ``viability``: :class:`~viability.certify.batch.BatchStepBounds` ``.project_acceleration``
  (``.project_velocity``, ``.project_position_delta``): each action clipped to its certified
  box, the braking law where the box is empty;
* ``clip``: the action clipped to its range, ``clip(u, a_min, a_max)`` (acceleration
  actions) or ``clip(v⁺, v_min, v_max)`` (velocity actions; position deltas:
  ``clip(Δq, T v_min, T v_max)``) — what RL environments do with an action space's bounds;
* ``box``: the one-step box (the paper's Eqs. 4–6): the action clipped so that the next
  sample's position and velocity, and the acceleration, are within their limits
  (``[max(a_min, (v_min - q̇)/T, (q_min - q - T q̇)/g), min(...)]`` with ``g = T²/2`` or
  ``T²``; for velocity actions ``v⁺ ∈ [max(v_min, (q_min - q)/T), min(v_max, (q_max - q)/T)]``
  — the velocity and configuration limits of velocity-level IK stacks). Where it is empty
  (the joint cannot stop in time), ``min(max(u, lo), hi)`` is its end towards the range, and
  for acceleration actions it is then clipped to ``[a_min, a_max]``: the joint brakes as hard
  as its limits allow (and, outside its range, accelerates back into it);
* ``clamp``: ``clip``, then the simulator's state clamped after the step, ``q̇⁺`` to
  ``[v_min, v_max]`` and ``q⁺`` to ``[q_min, q_max]`` (a joint range enforced by the
  simulator, a hard stop). Its violations are counted *before* the clamp: a clamped joint is
  one that hit its stop.

**What is counted** (per filter; ``joint-steps`` = environments × steps × joints):

* ``violations``: joint-steps whose applied input or next state broke a limit by any amount
  (``> 0``): the acceleration outside ``[a_min, a_max]`` (for velocity actions
  ``(v⁺ - q̇)/T``, within a relative ``1e-12`` of the limit for the round-off of that
  quotient: :data:`ACCEL_ROUNDOFF`), the next velocity outside ``[v_min, v_max]``, the position
  outside ``[q_min, q_max]`` at the next sample or between the samples (the parabola's
  extremum; the position is affine between samples with velocity actions);
* ``outside_steps``: joint-steps after which the joint's state is outside its certified set
  (:meth:`~viability.certify.batch.BatchStepBounds.inside` False);
* ``mean_action_change``: the mean over environment-steps of ``max |applied - wished|`` over
  the joints [rad/s² or rad/s or rad];
* ``step_s``: the median wall time of the filter's step on the whole batch [s] (the filter
  alone, not the simulator or the counting).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.certify.batch import BatchStepBounds
from viability.certify.scheme import position_gain
from viability.limits import RobotLimits

__all__ = ["ACCEL_ROUNDOFF", "ACTIONS", "FILTERS", "KINDS", "OVERDRIVE", "PERIOD", "POLICIES",
           "ROBOTS", "RLDemo", "RLRun", "robot_sets", "run_demo"]

#: Sampling period [s].
PERIOD = 0.008
#: Robots, policies, action kinds and filters of the demo.
ROBOTS: tuple[str, ...] = ("panda", "ur10")
POLICIES: tuple[str, ...] = ("random", "adversarial")
ACTIONS: tuple[str, ...] = ("acceleration", "velocity", "position_delta")
FILTERS: tuple[str, ...] = ("viability", "clip", "box", "clamp")
#: The kinds of limit a violation is counted against.
KINDS: tuple[str, ...] = ("position", "velocity", "acceleration")
#: The policies command up to this many times the limits.
OVERDRIVE = 1.5
#: Relative slack on the acceleration ``(v⁺ - q̇)/T`` implied by a velocity action: the
#: quotient's round-off, not a physical excess.
ACCEL_ROUNDOFF = 1e-12
#: Share of steps on which an adversarial joint switches the limit it pushes towards.
SWITCH = 0.02
#: Joint whose trajectory the run records (for the plot), per robot: the Panda's joint 4,
#: the UR10's elbow.
TRACE_JOINT = {"panda": 3, "ur10": 2}

_Arr = NDArray[np.float64]


def robot_sets(robot: str, integration: str) -> tuple[list[Any], RobotLimits]:
    """The certified sets (``h = 4``, :data:`PERIOD`) and limits of ``robot``.

    Args:
        robot: ``"panda"`` (example-robot-data's URDF with Franka's accelerations) or
            ``"ur10"`` (shipped in this package, the paper's limits).
        integration: ``"acceleration"`` or ``"velocity"``.

    Raises:
        DescriptionError: ``"panda"`` without example-robot-data.
    """
    if robot == "panda":
        from viability.lab.demos.ik import panda_constraints

        rc = panda_constraints(integration)
    else:
        from viability.io import example_path, robot_constraints

        rc = robot_constraints(example_path("ur10"), example_path("ur10", "limits"), sides=4,
                               period=PERIOD, integration=integration)
    return list(rc.polygons), rc.limits


@dataclass(frozen=True, eq=False)
class RLRun:
    """One filter's run over the whole batch.

    Attributes:
        filter: One of :data:`FILTERS`.
        violations: Joint-steps that broke a limit (module docstring).
        outside_steps: Joint-steps that ended outside the certified set.
        envs_violating: Environments with at least one violation.
        violations_by: Joint-steps over each kind of limit (:data:`KINDS`; a joint-step may
            break several).
        max_excess: The largest excess over each kind of limit [rad, rad/s, rad/s²]
            (0 when none).
        mean_action_change: Mean of ``max |applied - wished|`` over the joints, per
            environment-step [action units].
        step_s: Median wall time of the filter's step on the batch [s].
        trace_q: Positions [rad] of the traced joint of environment 0, shape (K + 1,).
        trace_v: Its velocities [rad/s], shape (K + 1,).
    """

    filter: str
    violations: int
    outside_steps: int
    envs_violating: int
    violations_by: dict[str, int]
    max_excess: dict[str, float]
    mean_action_change: float
    step_s: float
    trace_q: _Arr = field(repr=False)
    trace_v: _Arr = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """The JSON entry (the trace left out)."""
        return {"filter": self.filter, "violations": self.violations,
                "outside_steps": self.outside_steps, "envs_violating": self.envs_violating,
                "violations_by": dict(self.violations_by),
                "max_excess": dict(self.max_excess), "mean_action_change": self.mean_action_change,
                "step_s": self.step_s}


@dataclass(frozen=True, eq=False)
class RLDemo:
    """The demo's result: one :class:`RLRun` per filter, and the setting."""

    robot: str
    policy: str
    action: str
    envs: int
    steps: int
    seed: int
    joints: tuple[str, ...]
    limits: RobotLimits
    runs: tuple[RLRun, ...]

    def to_dict(self) -> dict[str, Any]:
        """The JSON document of ``viability demo rl --json`` (machine and date added)."""
        from viability.lab.bench.machine import machine_info, utc_now

        integration = "acceleration" if self.action == "acceleration" else "velocity"
        return {"runs": [r.to_dict() for r in self.runs], "robot": self.robot,
                "policy": self.policy, "action": self.action, "envs": self.envs,
                "steps": self.steps, "seed": self.seed, "period_s": PERIOD,
                "joints": list(self.joints), "joint_steps": self.envs * self.steps
                * len(self.joints), "sim": f"double integrator, integration={integration!r}",
                "trace_joint": self.joints[TRACE_JOINT[self.robot]],
                "machine": machine_info(), "date": utc_now()}


class _Policy:
    """The batch's policy (module docstring): wished actions (N, n) from the states."""

    def __init__(self, kind: str, scale: _Arr, mid: _Arr, shape: tuple[int, int],
                 rng: np.random.Generator) -> None:
        self.kind, self.scale, self.mid, self.rng = kind, scale, mid, rng
        self.hold = np.zeros(shape, dtype=np.int64)
        self.command = np.zeros(shape)
        self.flipped = np.zeros(shape, dtype=bool)

    def __call__(self, q: _Arr) -> _Arr:
        rng = self.rng
        if self.kind == "random":
            fresh = self.hold <= 0
            draw = rng.uniform(-OVERDRIVE, OVERDRIVE, self.command.shape) * self.scale
            self.command = np.where(fresh, draw, self.command)
            self.hold = np.where(fresh, rng.integers(1, 51, self.hold.shape), self.hold) - 1
            return self.command
        self.flipped ^= rng.uniform(size=self.flipped.shape) < SWITCH
        toward = np.where(q >= self.mid, 1.0, -1.0)
        return np.asarray(np.where(self.flipped, -toward, toward) * OVERDRIVE * self.scale)


def _excess(lim: RobotLimits, q: _Arr, v: _Arr, u: _Arr, q1: _Arr, v1: _Arr,
            integration: str, a_slack: float) -> tuple[_Arr, _Arr, _Arr]:
    """Each joint-step's excess over the position, velocity and acceleration limits (N, n).

    0 or less where a limit holds; [rad], [rad/s], [rad/s²].
    """
    a_hi, a_lo = lim.a_max * (1 + a_slack), lim.a_min * (1 + a_slack)
    top, bottom = np.maximum(q, q1), np.minimum(q, q1)
    if integration == "acceleration":
        with np.errstate(divide="ignore", invalid="ignore"):
            ts = np.clip(-v / u, 0.0, PERIOD)
        ts = np.where(np.isfinite(ts), ts, 0.0)
        peak = q + ts * v + 0.5 * ts * ts * u
        top, bottom = np.maximum(top, peak), np.minimum(bottom, peak)
    return (np.maximum(top - lim.q_max, lim.q_min - bottom),
            np.maximum(v1 - lim.v_max, lim.v_min - v1), np.maximum(u - a_hi, a_lo - u))


def _baselines(lim: RobotLimits, action: str) -> dict[str, Callable[[_Arr, _Arr, _Arr], _Arr]]:
    """``clip`` and ``box`` as functions ``(q, v, wish) -> applied`` in the action's units."""
    T = PERIOD

    if action == "acceleration":
        g = position_gain(T, "acceleration")

        def clip(q: _Arr, v: _Arr, w: _Arr) -> _Arr:
            return np.asarray(np.clip(w, lim.a_min, lim.a_max))

        def box(q: _Arr, v: _Arr, w: _Arr) -> _Arr:
            lo = np.maximum.reduce([np.broadcast_to(lim.a_min, q.shape), (lim.v_min - v) / T,
                                    (lim.q_min - q - T * v) / g])
            hi = np.minimum.reduce([np.broadcast_to(lim.a_max, q.shape), (lim.v_max - v) / T,
                                    (lim.q_max - q - T * v) / g])
            return np.asarray(np.clip(np.minimum(np.maximum(w, lo), hi), lim.a_min, lim.a_max))

        return {"clip": clip, "box": box}
    k = T if action == "position_delta" else 1.0

    def vclip(q: _Arr, v: _Arr, w: _Arr) -> _Arr:
        return np.asarray(np.clip(w, k * lim.v_min, k * lim.v_max))

    def vbox(q: _Arr, v: _Arr, w: _Arr) -> _Arr:
        lo = k * np.maximum(lim.v_min, (lim.q_min - q) / T)
        hi = k * np.minimum(lim.v_max, (lim.q_max - q) / T)
        return np.asarray(np.minimum(np.maximum(w, lo), hi))

    return {"clip": vclip, "box": vbox}


def _run(name: str, bb: BatchStepBounds, lim: RobotLimits, robot: str, policy: str,
         action: str, envs: int, steps: int, seed: int) -> RLRun:
    """One filter's run (module docstring)."""
    T, n = PERIOD, bb.n
    integration = bb.integration
    rng = np.random.default_rng(seed)
    # Starts: at rest, uniformly in the middle 80 % of each range (inside every set).
    mid = 0.5 * (lim.q_min + lim.q_max)
    q = mid + 0.4 * (lim.q_max - lim.q_min) * rng.uniform(-1.0, 1.0, (envs, n))
    v = np.zeros((envs, n))
    scale = lim.a_max if action == "acceleration" else lim.v_max
    if action == "position_delta":
        scale = T * scale
    pol = _Policy(policy, np.asarray(scale, dtype=float), mid, (envs, n), rng)
    project = {"acceleration": bb.project_acceleration, "velocity": bb.project_velocity,
               "position_delta": bb.project_position_delta}[action]
    base = _baselines(lim, action)
    j = TRACE_JOINT[robot]
    tq, tv = np.empty(steps + 1), np.empty(steps + 1)
    tq[0], tv[0] = q[0, j], v[0, j]
    bad = np.zeros((envs,), dtype=bool)
    violations = outside = 0
    change = 0.0
    by = dict.fromkeys(KINDS, 0)
    worst = dict.fromkeys(KINDS, 0.0)
    times = np.empty(steps)
    a_slack = 0.0 if action == "acceleration" else ACCEL_ROUNDOFF
    for k in range(steps):
        wish = pol(q)
        t0 = time.perf_counter()
        if name == "viability":
            applied = project(np.concatenate([q, v], axis=1), wish)[0]
        else:
            applied = base["box" if name == "box" else "clip"](q, v, wish)
        times[k] = time.perf_counter() - t0
        change += float(np.abs(applied - wish).max(axis=1).sum())
        if action == "acceleration":
            u = applied
            q1 = q + T * v + (0.5 * T * T) * u
            v1 = v + T * u
        else:
            v1 = applied / T if action == "position_delta" else applied
            u = (v1 - v) / T
            q1 = q + T * v1
        hit = np.zeros((envs, n), dtype=bool)
        for what, ex in zip(KINDS, _excess(lim, q, v, u, q1, v1, integration, a_slack),
                            strict=True):
            over = ex > 0
            by[what] += int(over.sum())
            worst[what] = max(worst[what], float(ex.max()))
            hit |= over
        violations += int(hit.sum())
        bad |= hit.any(axis=1)
        if name == "clamp":
            q1 = np.clip(q1, lim.q_min, lim.q_max)
            v1 = np.clip(v1, lim.v_min, lim.v_max)
        q, v = q1, v1
        outside += int((~bb.inside(np.concatenate([q, v], axis=1))).sum())
        tq[k + 1], tv[k + 1] = q[0, j], v[0, j]
    return RLRun(filter=name, violations=violations, outside_steps=outside,
                 envs_violating=int(bad.sum()), violations_by=by,
                 max_excess={k: max(w, 0.0) for k, w in worst.items()},
                 mean_action_change=change / (envs * steps), step_s=float(np.median(times)),
                 trace_q=tq, trace_v=tv)


def run_demo(envs: int = 4096, steps: int = 1000, robot: str = "panda",
             policy: str = "adversarial", action: str = "acceleration", seed: int = 0,
             filters: tuple[str, ...] = FILTERS,
             progress: Callable[[str], None] | None = None) -> RLDemo:
    """Run every filter of ``filters`` on ``envs`` environments for ``steps`` steps.

    Args:
        envs: Environments ``N`` (>= 1).
        steps: Steps ``K`` (>= 1).
        robot: One of :data:`ROBOTS`.
        policy: One of :data:`POLICIES`.
        action: One of :data:`ACTIONS`.
        seed: Seed of the starts and of the policy's draws (the same for every filter).
        filters: Which of :data:`FILTERS` to run, in order.
        progress: Called with each filter's name before its run.

    Raises:
        ValueError: A bad argument (naming it and the value).
        DescriptionError: ``robot="panda"`` without example-robot-data.
    """
    for what, value, allowed in (("robot", robot, ROBOTS), ("policy", policy, POLICIES),
                                 ("action", action, ACTIONS)):
        if value not in allowed:
            raise ValueError(f"{what} must be one of {', '.join(allowed)}, got {value!r}")
    for what, count in (("envs", envs), ("steps", steps)):
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise ValueError(f"{what} must be an integer >= 1, got {count!r}")
    unknown = [f for f in filters if f not in FILTERS]
    if unknown or not filters:
        raise ValueError(f"filters must be among {', '.join(FILTERS)}, got {filters!r}")
    integration = "acceleration" if action == "acceleration" else "velocity"
    sets, lim = robot_sets(robot, integration)
    bb = BatchStepBounds(sets, lim, PERIOD, integration=integration)
    runs = []
    for name in filters:
        if progress is not None:
            progress(name)
        runs.append(_run(name, bb, lim, robot, policy, action, envs, steps, seed))
    return RLDemo(robot=robot, policy=policy, action=action, envs=envs, steps=steps,
                  seed=seed, joints=tuple(lim.names or ()), limits=lim, runs=tuple(runs))


def format_table(demo: RLDemo) -> str:
    """The runs as a text table, one line per filter."""
    unit = {"acceleration": "rad/s²", "velocity": "rad/s", "position_delta": "rad"}[demo.action]
    total = demo.envs * demo.steps * len(demo.joints)
    head = (f"{demo.robot}, {demo.envs} environments x {demo.steps} steps ({total:,} "
            f"joint-steps), {demo.policy} policy, {demo.action} actions, T = {PERIOD} s\n"
            f"{'filter':<10} {'violations':>11} {'of q / v / a':>26} {'envs hit':>9} "
            f"{'outside':>10} {'change [' + unit + ']':>18} {'step [ms]':>10}")
    lines = [head]
    for r in demo.runs:
        split = " / ".join(f"{r.violations_by[k]:,}" for k in KINDS)
        lines.append(f"{r.filter:<10} {r.violations:>11,} {split:>26} {r.envs_violating:>9,} "
                     f"{r.outside_steps:>10,} "
                     f"{r.mean_action_change:>18.4g} {1e3 * r.step_s:>10.3f}")
    return "\n".join(lines)
