r"""The quality ceiling: how close our MPC's tracking comes to the best any controller can do.

**Full-preview optimum** (:func:`full_preview`): the whole run as one QP per joint (the joints
are decoupled), knowing the whole reference, with the true limits:

.. math::

    \min_{u_0..u_{K-1}} \sum_{k=1}^{K} (q_k - q^{ref}_k)^2 + λ \sum_{k=0}^{K-1} u_k^2 \quad
    \text{s.t. exact dynamics},\ q̇_{min} ≤ q̇_k ≤ q̇_{max},\ q̈_{min} ≤ u_k ≤ q̈_{max},

the position within ``[q_min + δ, q_max - δ]`` at every sample **and** at ``M - 1`` evenly
spaced instants inside every period (``q_k + t q̇_k + t² u_k / 2``, linear in the variables
for each fixed ``t``), and the terminal state in the maximal set (Eq. 7, convex:
``q_K + max(q̇_K, 0)² / (2|q̈_min|) ≤ q_max`` and its mirror), so that the run can end
within the limits. The position between two sub-samples ``T/M`` apart exceeds theirs by at
most ``a (T/M)² / 8``, so the problem with ``δ = 0`` is a relaxation of the exact one (its
optimum is a lower bound of the exact optimum: a true ceiling) and the one with
``δ = a (T/M)² / 8`` a restriction (its optimum an upper bound, its trajectory within the true
limits at every instant); both are solved and the gap reported. Solved by Clarabel through
cvxpy at tolerances 1e-10.

**Exact NMPC with a long horizon** (:class:`~viability.lab.bench.nmpc.ExactNMPC`, Eq. 7 on every
predicted state, CasADi + IPOPT), ``N = 20`` (the paper's, 0.16 s) and ``N = 90`` (0.72 s,
longer than the 0.67 s it takes to brake from 2 rad/s at 3 rad/s²), one joint at a time.

**Ours**: :func:`viability.lab.paper.run_experiment` in modes Eq. 8, ``h = 3, 4, 6, 11`` at
``N = 20`` and ``N = 40``. Tracking RMS is over the samples ``k = 0 … K`` of the whole run
(``t_end`` plus one second), as :meth:`viability.lab.paper.RunResult.metrics` computes it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.lab.bench.closed_loop import nmpc_step_fn, run_loop, tracking_rms
from viability.lab.bench.nmpc import ExactNMPC
from viability.lab.bench.scenario import experiment_reference
from viability.limits import JointLimits, RobotLimits
from viability.paper import MPC_HORIZON, MPC_LAMBDA, MPC_PERIOD, ur10_limits

__all__ = ["CLARABEL_TIGHT", "MODES", "SUBSAMPLES", "bench_quality", "full_preview"]

#: Our modes compared.
MODES: tuple[str, ...] = ("eq8", "h3", "h4", "h6", "h11")
#: Instants per period at which the position is constrained (``M``).
SUBSAMPLES = 8
#: Clarabel settings of the full-preview QP.
CLARABEL_TIGHT: dict[str, Any] = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10,
                                  "tol_feas": 1e-10, "max_iter": 500}


def full_preview(joint: JointLimits, ref: NDArray[np.float64], period: float = MPC_PERIOD,
                 lam: float = MPC_LAMBDA, subsamples: int = SUBSAMPLES,
                 tighten: bool = False) -> dict[str, Any]:
    """The full-preview optimum of one joint (module docstring), from rest at ``ref[0]``.

    Args:
        joint: The joint's limits.
        ref: Desired positions at ``t = k T``, ``k = 0 … K`` [rad], shape (K + 1,).
        period: ``T`` [s].
        lam: ``λ``.
        subsamples: ``M``.
        tighten: Restrict by ``δ = a (T/M)² / 8`` (upper bound) instead of relaxing (lower).

    Returns:
        ``q`` (K + 1,), ``u`` (K,), ``rms`` [rad], ``cost``, ``status``, ``solve_s``,
        ``delta`` [rad], ``max_excursion`` (largest excess of the exact parabola over the
        limits, [rad]; 0 when none).
    """
    import cvxpy as cp

    sum_squares: Any = getattr(cp, "sum_squares")  # noqa: B009
    square: Any = getattr(cp, "square")  # noqa: B009
    pos: Any = getattr(cp, "pos")  # noqa: B009
    T, K, j = period, len(ref) - 1, joint
    a = max(-j.a_min, j.a_max)
    delta = a * (T / subsamples) ** 2 / 8.0 if tighten else 0.0
    q, v, u = cp.Variable(K + 1), cp.Variable(K + 1), cp.Variable(K)
    ts = T * np.arange(1, subsamples) / subsamples
    inner = [q[:-1] + t * v[:-1] + 0.5 * t * t * u for t in ts]
    cons = [q[0] == ref[0], v[0] == 0.0, q[1:] == q[:-1] + T * v[:-1] + 0.5 * T * T * u,
            v[1:] == v[:-1] + T * u, v[1:] <= j.v_max, v[1:] >= j.v_min, u <= j.a_max,
            u >= j.a_min, q[1:] <= j.q_max - delta, q[1:] >= j.q_min + delta,
            q[K] + square(pos(v[K])) / (-2.0 * j.a_min) <= j.q_max,
            q[K] - square(pos(-v[K])) / (2.0 * j.a_max) >= j.q_min]
    for p in inner:
        cons += [p <= j.q_max - delta, p >= j.q_min + delta]
    prob = cp.Problem(cp.Minimize(sum_squares(q[1:] - ref[1:]) + lam * sum_squares(u)), cons)
    prob.solve(solver="CLARABEL", **CLARABEL_TIGHT)
    qv, vv, uv = (np.asarray(x.value, float) for x in (q, v, u))
    return {"q": qv, "u": uv, "rms": float(np.sqrt(np.mean((qv - ref) ** 2))),
            "cost": float(prob.value), "status": str(prob.status),
            "solve_s": float(prob.solver_stats.solve_time or 0.0), "delta": delta,
            "max_excursion": _excursion(joint, qv, vv, uv, T)}


def _excursion(j: JointLimits, q: NDArray[np.float64], v: NDArray[np.float64],
               u: NDArray[np.float64], T: float) -> float:
    """Largest excess of the exact parabola over the position limits (0 when none)."""
    from viability.lab.campaign import excursion

    worst = 0.0
    for k in range(len(u)):
        hi, lo = excursion(float(q[k]), float(v[k]), float(u[k]), T, "acceleration")
        worst = max(worst, hi - j.q_max, j.q_min - lo)
    return worst


def _ceiling(name: str, joints: Sequence[int], subsamples: int) -> dict[str, Any]:
    lim = ur10_limits()
    ref = experiment_reference(name)
    K = len(ref) - MPC_HORIZON - 1
    out: dict[str, Any] = {"rms": [], "rms_upper": [], "cost": [], "cost_upper": [],
                           "status": [], "max_excursion_relaxed": [],
                           "max_excursion_restricted": [], "solve_s": []}
    for i in joints:
        lo = full_preview(lim.joint(i), ref[:K + 1, i], subsamples=subsamples)
        hi = full_preview(lim.joint(i), ref[:K + 1, i], subsamples=subsamples, tighten=True)
        for key, val in (("rms", lo["rms"]), ("rms_upper", hi["rms"]), ("cost", lo["cost"]),
                         ("cost_upper", hi["cost"]), ("status", [lo["status"], hi["status"]]),
                         ("max_excursion_relaxed", lo["max_excursion"]),
                         ("max_excursion_restricted", hi["max_excursion"]),
                         ("solve_s", lo["solve_s"] + hi["solve_s"])):
            out[key].append(val)
        out["delta"] = hi["delta"]
    out["joints"] = [i + 1 for i in joints]
    return out


def _nmpc(name: str, horizon: int, joints: Sequence[int]) -> dict[str, Any]:
    lim = ur10_limits()
    ref = experiment_reference(name, horizon=horizon)
    rms, times = [], []
    for i in joints:
        one = RobotLimits.from_joints([lim.joint(i)])
        rec = run_loop(nmpc_step_fn(ExactNMPC(one, MPC_PERIOD, horizon, MPC_LAMBDA)),
                       ref[:, i:i + 1], one, MPC_PERIOD, horizon)
        K = rec.u.shape[0]
        rms.append(float(tracking_rms(rec.q, ref[:K + 1, i:i + 1])[0]))
        times.append(float(np.median(rec.wall_s)))
    return {"horizon": horizon, "joints": [i + 1 for i in joints], "rms": rms,
            "step_median_s": times}


def _ours(name: str, horizons: Sequence[int]) -> dict[str, Any]:
    from viability.lab.paper import run_experiment

    out: dict[str, Any] = {}
    for mode in MODES:
        out[mode] = {}
        for N in horizons:
            m = run_experiment(name, mode, horizon=N).metrics()
            out[mode][str(N)] = {"rms": m["rms_tracking_error"],
                                 "max_violation": m["max_violation"],
                                 "fallback_steps": m["fallback_steps"],
                                 "infeasible_steps": m["infeasible_steps"]}
    return out


def bench_quality(experiments: Sequence[str] = ("exp1", "exp2"),
                  joints: Sequence[int] = tuple(range(6)), nmpc_joints: Sequence[int] = (0,),
                  horizons: Sequence[int] = (20, 40), nmpc_horizons: Sequence[int] = (20, 90),
                  subsamples: int = SUBSAMPLES) -> dict[str, Any]:
    """Tracking RMS of ours, of the exact NMPC and of the full-preview optimum (module doc).

    Args:
        experiments: ``exp1``, ``exp2``.
        joints: Joints (0-based) of the full-preview optimum.
        nmpc_joints: Joints of the exact NMPC runs (one joint per run; they are decoupled).
        horizons: Our horizons.
        nmpc_horizons: The exact NMPC's horizons.
        subsamples: ``M`` of the full preview.

    Returns:
        JSON-ready: per experiment ``ceiling`` (per joint ``rms`` of the relaxation, the
        lower bound, and ``rms_upper`` of the restriction), ``nmpc`` and ``ours``, and the
        headline keys for experiment 1, joint 1: ``ceiling_rms`` [rad] and ``ratio``
        (mode -> horizon -> ours / ceiling), ``nmpc_ratio`` (horizon -> NMPC / ceiling).
    """
    out: dict[str, Any] = {"subsamples": subsamples, "solver": "Clarabel via cvxpy",
                           "clarabel": dict(CLARABEL_TIGHT), "experiments": {}}
    for name in experiments:
        ceil = _ceiling(name, joints, subsamples)
        nm = {str(N): _nmpc(name, N, nmpc_joints) for N in nmpc_horizons}
        ours = _ours(name, horizons)
        ex: dict[str, Any] = {"ceiling": ceil, "nmpc": nm, "ours": ours}
        if 0 in joints:
            c1 = ceil["rms"][list(joints).index(0)]
            ex["ceiling_rms_joint1"] = c1
            ex["ratio"] = {m: {N: d["rms"][0] / c1 for N, d in by.items()}
                           for m, by in ours.items()}
            if 0 in nmpc_joints:
                k = list(nmpc_joints).index(0)
                ex["nmpc_ratio"] = {N: d["rms"][k] / c1 for N, d in nm.items()}
        out["experiments"][name] = ex
    first = out["experiments"].get("exp1", {})
    if "ratio" in first:
        out["ceiling_rms"] = first["ceiling_rms_joint1"]
        out["ratio"] = first["ratio"]
        out["nmpc_ratio"] = first.get("nmpc_ratio", {})
    return out
