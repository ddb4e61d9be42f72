r"""The jerk-limited demo: a Franka Panda's seven joints tracking a reference into the limits.

**Limits** (Franka Emika Panda datasheet, :func:`panda_jerk_limits`): positions as in the
datasheet, ``q̇ ≤ (2.175 ×4, 2.61 ×3)`` rad/s, ``q̈ ≤ (15, 7.5, 10, 12.5, 15, 20, 20)`` rad/s²,
jerk ``≤ (7500, 3750, 5000, 6250, 7500, 10000, 10000)`` rad/s³, all symmetric; the
controller runs at ``T = 1`` ms.

**Reference**: the paper's Eq. 33, a straight line in joint space with a trapezoidal timing
law (:class:`~viability.lab.paper.trajectory.LineReference`), from mid-range to end points beyond
the position limits of joints 1, 4 and 6, fast enough to arrive at near-full speed.

**Variants** (:func:`run_demo`):

* ``jerk-viable``: :class:`~viability.mpc.JerkMPC` with the certified polytope on the
  terminal state (jerk input, triple integrator);
* ``second-order viable``: the library's :class:`~viability.mpc.JointSpaceMPC` (acceleration
  input held over each period, certified sampled polygons) — viable for ``q``, ``q̇``,
  ``q̈``, blind to jerk; its jerk is what the Panda's controller sees, ``Δq̈ / T``;
* ``box``: the jerk MPC with position, velocity and acceleration boxes only.

Violations are counted per (step, joint) for each of ``q``, ``q̇``, ``q̈`` *at and between
samples* (the exact extremum of the cubic/quadratic/linear piece of every period) and for the
jerk, beyond the limit by more than ``1e-9`` of the limit's span (round-off).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.errors import SetError
from viability.lab.paper.trajectory import LineReference
from viability.limits import JerkLimits, RobotLimits
from viability.mpc import JerkMPC, JerkMPCConfig, JointSpaceMPC, MPCConfig

__all__ = ["PANDA", "SCENARIOS", "VARIANTS", "DemoResult", "panda_jerk_limits", "panda_reference",
           "run_demo", "run_variant", "violations"]

Array = NDArray[np.float64]

#: Panda datasheet limits: ``(q_min, q_max, v_max, a_max, j_max)`` per joint.
PANDA: tuple[tuple[float, float, float, float, float], ...] = (
    (-2.8973, 2.8973, 2.175, 15.0, 7500.0), (-1.7628, 1.7628, 2.175, 7.5, 3750.0),
    (-2.8973, 2.8973, 2.175, 10.0, 5000.0), (-3.0718, -0.0698, 2.175, 12.5, 6250.0),
    (-2.8973, 2.8973, 2.61, 15.0, 7500.0), (-0.0175, 3.7525, 2.61, 20.0, 10000.0),
    (-2.8973, 2.8973, 2.61, 20.0, 10000.0))

#: The compared variants.
VARIANTS: tuple[str, ...] = ("jerk-viable", "second-order viable", "box")


def panda_jerk_limits() -> tuple[JerkLimits, ...]:
    """The Panda's seven joints (module docstring)."""
    return tuple(JerkLimits(q_min=lo, q_max=hi, v_min=-v, v_max=v, a_min=-a, a_max=a, j_min=-j,
                            j_max=j, name=f"panda_joint{i + 1}")
                 for i, (lo, hi, v, a, j) in enumerate(PANDA))


def panda_reference(t_end: float = 2.0) -> LineReference:
    """Eq. 33 from mid-range to beyond the limits of joints 1, 4, 6 (module docstring)."""
    lim = panda_jerk_limits()
    mid = np.array([0.5 * (li.q_min + li.q_max) for li in lim])
    span = np.array([li.q_max - li.q_min for li in lim])
    frac = np.array([0.62, 0.2, -0.3, -0.6, 0.25, 0.6, -0.35])
    return LineReference(q_start=mid, q_end=mid + frac * span, t_end=t_end, f=0.2)


def _extremes(x: Array, d: Array, T: float, order: int) -> tuple[Array, Array]:
    """Exact max and min over one period of ``q``, ``q̇``, ``q̈`` (each (n,)).

    ``x`` (n, 3) is the state at the start, ``d`` the held input: the jerk (``order`` 3) or
    the acceleration (``order`` 2, then ``x[:, 2]`` is ignored).
    """
    q, v, a = x[:, 0], x[:, 1], x[:, 2]
    if order == 2:
        a, j = d, np.zeros_like(d)
    else:
        j = d
    ts = [np.zeros_like(q), np.full_like(q, T)]
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = a * a - 2.0 * j * v
        r = np.sqrt(np.maximum(disc, 0.0))
        for root in ((-a + r) / j, (-a - r) / j, -v / a, -a / j):
            ts.append(np.where(np.isfinite(root) & (root > 0) & (root < T), root, 0.0))
    t = np.stack(ts)
    qs = q + v * t + 0.5 * a * t * t + j * t**3 / 6.0
    vs = v + a * t + 0.5 * j * t * t
    acc = a + j * t
    return (np.stack([qs.max(0), vs.max(0), acc.max(0)]),
            np.stack([qs.min(0), vs.min(0), acc.min(0)]))


def violations(lim: tuple[JerkLimits, ...], xs: Array, inputs: Array, T: float, order: int,
               a_prev0: Array | None = None) -> dict[str, int]:
    """Violations of a run (module docstring): counts per quantity.

    Args:
        lim: Per joint.
        xs: States at the samples, shape (K + 1, n, 3) (acceleration column unused for
            ``order`` 2).
        inputs: Held inputs, shape (K, n): jerks (order 3) or accelerations (order 2).
        T: Period [s].
        order: 3 (jerk input) or 2 (acceleration input).
        a_prev0: The acceleration before the first step (order 2), default zero.
    """
    lo = np.array([[li.q_min, li.v_min, li.a_min] for li in lim]).T
    hi = np.array([[li.q_max, li.v_max, li.a_max] for li in lim]).T
    span = hi - lo
    counts = {"q": 0, "qd": 0, "qdd": 0, "jerk": 0}
    for k in range(inputs.shape[0]):
        mx, mn = _extremes(xs[k], inputs[k], T, order)
        bad = (mx > hi + 1e-9 * span) | (mn < lo - 1e-9 * span)
        if order == 2:
            bad[2] = (inputs[k] > hi[2] + 1e-9 * span[2]) | (inputs[k] < lo[2] - 1e-9 * span[2])
        for name, row in zip(("q", "qd", "qdd"), bad, strict=True):
            counts[name] += int(row.sum())
    jmin = np.array([li.j_min for li in lim])
    jmax = np.array([li.j_max for li in lim])
    if order == 3:
        jerk = inputs
    else:
        prev = np.vstack([np.zeros((1, inputs.shape[1])) if a_prev0 is None else a_prev0[None],
                          inputs[:-1]])
        jerk = (inputs - prev) / T
    jspan = jmax - jmin
    counts["jerk"] = int(np.sum((jerk > jmax + 1e-9 * jspan) | (jerk < jmin - 1e-9 * jspan)))
    return counts


@dataclass(frozen=True)
class DemoResult:
    """One variant's run.

    Attributes:
        variant: Name (:data:`VARIANTS`).
        violations: Counts per quantity (``q``, ``qd``, ``qdd``, ``jerk``) over (step, joint).
        infeasible_steps: Steps at which some QP was reported infeasible.
        fallback_steps: Steps at which some joint used its braking law (or the stop latch).
        rms_error: RMS position error against the reference [rad], over all joints.
        max_jerk_ratio: Largest ``|jerk| / jerk limit`` over the run.
        setup_s: Construction time [s].
        step_mean_s: Mean control-step time [s].
        step_max_s: Largest control-step time [s].
        steps: Number of steps.
    """

    variant: str
    violations: dict[str, int]
    infeasible_steps: int
    fallback_steps: int
    rms_error: float
    max_jerk_ratio: float
    setup_s: float
    step_mean_s: float
    step_max_s: float
    steps: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return dict(self.__dict__)


#: Reference scenarios: Eq. 33's ramp, or a step to its end point at ``t = 0``.
SCENARIOS: tuple[str, ...] = ("ramp", "step")


def _desired(ref: LineReference, t: Array, scenario: str) -> Array:
    if scenario == "step":
        return np.broadcast_to(ref.q_end, (len(t), ref.q_end.size)).copy()
    return np.asarray(ref(t)[0], dtype=float)


def run_variant(variant: str, t_end: float = 2.0, duration: float = 2.6, period: float = 0.001,
                horizon: int = 20, sides: int = 3, rings: int = 1,
                scenario: str = "ramp") -> DemoResult:
    """Simulate one variant (module docstring) for ``duration`` [s].

    Args:
        variant: One of :data:`VARIANTS`.
        t_end: Duration of the reference's line [s].
        duration: Simulated time [s].
        period: ``T`` [s].
        horizon: ``N``.
        sides: Polytope (and second-order polygon) parameter.
        rings: Polytope parameter.
        scenario: ``"ramp"`` (Eq. 33) or ``"step"`` (the end point from ``t = 0``: a new
            goal beyond the limits, as an online re-plan would give).
    """
    if variant not in VARIANTS:
        raise SetError(f"variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
    if scenario not in SCENARIOS:
        raise SetError(f"scenario must be one of {', '.join(SCENARIOS)}, got {scenario!r}")
    lim = panda_jerk_limits()
    ref = panda_reference(t_end)
    des = _desired(ref, period * np.arange(1, round(duration / period) + horizon + 1,
                                           dtype=float), scenario)
    K = round(duration / period)
    tr = _Trace.start(ref.q_start, K, len(lim))
    if variant == "second-order viable":
        _run_second_order(lim, des, tr, period, horizon)
        order = 2
    else:
        mode = "polytope" if variant == "jerk-viable" else "box"
        _run_jerk(lim, des, tr, period, horizon, mode, sides, rings)
        order = 3
    return _result(variant, lim, des, tr, period, order)


@dataclass
class _Trace:
    """A run's states (K + 1, n, 3), inputs (K, n), step times (K,) and counts."""

    xs: Array
    inputs: Array
    times: Array
    infeasible: int = 0
    fallback: int = 0
    setup: float = 0.0

    @classmethod
    def start(cls, q0: Array, K: int, n: int) -> _Trace:
        """At rest at ``q0``, for ``K`` steps of ``n`` joints."""
        xs = np.zeros((K + 1, n, 3))
        xs[0, :, 0] = q0
        return cls(xs=xs, inputs=np.zeros((K, n)), times=np.zeros(K))


def _run_second_order(lim: tuple[JerkLimits, ...], des: Array, tr: _Trace, T: float,
                      N: int) -> None:
    """The acceleration-input MPC with ``h = 4`` polygons, on the jerk limits' first six."""
    t0 = time.perf_counter()
    rl = RobotLimits.from_joints([li.joint for li in lim])
    mpc2 = JointSpaceMPC(rl, MPCConfig(period=T, horizon=N, position_mode="polygon", sides=4))
    tr.setup = time.perf_counter() - t0
    x = tr.xs[0].copy()
    for k in range(len(tr.times)):
        res = mpc2.step(np.concatenate([x[:, 0], x[:, 1]]), des[k:k + N])
        u = res.u
        tr.times[k] = res.step_time_s
        tr.infeasible += int(res.infeasible)
        tr.fallback += int(res.fallback)
        tr.inputs[k] = u
        x = np.stack([x[:, 0] + T * x[:, 1] + 0.5 * T * T * u, x[:, 1] + T * u, u], axis=1)
        tr.xs[k + 1] = x


def _run_jerk(lim: tuple[JerkLimits, ...], des: Array, tr: _Trace, T: float, N: int,
              mode: str, sides: int, rings: int) -> None:
    """The jerk-input MPC in ``mode`` (``polytope`` or ``box``)."""
    t0 = time.perf_counter()
    mpc3 = JerkMPC(lim, JerkMPCConfig(period=T, horizon=N, mode=mode, sides=sides, rings=rings))
    tr.setup = time.perf_counter() - t0
    x = tr.xs[0].copy()
    for k in range(len(tr.times)):
        res3 = mpc3.step(x, des[k:k + N])
        j = res3.j
        tr.times[k] = res3.step_time_s
        tr.infeasible += int(res3.infeasible)
        tr.fallback += int(res3.status != "solved")
        tr.inputs[k] = j
        q, v, a = x[:, 0], x[:, 1], x[:, 2]
        x = np.stack([q + T * v + 0.5 * T * T * a + T**3 / 6.0 * j,
                      v + T * a + 0.5 * T * T * j, a + T * j], axis=1)
        tr.xs[k + 1] = x


def _result(variant: str, lim: tuple[JerkLimits, ...], des: Array, tr: _Trace, T: float,
            order: int) -> DemoResult:
    """Violations, tracking error and jerk ratio of a finished run."""
    K, n = tr.inputs.shape
    viol = violations(lim, tr.xs, tr.inputs, T, order)
    q_des = des[:K]
    rms = float(np.sqrt(np.mean((tr.xs[1:, :, 0] - q_des) ** 2)))
    jmax = np.array([li.j_max for li in lim])
    if order == 3:
        jerk = tr.inputs
    else:
        jerk = np.diff(np.vstack([np.zeros((1, n)), tr.inputs]), axis=0) / T
    return DemoResult(variant=variant, violations=viol, infeasible_steps=tr.infeasible,
                      fallback_steps=tr.fallback, rms_error=rms,
                      max_jerk_ratio=float(np.max(np.abs(jerk) / jmax)), setup_s=tr.setup,
                      step_mean_s=float(tr.times.mean()), step_max_s=float(tr.times.max()),
                      steps=K)


def run_demo(**kwargs: Any) -> list[DemoResult]:
    """Every variant of :data:`VARIANTS` (keyword arguments go to :func:`run_variant`)."""
    return [run_variant(v, **kwargs) for v in VARIANTS]
