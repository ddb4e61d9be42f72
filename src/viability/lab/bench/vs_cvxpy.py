"""Our MPC step against cvxpy with Parameters, the solver called on both sides.

Our MPC first runs the scenario in closed loop (screening off: DAQP on every joint at every
step); then, step by step in the same order, every controller is handed that run's state and
reference window: ours with screening off (the default), ours with screening on, and
:class:`~viability.lab.bench.cvxpy_mpc.CvxpyMPC` (compiled once) with each solver of
:data:`CVXPY_SOLVERS`. The calls are interleaved, so all see the same load; our hot starts
follow their own trajectory. Each cvxpy answer's first input is compared with ours.

``speedup_vs_cvxpy_param`` is the median cvxpy step over our median step with screening off,
against the **fastest** cvxpy configuration whose first inputs agree with ours to
:data:`AGREE_TOL` on every compared step (``fastest_any`` names the fastest one whatever its
answers); ``speedup_vs_cvxpy_param_screened`` the same with screening on.
Our step includes everything (the exact first-input interval, building,
checking, predicting); cvxpy's includes assigning the Parameters and ``solve``, not the
first-input interval it is given.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.lab.bench.closed_loop import LoopRecord, mpc_step_fn, run_loop
from viability.lab.bench.cvxpy_mpc import CvxpyMPC
from viability.lab.bench.scenario import experiment_reference, stress_reference
from viability.lab.bench.stress import our_mpc
from viability.lab.bench.timing import summarize
from viability.paper import MPC_HORIZON, MPC_PERIOD, ur10_limits

__all__ = ["AGREE_TOL", "CVXPY_SOLVERS", "bench_vs_cvxpy", "compare"]

#: cvxpy configurations: name -> (solver, solve keyword arguments, sparsity): each runs on
#: every ``every * sparsity``-th step. ``osqp`` and ``clarabel`` at cvxpy's defaults (OSQP:
#: eps 1e-5 and polishing, 10,000 iterations; Clarabel: 1e-8); ``clarabel_tight`` at 1e-12,
#: the tolerance at which its first inputs match ours (the state-space QP's cost is flat in
#: the inputs, λ = 1e-6: looser tolerances leave first-input errors of the order of
#: 0.1 rad/s² on the stress run; the performance page gives the measured figure);
#: DAQP through cvxpy (no hot start) checks that the two formulations are the same QP. OSQP
#: and DAQP, the slowest through cvxpy, run on fewer steps.
CVXPY_SOLVERS: dict[str, tuple[str, dict[str, Any], int]] = {
    "osqp": ("OSQP", {}, 5),
    "clarabel": ("CLARABEL", {}, 1),
    "clarabel_tight": ("CLARABEL", {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12,
                                    "tol_feas": 1e-12, "tol_ktratio": 1e-10}, 1),
    "daqp": ("DAQP", {}, 10),
}
#: First inputs agree when they differ by at most this [rad/s²] on every compared step
#: (0.03 % of the UR10's ±3 rad/s²; a looser threshold only admits faster baselines).
AGREE_TOL = 1e-3


def compare(ref: NDArray[np.float64], every: int = 1, mode: dict[str, Any] | None = None,
            solvers: dict[str, tuple[str, dict[str, Any], int]] | None = None
            ) -> dict[str, Any]:
    """Ours and cvxpy on one scenario (module docstring).

    Args:
        ref: Reference positions at ``t = k T``, shape (K + N + 1, 6).
        every: cvxpy steps on every ``every``-th step only (times its configuration's
            sparsity; ours steps on every step and is timed on every ``every``-th).
        mode: MPCConfig fields of the position mode (default the default polygon h = 4).
        solvers: The cvxpy configurations (default :data:`CVXPY_SOLVERS`).

    Returns:
        JSON-ready: ``ours``, ``ours_screened`` (timing summaries on the compared steps),
        ``cvxpy`` (name -> timing summary, ``max_abs_du``, ``median_abs_du``, ``statuses``,
        ``agrees``), ``compile_s``, ``speedup`` and ``speedup_screened`` (against the fastest
        agreeing configuration, with its name), and every configuration's ratio.
    """
    lim = ur10_limits()
    mode = {} if mode is None else mode
    solvers = CVXPY_SOLVERS if solvers is None else solvers
    rec = run_loop(mpc_step_fn(our_mpc(lim, screen=False, **mode)), ref, lim, MPC_PERIOD,
                   MPC_HORIZON)
    ours = {"ours": our_mpc(lim, screen=False, **mode),
            "ours_screened": our_mpc(lim, screen=True, **mode)}
    base, compile_s = _compile(ours["ours"], solvers, rec.states[0], ref[1:1 + MPC_HORIZON])
    times, du, statuses = _interleave(rec, ref, ours, base, solvers, every)
    out: dict[str, Any] = {"steps": rec.u.shape[0], "compared_steps": len(times["ours"]),
                           "every": every, "ours": summarize(times["ours"]),
                           "ours_screened": summarize(times["ours_screened"]),
                           "compile_s": compile_s, "cvxpy": {}}
    for name in base:
        out["cvxpy"][name] = _cvxpy_entry(out, solvers[name], every, times[name], du[name],
                                          statuses[name])
    out.update(_baseline(out["cvxpy"]))
    return out


def _compile(ours: Any, solvers: dict[str, tuple[str, dict[str, Any], int]],
             x0: NDArray[np.float64], window: NDArray[np.float64]
             ) -> tuple[dict[str, CvxpyMPC], dict[str, float]]:
    """Every cvxpy configuration, built and compiled by a first step; (them, compile times)."""
    base = {}
    compile_s = {}
    for name, (solver, opts, _) in solvers.items():
        base[name] = CvxpyMPC(ours, solver, opts)
        t0 = time.perf_counter()
        base[name].step(x0, window)  # compiles the problem
        compile_s[name] = time.perf_counter() - t0
    return base, compile_s


def _interleave(rec: LoopRecord, ref: NDArray[np.float64], ours: dict[str, Any],
                base: dict[str, CvxpyMPC], solvers: dict[str, tuple[str, dict[str, Any], int]],
                every: int
                ) -> tuple[dict[str, list[float]], dict[str, list[float]], dict[str, list[str]]]:
    """Every controller on the closed loop's states, in rotating order: (times, |Δu|, statuses)."""
    times: dict[str, list[float]] = {k: [] for k in (*ours, *base)}
    du: dict[str, list[float]] = {k: [] for k in base}
    statuses: dict[str, list[str]] = {k: [] for k in base}
    names = [*ours, *base]
    for k in range(rec.u.shape[0]):
        x, window = rec.states[k], ref[k + 1:k + 1 + MPC_HORIZON]
        timed = k % every == 0
        shift = k % len(names)
        for name in names[shift:] + names[:shift]:
            if name in ours:
                res = ours[name].step(x, window)
                if timed:
                    times[name].append(res.step_time_s)
            elif k % (every * solvers[name][2]) == 0:
                r = base[name].step(x, window)
                times[name].append(r.wall_s)
                du[name].append(float(np.max(np.abs(r.u - rec.u[k]))))
                statuses[name].append(r.status)
    return times, du, statuses


def _cvxpy_entry(out: dict[str, Any], config: tuple[str, dict[str, Any], int], every: int,
                 times: list[float], du: list[float], statuses: list[str]) -> dict[str, Any]:
    """One configuration's timing summary, its agreement with ours and its ratios to ours."""
    d = np.nan_to_num(np.array(du), nan=np.inf)
    s = summarize(times)
    return {"solver": config[0], "settings": dict(config[1]), "every": every * config[2],
            **s, "max_abs_du": float(d.max()), "median_abs_du": float(np.median(d)),
            "statuses": {st: statuses.count(st) for st in sorted(set(statuses))},
            "agrees": bool(d.max() <= AGREE_TOL),
            "ratio": s["median_s"] / out["ours"]["median_s"],
            "ratio_screened": s["median_s"] / out["ours_screened"]["median_s"],
            "p99_ratio": s["p99_s"] / out["ours"]["p99_s"]}


def _baseline(cv: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The fastest agreeing configuration (the fastest of all if none agrees) and its ratios."""
    agree = [n for n in cv if cv[n]["agrees"]]
    fastest = min(agree or list(cv), key=lambda n: cv[n]["median_s"])
    quickest = min(cv, key=lambda n: cv[n]["median_s"])
    return {"baseline": fastest, "baseline_agrees": fastest in agree,
            "fastest_any": {"name": quickest, "ratio": cv[quickest]["ratio"],
                            "agrees": quickest in agree},
            "speedup": cv[fastest]["ratio"], "speedup_screened": cv[fastest]["ratio_screened"]}


def bench_vs_cvxpy(stress_steps: int = 1500, every: int = 3) -> dict[str, Any]:
    """:func:`compare` on the stress scenario and on experiment 2 (h = 4).

    Returns:
        ``{"stress": …, "exp2": …, "speedup_vs_cvxpy_param": …,
        "speedup_vs_cvxpy_param_screened": …}`` (the two ratios from the stress scenario).
    """
    lim = ur10_limits()
    stress = compare(stress_reference(lim, stress_steps), every)
    exp2 = compare(experiment_reference("exp2"), every)
    return {"stress": stress, "exp2": exp2, "agree_tol": AGREE_TOL,
            "speedup_vs_cvxpy_param": stress["speedup"],
            "speedup_vs_cvxpy_param_screened": stress["speedup_screened"]}
