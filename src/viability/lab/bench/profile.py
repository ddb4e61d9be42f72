"""Where one MPC step's time goes: input checks, StepBounds, vectors, screening, solver, checks.

:func:`profile_step` replays :meth:`viability.mpc.JointSpaceMPC.step` stage by stage, calling
the controller's own stage methods in the same order with a timer between them (so the sum of
the stages is one step, plus the timers' cost), on the stress scenario's closed loop:

* ``check``: the input checks (``_check``);
* ``step_bounds``: the exact first-input interval (:class:`~viability.certify.StepBounds`);
* ``vectors``: the step's QP vectors (:meth:`~viability.mpc.build.CondensedQP.vectors`);
* ``dispatch``: the controller's bookkeeping around the backend (``_solve`` without the
  backend call) and, with ``screen=True``, the screening (the unconstrained minimisers and
  their check, ``Screened``); the difference between the profiles with screening on and off
  is the screening's cost;
* ``adapter``: the backend's own Python work around the solver (bounds, hot start);
* ``solver``: the solver's own time (what the backend reports: DAQP's ``solve`` calls);
* ``plan_check``: every plan's bounds and rows (``_check_plans``);
* ``finish``: fallback, prediction and the result (``_finish``).

A test checks that the replay gives the same inputs as ``step``.
"""

from __future__ import annotations

from time import perf_counter
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.lab.bench.instrument import TimingBackend
from viability.lab.bench.scenario import stress_reference
from viability.lab.bench.stress import our_mpc
from viability.mpc.build import first_bounds
from viability.paper import MPC_HORIZON, MPC_PERIOD, ur10_limits

__all__ = ["STAGES", "bench_profile", "profile_step", "profiled_mpc"]

#: Stages, in step order.
STAGES: tuple[str, ...] = ("check", "step_bounds", "vectors", "dispatch", "adapter", "solver",
                           "plan_check", "finish")


def profiled_mpc(**config: Any) -> tuple[Any, TimingBackend]:
    """Our MPC with a :class:`TimingBackend` around the real solver backend."""
    mpc = our_mpc(ur10_limits(), **config)
    if hasattr(mpc.backend, "inner"):
        timer = TimingBackend(mpc.backend.inner)
        mpc.backend.inner = timer
    else:
        timer = TimingBackend(mpc.backend)
        mpc.backend = timer
    return mpc, timer


def profile_step(mpc: Any, timer: TimingBackend, x: NDArray[np.float64],
                 ref: NDArray[np.float64]) -> tuple[Any, dict[str, float]]:
    """One step of ``mpc`` stage by stage (module docstring).

    Returns:
        ``(StepResult, {stage: seconds})``.
    """
    t0 = perf_counter()
    xx, rr = mpc._check(x, ref)
    t1 = perf_counter()
    first = first_bounds(mpc.bounds, mpc.limits, xx)
    t2 = perf_counter()
    vec = mpc.qp.vectors(xx, rr, first)
    t3 = perf_counter()
    timer.last_s = 0.0
    sol, err = mpc._solve(first, vec)
    t4 = perf_counter()
    u, status, viol = mpc._check_plans(sol, first, vec)
    t5 = perf_counter()
    res = mpc._finish(t0, xx, u, status, viol, sol, err, first)
    t6 = perf_counter()
    inner = timer.last_s
    return res, {"check": t1 - t0, "step_bounds": t2 - t1, "vectors": t3 - t2,
                 "dispatch": max(0.0, (t4 - t3) - inner), "adapter": inner - sol.solve_time_s,
                 "solver": sol.solve_time_s, "plan_check": t5 - t4, "finish": t6 - t5}


def bench_profile(steps: int = 1500, **config: Any) -> dict[str, Any]:
    """Median time and share of every stage over the stress closed loop (module docstring).

    Args:
        steps: Steps of the stress scenario.
        **config: MPCConfig fields (default: the default MPC).

    Returns:
        ``{"stages": {stage: {"median_s", "mean_s", "share"}}, "step_median_s",
        "sum_of_medians_s", "config"}``; ``share`` is the stage's mean over the mean step.
    """
    lim = ur10_limits()
    ref = stress_reference(lim, steps)
    mpc, timer = profiled_mpc(**config)
    n, T = lim.n, MPC_PERIOD
    x = np.concatenate([ref[0], np.zeros(n)])
    rows = []
    total = []
    for k in range(steps):
        t0 = perf_counter()
        res, st = profile_step(mpc, timer, x, ref[k + 1:k + 1 + MPC_HORIZON])
        total.append(perf_counter() - t0)
        rows.append([st[s] for s in STAGES])
        x = np.concatenate([x[:n] + T * x[n:] + 0.5 * T * T * res.u, x[n:] + T * res.u])
    arr = np.array(rows)
    mean_step = float(np.mean(total))
    return {"config": {k: str(v) for k, v in config.items()}, "steps": steps,
            "step_median_s": float(np.median(total)),
            "sum_of_medians_s": float(np.median(arr, axis=0).sum()),
            "stages": {s: {"median_s": float(np.median(arr[:, i])),
                           "mean_s": float(arr[:, i].mean()),
                           "share": float(arr[:, i].mean() / mean_step)}
                       for i, s in enumerate(STAGES)}}
