"""What the DAQP backend costs: iterations, time per iteration, shift, screening, worst case.

Measured on the stress scenario and on the paper's experiments 1–2 (each in its modes), for
four variants of the MPC side by side in one run: screening on/off × shifted hot start
on/off (``solver_settings={"shift": True}``); the default has neither.

* **Timing pass**: the real backends, interleaved
  (:func:`~viability.lab.bench.closed_loop.run_loops`): step time per variant and scenario.
* **Recording pass**: the same runs with
  :class:`~viability.lab.bench.instrument.RecordingBackend` (one DAQP call per joint, its
  iterations and DAQP's own time logged): iterations per joint solve and the least-squares
  fit ``t = a + b · iterations`` (``b``: the cost of one iteration, ``a``: the fixed cost of a
  solve).
* **Worst case of a step**: the fallback step
  (:class:`~viability.lab.bench.instrument.StalledBackend`: every joint at its cap, every joint on
  the braking law, its rollout predicted) timed in CPU time on the stress states, plus ``n``
  times the cap times a conservative cost per iteration (the 99th percentile of
  ``t / iterations`` over solves of at least ``MIN_ITERS`` iterations, which also carries
  each solve's fixed cost):
  ``bound = fallback_p99 + n · (adapter_p99 + cap · c_iter)``, ``adapter`` the backend's
  Python work around one joint's solve (p99s, not maxima: a maximum on a shared machine
  holds the scheduler's preemptions, which no bound of the code can cover). The bound is
  checked on a stress run with a cap of :data:`CHECK_CAP` iterations, where many solves hit
  it: its CPU-time p99 (and, reported, its max) against the bound at that cap.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.lab.bench.closed_loop import LoopRecord, mpc_step_fn, run_loops
from viability.lab.bench.instrument import SolveLog, StalledBackend, recording
from viability.lab.bench.scenario import experiment_reference, stress_reference
from viability.lab.bench.timing import summarize
from viability.limits import RobotLimits
from viability.paper import MPC_HORIZON, MPC_PERIOD, ur10_limits

__all__ = ["CHECK_CAP", "MIN_ITERS", "VARIANTS", "bench_solver", "fallback_step_times",
           "iteration_fit", "recommend_cap", "scenario_runs"]

#: Variants: name -> MPCConfig fields.
VARIANTS: dict[str, dict[str, Any]] = {
    "default": {"screen": False, "solver_settings": {"shift": False}},
    "screen": {"screen": True, "solver_settings": {"shift": False}},
    "shift": {"screen": False, "solver_settings": {"shift": True}},
    "screen+shift": {"screen": True, "solver_settings": {"shift": True}},
}
#: Solves of at least this many iterations give the conservative cost per iteration.
MIN_ITERS = 5
#: The small cap of the bound check.
CHECK_CAP = 3
#: Paper runs: (experiment, mode).
PAPER_RUNS: tuple[tuple[str, str], ...] = (
    ("exp1", "none"), ("exp1", "box"), ("exp1", "eq8"),
    ("exp2", "eq8"), ("exp2", "h3"), ("exp2", "h4"))


def _config(mode: str) -> dict[str, Any]:
    if mode in ("none", "box", "eq8"):
        return {"position_mode": mode}
    return {"position_mode": "polygon", "sides": int(mode[1:])}


def _scenarios(stress_steps: int, paper: Sequence[tuple[str, str]]
               ) -> dict[str, tuple[NDArray[np.float64], dict[str, Any]]]:
    lim = ur10_limits()
    out: dict[str, tuple[NDArray[np.float64], dict[str, Any]]] = {
        "stress": (stress_reference(lim, stress_steps), {})}
    for name, mode in paper:
        out[f"{name}/{mode}"] = (experiment_reference(name), _config(mode))
    return out


def scenario_runs(stress_steps: int, paper: Sequence[tuple[str, str]] = PAPER_RUNS,
                  record: bool = False, variants: dict[str, dict[str, Any]] | None = None
                  ) -> tuple[dict[str, dict[str, LoopRecord]], dict[str, dict[str, SolveLog]]]:
    """Every variant on every scenario, interleaved per scenario.

    Args:
        stress_steps: Steps of the stress run.
        paper: The paper's runs to include.
        record: Wrap the backends in :class:`RecordingBackend` (per-solve logs).
        variants: Name -> MPCConfig fields (default :data:`VARIANTS`).

    Returns:
        ``(records, logs)``: scenario -> variant -> record, and (when ``record``) the logs.
    """
    from viability.mpc import JointSpaceMPC, MPCConfig

    lim = ur10_limits()
    variants = VARIANTS if variants is None else variants
    records: dict[str, dict[str, LoopRecord]] = {}
    logs: dict[str, dict[str, SolveLog]] = {}
    for scen, (ref, mode_cfg) in _scenarios(stress_steps, paper).items():
        fns = {}
        logs[scen] = {}
        for name, cfg in variants.items():
            log = logs[scen].setdefault(name, SolveLog())
            factory = recording("daqp", log) if record else None
            mpc = JointSpaceMPC(lim, MPCConfig(**mode_cfg, **cfg), backend=factory)
            fns[name] = mpc_step_fn(mpc)
        records[scen] = run_loops(fns, ref, lim, MPC_PERIOD, MPC_HORIZON)
    return records, logs


def iteration_fit(iterations: NDArray[np.int_], times: NDArray[np.float64]) -> dict[str, float]:
    """Least-squares ``t = a + b · iterations`` and the conservative cost per iteration.

    Returns:
        ``fixed_s`` (``a``), ``per_iteration_s`` (``b``), ``per_iteration_p99_s`` (99th
        percentile of ``t / iterations`` over solves of at least :data:`MIN_ITERS`
        iterations, or over all solves that iterated when none has that many: robust to a
        solve preempted by the scheduler, and it carries each solve's fixed cost),
        ``per_iteration_max_s`` (the largest, preemptions included) and ``solves``.

    Examples:
        >>> fit = iteration_fit(np.array([1, 2, 10]), np.array([2e-6, 3e-6, 11e-6]))
        >>> round(fit["per_iteration_s"] * 1e6, 6), round(fit["per_iteration_max_s"] * 1e6, 6)
        (1.0, 1.1)
    """
    it, t = np.asarray(iterations, float), np.asarray(times, float)
    ok = it > 0
    b, a = np.polyfit(it[ok], t[ok], 1) if np.unique(it[ok]).size > 1 else (0.0, t[ok].mean())
    big = it >= MIN_ITERS
    sel = big if big.any() else ok
    ratio = t[sel] / it[sel]
    return {"fixed_s": float(a), "per_iteration_s": float(b),
            "per_iteration_p99_s": float(np.percentile(ratio, 99)),
            "per_iteration_max_s": float(ratio.max()), "solves": int(ok.sum())}


def fallback_step_times(states: NDArray[np.float64], refs: NDArray[np.float64],
                        limits: RobotLimits | None = None) -> dict[str, float]:
    """CPU times [s] of whole steps in which every joint falls back, on the given states.

    CPU time (:func:`time.process_time`), not wall time: the bound is the code's cost, and a
    wall-time percentile on a shared machine holds the scheduler's preemptions.

    Args:
        states: States, shape (k, 2 n).
        refs: Reference positions at ``t = j T`` (the run's), shape (k + N + 1, n).
        limits: Robot limits (default the UR10's).
    """
    from time import process_time

    from viability.mpc import JointSpaceMPC, MPCConfig

    lim = ur10_limits() if limits is None else limits
    mpc = JointSpaceMPC(lim, MPCConfig(), backend=StalledBackend)
    times = []
    for k, x in enumerate(states):
        c0 = process_time()
        res = mpc.step(x, refs[k + 1:k + 1 + MPC_HORIZON])
        times.append(process_time() - c0)
        if not res.fallback:
            raise RuntimeError("the stalled backend did not force a fallback")
    return summarize(times)


def recommend_cap(max_iterations: int, factor: float = 1.5, step: int = 25) -> int:
    """``factor`` times the measured worst case, rounded up to a multiple of ``step``.

    The rule the shipped cap (:data:`viability.mpc.daqp_.ITER_LIMIT`) was chosen by: room
    for half as many iterations again as the worst solve seen, so that the cap only ends
    solves that would not end.

    Examples:
        >>> recommend_cap(65)
        100
    """
    return int(step * math.ceil(factor * max_iterations / step))


def _timing_table(records: dict[str, dict[str, LoopRecord]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for scen, recs in records.items():
        out[scen] = {}
        for name, rec in recs.items():
            s = rec.summary()
            out[scen][name] = {k: s[k] for k in (
                "median_s", "p99_s", "max_s", "solver_joint_fraction", "fallback_steps",
                "infeasible_steps", "max_violation")}
        base = out[scen]["default"]
        for name in recs:
            out[scen][name]["median_ratio"] = out[scen][name]["median_s"] / base["median_s"]
            out[scen][name]["p99_ratio"] = out[scen][name]["p99_s"] / base["p99_s"]
    return out


def _iteration_table(logs: dict[str, dict[str, SolveLog]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for scen, by_variant in logs.items():
        out[scen] = {}
        for name, log in by_variant.items():
            it, t = log.arrays()
            out[scen][name] = {
                "solves": int(it.size),
                "iterations_median": float(np.median(it)) if it.size else 0.0,
                "iterations_p99": float(np.percentile(it, 99)) if it.size else 0.0,
                "iterations_max": int(it.max()) if it.size else 0,
                "solve_median_s": float(np.median(t)) if t.size else 0.0,
                "solve_max_s": float(t.max()) if t.size else 0.0}
    return out


def bench_solver(stress_steps: int = 1500, paper: Sequence[tuple[str, str]] = PAPER_RUNS,
                 cap: int | None = None) -> dict[str, Any]:
    """DAQP iterations, cost per iteration, shift and screen, worst-case step (module doc).

    Args:
        stress_steps: Steps of the stress run.
        paper: The paper's runs measured beside it.
        cap: The iteration cap to bound (default: the shipped cap at the paper's horizon,
            ``max(ITER_LIMIT, ITER_PER_STAGE × N)`` of :mod:`viability.mpc.daqp_`).

    Returns:
        JSON-ready: ``timing`` (scenario -> variant -> step times and ratios to the default),
        ``iterations`` (scenario -> variant -> per-solve iterations), ``fit`` (pooled over
        every scenario and variant), ``worst_case`` (``cap``, ``fallback_step``, ``bound_s``,
        and the check at :data:`CHECK_CAP`), ``recommendation`` (``iter_limit``, ``screen``).
    """
    from viability.mpc import daqp_

    shipped = max(daqp_.ITER_LIMIT, daqp_.ITER_PER_STAGE * MPC_HORIZON)
    cap = shipped if cap is None else cap
    timed, _ = scenario_runs(stress_steps, paper)
    _, logs = scenario_runs(stress_steps, paper, record=True)
    fit, its = _pooled_fit(logs)
    a_p99 = fit["adapter_p99_s"]
    stress = timed["stress"]["default"]
    ref = stress_reference(ur10_limits(), stress_steps)
    fb = fallback_step_times(stress.states[:-1], ref)
    n = ur10_limits().n
    c_iter = fit["per_iteration_p99_s"]
    check = _cap_check(stress_steps, fb, n, a_p99, c_iter)
    worst = int(its.max()) if its.size else 0
    timing = _timing_table(timed)
    screen_gain = {s: timing[s]["default"]["median_s"] / timing[s]["screen"]["median_s"]
                   for s in timing}
    return {
        "variants": {k: dict(v) for k, v in VARIANTS.items()},
        "timing": timing, "iterations": _iteration_table(logs), "fit": fit,
        "iterations_max": worst,
        "worst_case": {"cap": cap, "joints": n, "per_iteration_s": c_iter,
                       "fallback_step": fb, "bound_s": fb["p99_s"] + n * (a_p99 + cap * c_iter),
                       "adapter_s": a_p99,
                       "bound_typical_s": fb["median_s"] + n * (fit["adapter_median_s"]
                                                                + cap * fit["per_iteration_s"]),
                       "check": check},
        "screen_speedup": screen_gain,
        "bounds_by_cap": {str(c): fb["p99_s"] + n * (a_p99 + c * c_iter)
                          for c in (50, 100, 150, 200, 300, 500)},
        "recommendation": {"iter_limit": recommend_cap(worst), "shipped": shipped,
                           "iter_limit_bound_s": fb["p99_s"] + n * (
                               a_p99 + recommend_cap(worst) * c_iter),
                           "screen_beats_solver_everywhere":
                               bool(min(screen_gain.values()) > 1.05)},
    }


def _pooled_fit(logs: dict[str, dict[str, SolveLog]]
                ) -> tuple[dict[str, float], NDArray[np.int_]]:
    """(cost-per-iteration fit with the adapter's median and p99, every solve's iterations)."""
    pooled = [log.arrays() for by in logs.values() for log in by.values()]
    its = np.concatenate([p[0] for p in pooled])
    ts = np.concatenate([p[1] for p in pooled])
    fit = iteration_fit(its, ts)
    adapter = np.concatenate([log.adapter_s() for by in logs.values() for log in by.values()])
    fit["adapter_median_s"] = float(np.median(adapter))
    fit["adapter_p99_s"] = float(np.percentile(adapter, 99))
    return fit, its


def _cap_check(stress_steps: int, fb: dict[str, float], n: int, a_p99: float,
               c_iter: float) -> dict[str, Any]:
    """The stress run at a cap of :data:`CHECK_CAP`: its CPU p99 and max against its bound."""
    check_bound = fb["p99_s"] + n * (a_p99 + CHECK_CAP * c_iter)
    check = scenario_runs(stress_steps, (), variants={"cap": {"max_iter": CHECK_CAP}})[0]
    chk = check["stress"]["cap"].summary()
    chk["p99_s"], chk["max_s"] = chk["cpu_p99_s"], chk["cpu_max_s"]
    return {"cap": CHECK_CAP, "bound_s": check_bound,
            "max_s": chk["max_s"], "p99_s": chk["p99_s"],
            "fallback_steps": chk["fallback_steps"],
            "holds_p99": bool(chk["p99_s"] <= check_bound),
            "holds_max": bool(chk["max_s"] <= check_bound)}
