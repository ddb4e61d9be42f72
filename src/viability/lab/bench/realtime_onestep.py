r"""The compiled one-step core at 1 kHz: StepBounds for the Panda, the jerk MPC's step.

Two figures, each beside the Python path measured in the same run, interleaved:

* **one-step bounds** (``onestep7_s``): one :meth:`StepBounds.acceleration_box
  <viability.certify.StepBounds.acceleration_box>` of the Panda's seven arm joints (``h = 4``,
  ``T = 8 ms``, :func:`viability.lab.demos.ik.panda_constraints`) from one stacked state, on
  the compiled core and on the Python path (the same object's reference method), batches of
  both alternating on the same states inside the certified sets; the median over batches of
  the mean time per call. ``checked`` counts the states on which the two boxes are equal
  (``==``, every end);
* **jerk interval** (``jerk.interval7_s``): :meth:`JerkStepBounds.interval
  <viability.jerk.JerkStepBounds.interval>` of the Panda's seven joints from one state inside
  the polytopes, compiled and Python, interleaved as above;
* **jerk MPC** (``jerk``): :class:`~viability.mpc.JerkMPC` on the Panda's seven joints
  (:func:`viability.lab.demos.jerk.panda_jerk_limits`, ``T = 1 ms``, ``N = 20``, polytopes
  ``(3, 1)``) in the demo's closed loop (the ramp into the limits, and a step to its end point),
  one controller on the compiled core and one on the Python path (``VIABILITY_CORE=python``
  at its construction), both stepped at every state of the compiled one's run, in alternating
  order; wall time around each ``step`` call after construction (its warm-up included in the
  construction). ``first_s`` is the first step after construction; ``first_hot_s`` that
  step after :meth:`~viability.mpc.JerkMPC.warm_up` at its state and reference; the
  construction times (``construct_s``: with the polytopes; ``construct_given_polytopes_s``).

``jerk.control``: a fixed workload of about 400 µs (the same small matrix products every
time), timed after every pair of steps of the ramp: what the machine's scheduler adds to any
step of that length (on a shared machine the p99 and worst step are its, not the
controller's).

BLAS on one thread, the garbage collector paused while timing (as :mod:`timeit` does).
"""

from __future__ import annotations

import gc
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.lab.bench.blas import limit_blas_threads, set_blas_threads
from viability.lab.bench.machine import machine_info

__all__ = ["ONESTEP_TARGET_S", "format_realtime_onestep", "run_realtime_onestep"]

#: Targets: one-step bounds of 7 joints; the jerk MPC's p99 and worst step at T = 1 ms [s].
ONESTEP_TARGET_S, JERK_P99_TARGET_S, JERK_MAX_TARGET_S = 5e-6, 250e-6, 500e-6
#: Length of the control workload timed beside every jerk MPC step [s].
CONTROL_S = 400e-6

_Arr = NDArray[np.float64]


def _interleaved(candidates: dict[str, Callable[[_Arr], Any]], states: list[_Arr],
                 number: int, repeat: int) -> dict[str, float]:
    """Median over ``repeat`` rounds of the mean time per call [s]; rounds alternate all."""
    times: dict[str, list[float]] = {k: [] for k in candidates}
    m = len(states)
    names = list(candidates)
    for r in range(repeat):
        batch = [states[(r * number + i) % m] for i in range(number)]
        for name in names if r % 2 == 0 else names[::-1]:
            fn = candidates[name]
            t0 = time.perf_counter()
            for x in batch:
                fn(x)
            times[name].append((time.perf_counter() - t0) / number)
    return {k: float(np.median(v)) for k, v in times.items()}


def bench_onestep7(quick: bool) -> dict[str, Any]:
    """``onestep7_s`` and its Python twin (module docstring)."""
    from viability.certify import StepBounds
    from viability.lab.demos.ik import PERIOD, panda_constraints

    rc = panda_constraints("acceleration")
    lim = rc.description.robot_limits()
    t0 = time.perf_counter()
    sb = StepBounds(rc.polygons, lim, PERIOD)
    construct = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    states: list[_Arr] = []
    while len(states) < (64 if quick else 256):
        x = np.r_[rng.uniform(lim.q_min, lim.q_max), rng.uniform(lim.v_min, lim.v_max)]
        if sb.inside(x).all():
            states.append(x)
    checked = sum(all(bool(np.array_equal(a, b)) for a, b in zip(
        sb.acceleration_box(x), sb._acceleration_box(x), strict=True)) for x in states)
    number, repeat = (200, 9) if quick else (1000, 31)
    med = _interleaved({"compiled": sb.acceleration_box, "python": sb._acceleration_box,
                        "compiled_velocity_box": sb.velocity_box,
                        "compiled_braking": sb.braking, "compiled_inside": sb.inside},
                       states, number, repeat)
    return {"onestep7_s": med["compiled"], "onestep7_python_s": med["python"],
            "onestep7_ratio": med["python"] / med["compiled"],
            "onestep7_other_s": {k: v for k, v in med.items() if k.startswith("compiled_")},
            "onestep7_compiled": sb.compiled, "onestep7_construct_s": construct,
            "onestep7_checked": f"{checked}/{len(states)}",
            "onestep7_met": med["compiled"] <= ONESTEP_TARGET_S}


def _stats(t: _Arr) -> dict[str, float]:
    return {"median_s": float(np.median(t)), "p99_s": float(np.percentile(t, 99)),
            "max_s": float(t.max())}


def _jerk_run(scenario: str, steps: int, polys: Any, fast_cfg: Any) -> dict[str, Any]:
    """One closed loop of the demo: the compiled and the Python controller side by side."""
    from viability.lab.demos.jerk import _desired, panda_jerk_limits, panda_reference
    from viability.mpc import JerkMPC, JerkMPCConfig

    lim, T, N = panda_jerk_limits(), fast_cfg.period, fast_cfg.horizon
    ref = panda_reference(2.0)
    des = _desired(ref, T * np.arange(1, steps + N + 1, dtype=float), scenario)
    cfg = JerkMPCConfig(period=T, horizon=N, sides=fast_cfg.sides, rings=fast_cfg.rings,
                        polytopes=polys)
    t0 = time.perf_counter()
    fast = JerkMPC(lim, cfg)
    construct_given = time.perf_counter() - t0
    saved = os.environ.get("VIABILITY_CORE")
    os.environ["VIABILITY_CORE"] = "python"
    try:
        slow = JerkMPC(lim, cfg)
    finally:
        if saved is None:
            del os.environ["VIABILITY_CORE"]
        else:
            os.environ["VIABILITY_CORE"] = saved
    hot = JerkMPC(lim, cfg)
    x = np.zeros((len(lim), 3))
    x[:, 0] = ref.q_start
    hot.warm_up(x, des[:N])
    t0 = time.perf_counter()
    hot.step(x, des[:N])
    first_hot = time.perf_counter() - t0
    work = _fixed_work(CONTROL_S)
    tf, ts, tc = np.empty(steps), np.empty(steps), np.empty(steps)
    iters = np.empty(steps, dtype=int)
    not_solved = same = 0
    for k in range(steps):
        r = des[k:k + N]
        order = (fast, slow) if k % 2 == 0 else (slow, fast)
        out = {}
        for mpc in order:
            t0 = time.perf_counter()
            res = mpc.step(x, r)
            dt = time.perf_counter() - t0
            out[id(mpc)] = res
            (tf if mpc is fast else ts)[k] = dt
        t0 = time.perf_counter()
        work()
        tc[k] = time.perf_counter() - t0
        rf, rs = out[id(fast)], out[id(slow)]
        iters[k] = rf.iterations
        not_solved += int(rf.status != "solved")
        same += int(np.array_equal(rf.j, rs.j))
        j = rf.j
        q, v, a = x[:, 0], x[:, 1], x[:, 2]
        x = np.stack([q + T * v + 0.5 * T * T * a + T**3 / 6.0 * j,
                      v + T * a + 0.5 * T * T * j, a + T * j], axis=1)
    py = _stats(ts)
    return {"scenario": scenario, "steps": steps, **_stats(tf),
            **{f"python_{k}": v for k, v in py.items()},
            "median_ratio": float(np.median(tf)) / py["median_s"],
            "first_s": float(tf[0]), "python_first_s": float(ts[0]), "first_hot_s": first_hot,
            "first_iterations": int(iters[0]), "iterations_p99": float(np.percentile(iters, 99)),
            "iterations_max": int(iters.max()), "not_solved_steps": not_solved,
            "same_jerks_steps": same, "construct_given_polytopes_s": construct_given,
            "control": _stats(tc), "python_steps": fast.python_steps,
            "core": fast.core,
            "compiled": bool(fast.bounds is not None and fast.bounds.compiled),
            "python_compiled": bool(slow.bounds is not None and slow.bounds.compiled)}


def _jerk_interval7(polys: Any, period: float, quick: bool) -> dict[str, Any]:
    """The Panda's seven jerk intervals from one state, compiled and Python, interleaved."""
    from viability.jerk import JerkStepBounds

    bounds = JerkStepBounds(polys, period)
    rng = np.random.default_rng(1)
    # states inside each polytope: random convex combinations of its vertices
    states = [np.stack([rng.dirichlet(np.ones(len(P.vertices)) * 0.2) @ P.vertices
                        for P in polys]) for _ in range(64)]
    number, repeat = (100, 9) if quick else (400, 21)
    med = _interleaved({"compiled": bounds.interval, "python": bounds._interval}, states,
                       number, repeat)
    same = sum(all(bool(np.array_equal(a, b)) for a, b in zip(
        bounds.interval(x), bounds._interval(x), strict=True)) for x in states)
    return {"interval7_s": med["compiled"], "interval7_python_s": med["python"],
            "interval7_checked": f"{same}/{len(states)}"}


def _fixed_work(seconds: float) -> Callable[[], None]:
    """A fixed workload of about ``seconds``: the same small matrix products every call."""
    a = np.random.default_rng(2).random((50, 50))

    def one() -> None:
        float((a @ a[:, 0]).sum())

    per = []
    for _ in range(7):  # the median of 7 batches: one preempted batch does not count
        t0 = time.perf_counter()
        for _ in range(100):
            one()
        per.append((time.perf_counter() - t0) / 100)
    reps = max(1, round(seconds / float(np.median(per))))

    def work() -> None:
        for _ in range(reps):
            one()

    return work


def bench_jerk_mpc(quick: bool) -> dict[str, Any]:
    """The ``jerk`` part (module docstring): the ramp's figures first, the step's beside."""
    from viability.jerk import sampled_polytope
    from viability.lab.demos.jerk import panda_jerk_limits
    from viability.mpc import JerkMPC, JerkMPCConfig

    cfg = JerkMPCConfig(period=0.001, horizon=20, sides=3, rings=1)
    t0 = time.perf_counter()
    polys = [sampled_polytope(li, cfg.sides, cfg.rings, cfg.period, tol=cfg.tol)
             for li in panda_jerk_limits()]
    JerkMPC(panda_jerk_limits(), JerkMPCConfig(period=cfg.period, horizon=cfg.horizon,
                                               polytopes=polys))
    construct = time.perf_counter() - t0
    interval = _jerk_interval7(polys, cfg.period, quick)
    steps = 600 if quick else 2600
    ramp = _jerk_run("ramp", steps, polys, cfg)
    step = _jerk_run("step", steps, polys, cfg)
    return {**{k: ramp[k] for k in ("median_s", "p99_s", "max_s", "python_median_s",
                                    "python_p99_s", "python_max_s", "median_ratio", "first_s",
                                    "first_hot_s")},
            "construct_s": construct, **interval,
            "control": ramp["control"],
            "met": {"p99": ramp["p99_s"] <= JERK_P99_TARGET_S,
                    "max": ramp["max_s"] <= JERK_MAX_TARGET_S},
            "runs": [ramp, step]}


def run_realtime_onestep(quick: bool = False) -> dict[str, Any]:
    """Both parts (module docstring); a JSON-ready dict.

    Args:
        quick: Fewer calls (200 × 9 rounds instead of 1000 × 31) and steps (600 instead of
            2600 per closed loop).

    Returns:
        ``machine``, ``onestep7_s``, ``onestep7_python_s`` (and the other ``onestep7_*``),
        ``jerk`` (``median_s``, ``p99_s``, ``max_s``, ``python_median_s``, ... of the ramp;
        ``runs`` per scenario), ``targets_s``, ``quick``, ``start``/``end`` load.
    """
    saved = limit_blas_threads(1)
    was = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        start = machine_info()
        one = bench_onestep7(quick)
        jerk = bench_jerk_mpc(quick)
    finally:
        if was:
            gc.enable()
        set_blas_threads(saved)
    return {"machine": start, "quick": quick, **one, "jerk": jerk,
            "targets_s": {"onestep7": ONESTEP_TARGET_S, "jerk_p99": JERK_P99_TARGET_S,
                          "jerk_max": JERK_MAX_TARGET_S},
            "load_end": machine_info().get("load_average")}


def format_realtime_onestep(r: dict[str, Any]) -> str:
    """The figures as text (µs; ratios to the Python path of the same run)."""
    m = r["machine"]
    us = 1e6
    lines = [f"machine: {m['cpu']}, {m['cores']} cores, load {m.get('load_average')} -> "
             f"{r.get('load_end')}, python {m['python']}, numpy {m['numpy']}", "",
             f"one-step bounds, Panda 7 joints: compiled {r['onestep7_s'] * us:.2f} us, python "
             f"{r['onestep7_python_s'] * us:.2f} us ({r['onestep7_ratio']:.1f}x); target "
             f"{ONESTEP_TARGET_S * us:g} us {'met' if r['onestep7_met'] else 'MISSED'}; equal "
             f"on {r['onestep7_checked']} states",
             "  other compiled calls: " + ", ".join(
                 f"{k[9:]} {v * us:.2f} us" for k, v in r["onestep7_other_s"].items()), "",
             f"jerk interval, Panda 7 joints: compiled {r['jerk']['interval7_s'] * us:.2f} us, "
             f"python {r['jerk']['interval7_python_s'] * us:.1f} us; equal on "
             f"{r['jerk']['interval7_checked']} states", "",
             f"jerk MPC, Panda 7 joints, T = 1 ms (construct {r['jerk']['construct_s']:.1f} s):",
             f"{'scenario':<8} {'median':>8} {'p99':>8} {'max':>8} {'py median':>10} "
             f"{'py p99':>8} {'py max':>8} {'ratio':>6} {'first':>7} {'hot 1st':>8} "
             f"{'it p99':>6} {'it max':>6}"]
    for run in r["jerk"]["runs"]:
        lines.append(
            f"{run['scenario']:<8} {run['median_s'] * us:>8.0f} {run['p99_s'] * us:>8.0f} "
            f"{run['max_s'] * us:>8.0f} {run['python_median_s'] * us:>10.0f} "
            f"{run['python_p99_s'] * us:>8.0f} {run['python_max_s'] * us:>8.0f} "
            f"{run['median_ratio']:>6.2f} {run['first_s'] * us:>7.0f} "
            f"{run['first_hot_s'] * us:>8.0f} {run['iterations_p99']:>6.0f} "
            f"{run['iterations_max']:>6d}")
    c = r["jerk"]["control"]
    lines.append(f"control (a fixed workload, not the MPC): median {c['median_s'] * us:.0f}, "
                 f"p99 {c['p99_s'] * us:.0f}, max {c['max_s'] * us:.0f}")
    met = r["jerk"]["met"]
    lines.append(f"targets (ramp): p99 <= {JERK_P99_TARGET_S * us:g} us "
                 f"{'met' if met['p99'] else 'MISSED'}, max <= {JERK_MAX_TARGET_S * us:g} us "
                 f"{'met' if met['max'] else 'MISSED'} (times in us)")
    return "\n".join(lines)
