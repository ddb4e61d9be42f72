"""The paper's UR10 experiments (Section 5, Figs. 7–10): closed-loop runs and their metrics.

Each run drives the six joints of :func:`viability.paper.ur10_limits` along the reference of
Eq. 33 with the MPC of Eq. 34 (:class:`~viability.mpc.JointSpaceMPC`). As in the paper the MPC
predicts from its **own** state (the double integrator it models); the measured positions come
from the low-level loop (:class:`~viability.lab.paper.loop.LowLevelLoop`) and are recorded beside.

* Experiment 1, ``t_end = 2.07 s``: modes ``none``, ``box`` (Eq. 35), ``eq8`` (Eq. 36).
* Experiment 2, ``t_end = 2.65 s``: modes ``eq8``, ``h3``, ``h4`` (Eqs. 37–38).

**The trapezoid's acceleration fraction f.** The paper gives no value. We fix it from what the
paper says about the *reference itself*, never from closed-loop results. Its statements are:
(a) in experiment 2 the reference of joint 1 lies between Eq. 7 and Eq. 8 and inside the
``h = 4`` polygon (and ``h = 3`` still deforms it, so it leaves ``h = 3``); (b) in experiment 1
the reference of joint 1 leaves the maximal set; (c) so does joint 6's; (d) in experiment 2
joint 3's lies between Eq. 7 and Eq. 8. :func:`accel_fraction_scan` checks them on a grid of
``f``, and :func:`accel_fraction_windows` gives the ranges of ``f`` where (a) and (b) hold
together: two narrow windows, one just above ``f = 0.2`` and one from ``f = 0.3`` (the report
prints their ends, computed from the scan). In the upper one joint 1 of experiment 1 leaves
the maximal set only through its velocity cap (:func:`reference_exit`: at ``f = 0.3`` the
reference cruises at 2.0014 rad/s against 2); (c) needs a much smaller ``f``, incompatible with
(a); (d) holds for no ``f`` (joint 3 moves from 0.5 to -1.5 rad, far from its ±3 rad limits).
We take ``f = 0.3``: a round value in the upper window. The report lists what every claim
gives for other ``f`` too.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from viability.errors import SetError
from viability.lab.paper.loop import LowLevelLoop
from viability.lab.paper.result import RunResult
from viability.lab.paper.trajectory import DEFAULT_ACCEL_FRACTION, LineReference
from viability.limits import RobotLimits
from viability.mpc import JointSpaceMPC, MPCConfig
from viability.paper import (
    MPC_HORIZON,
    MPC_LAMBDA,
    MPC_PERIOD,
    Q_END,
    Q_START,
    T_END_EXP1,
    T_END_EXP2,
    ur10_limits,
)
from viability.sets import MaximalSet, linear_set, optimal_polygon

__all__ = [
    "EXCEED_TOL",
    "EXPERIMENTS",
    "NEVER_TOL",
    "RunResult",
    "accel_fraction_scan",
    "accel_fraction_windows",
    "evaluate_claims",
    "mode_config",
    "reference_exit",
    "reference_properties",
    "run_all",
    "run_experiment",
    "simulate",
]

#: Experiment name -> (t_end [s], position modes), as in the paper.
EXPERIMENTS: dict[str, tuple[float, tuple[str, ...]]] = {
    "exp1": (T_END_EXP1, ("none", "box", "eq8")),
    "exp2": (T_END_EXP2, ("eq8", "h3", "h4")),
}
#: "Exceeds a limit" means by more than this [rad].
EXCEED_TOL = 1e-3
#: "Never exceeds a limit" means by at most this [rad].
NEVER_TOL = 1e-6
#: Simulated time after ``t_end`` [s] (every run is simulated this long past the reference's
#: end; the report states where each joint actually ends).
SETTLE = 1.0
#: Position gain of the low-level loop ``q̇_cmd = q̇_mpc + kp (q_mpc - q_meas)`` [1/s].
LOOP_GAIN = 7.0


def mode_config(mode: str, **overrides: Any) -> MPCConfig:
    """The paper's MPC (``T = 8 ms``, ``N = 20``, ``λ = 1e-6``) in a position mode.

    Args:
        mode: ``none``, ``box``, ``eq8`` or ``h<sides>`` (e.g. ``h4``).
        **overrides: Any other :class:`~viability.mpc.MPCConfig` field.

    Examples:
        >>> mode_config("h3").sides, mode_config("box").position_mode
        (3, 'box')
    """
    base: dict[str, Any] = dict(period=MPC_PERIOD, horizon=MPC_HORIZON, lam=MPC_LAMBDA)
    if mode in ("none", "box", "eq8"):
        base["position_mode"] = mode
    elif mode.startswith("h") and mode[1:].isdigit():
        base.update(position_mode="polygon", sides=int(mode[1:]))
    else:
        raise SetError(f"mode must be none, box, eq8 or h<sides>, got {mode!r}")
    base.update(overrides)
    return MPCConfig(**base)


def simulate(limits: RobotLimits, reference: LineReference, config: MPCConfig,
             duration: float, lag: float = 0.0, kp: float = LOOP_GAIN,
             experiment: str = "custom", mode: str | None = None) -> RunResult:
    """Run the MPC and the low-level loop from rest at ``reference.q_start``.

    Args:
        limits: Robot limits, ``n`` joints.
        reference: Desired trajectory (its ``n`` must match).
        config: MPC configuration.
        duration: Simulated time [s].
        lag: Velocity-tracking time constant of the joints [s] (0 = ideal).
        kp: Position gain of the low-level loop [1/s].
        experiment: Name stored in the result.
        mode: Label stored in the result (default ``config.label``).

    Returns:
        The run, with ``K = round(duration / T)`` steps.
    """
    mpc = JointSpaceMPC(limits, config)
    n, T, N = limits.n, config.period, config.horizon
    K = round(duration / T)
    t = T * np.arange(K + 1, dtype=np.float64)
    q_ref, qd_ref, _ = reference(t)
    q_win, _, _ = reference(T * np.arange(K + N + 1))
    loop = LowLevelLoop.start(n, T, kp=kp, lag=lag)
    q_mpc, qd_mpc = np.zeros((K + 1, n)), np.zeros((K + 1, n))
    q_meas, qd_meas = np.zeros((K + 1, n)), np.zeros((K + 1, n))
    q_mpc[0] = q_meas[0] = reference.q_start
    u_all = np.zeros((K, n))
    status: list[str] = []
    iters, times, nos, scr = np.zeros(K, int), np.zeros(K), np.zeros(K, int), np.zeros(K, int)
    j_inf, j_fb = np.zeros((K, n), bool), np.zeros((K, n), bool)
    for k in range(K):
        res = mpc.step(np.concatenate([q_mpc[k], qd_mpc[k]]), q_win[k + 1:k + N + 1])
        u = res.u
        q_mpc[k + 1] = q_mpc[k] + T * qd_mpc[k] + 0.5 * T * T * u
        qd_mpc[k + 1] = qd_mpc[k] + T * u
        loop.advance(u)
        q_meas[k + 1], qd_meas[k + 1] = loop.measured(q_mpc[k + 1], qd_mpc[k + 1])
        u_all[k] = u
        status.append(res.status)
        iters[k], times[k], nos[k] = res.iterations, res.step_time_s, res.n_solved
        scr[k] = res.joint_status.count("screened")
        j_inf[k], j_fb[k] = res.joint_infeasible, res.joint_fallback
    return RunResult(experiment=experiment, mode=mode or config.label, limits=limits,
                     config=config, reference=reference, sets=mpc.sets, t=t, q_ref=q_ref,
                     qd_ref=qd_ref, q_mpc=q_mpc, qd_mpc=qd_mpc, q_meas=q_meas,
                     qd_meas=qd_meas, u=u_all, status=status, iterations=iters,
                     solve_time_s=times, n_solved=nos, joint_infeasible=j_inf,
                     joint_fallback=j_fb, lag=lag, n_screened=scr)


def run_experiment(name: str, mode: str, f: float = DEFAULT_ACCEL_FRACTION, lag: float = 0.0,
                   settle: float = SETTLE, **config_overrides: Any) -> RunResult:
    """One of the paper's runs on the UR10 (Eqs. 31–33).

    Args:
        name: ``exp1`` (``t_end = 2.07 s``) or ``exp2`` (``2.65 s``).
        mode: ``none``, ``box``, ``eq8`` or ``h<sides>`` (any mode may be run in either).
        f: Acceleration-phase fraction of the trapezoid.
        lag: Velocity-tracking lag of the joints [s].
        settle: Simulated time after ``t_end`` [s].
        **config_overrides: Fields of :class:`~viability.mpc.MPCConfig`.

    Returns:
        The :class:`RunResult`.
    """
    if name not in EXPERIMENTS:
        raise SetError(f"name must be one of {', '.join(EXPERIMENTS)}, got {name!r}")
    t_end = EXPERIMENTS[name][0]
    ref = LineReference(Q_START, Q_END, t_end, f)
    return simulate(ur10_limits(), ref, mode_config(mode, **config_overrides), t_end + settle,
                    lag=lag, experiment=name, mode=mode)


def run_all(f: float = DEFAULT_ACCEL_FRACTION, lag: float = 0.0,
            progress: Callable[[str], None] | None = None,
            **config_overrides: Any) -> dict[str, dict[str, RunResult]]:
    """Every run of both experiments: ``{"exp1": {"none": r, ...}, "exp2": {...}}``.

    Args:
        f: Acceleration-phase fraction.
        lag: Velocity-tracking lag [s].
        progress: Called with ``"exp1/none"`` etc. after each run.
        **config_overrides: Fields of :class:`~viability.mpc.MPCConfig`.
    """
    out: dict[str, dict[str, RunResult]] = {}
    for name, (_, modes) in EXPERIMENTS.items():
        out[name] = {}
        for mode in modes:
            out[name][mode] = run_experiment(name, mode, f=f, lag=lag, **config_overrides)
            if progress is not None:
                progress(f"{name}/{mode}")
    return out


def _reference_sets(lim: RobotLimits) -> dict[str, list[Any]]:
    return {"maximal": [MaximalSet(j) for j in lim], "eq8": [linear_set(j) for j in lim],
            "h3": [optimal_polygon(j, 3) for j in lim], "h4": [optimal_polygon(j, 4) for j in lim]}


def reference_properties(f: float, limits: RobotLimits | None = None, dt: float = 0.002,
                         _sets: dict[str, list[Any]] | None = None
                         ) -> dict[str, dict[str, list[bool]]]:
    """Which sets hold each joint's reference state, per experiment, for fraction ``f``.

    Returns:
        ``{"exp1": {"maximal": [...], "eq8": [...], "h3": [...], "h4": [...]}, "exp2": ...}``,
        per-joint booleans (``True``: the whole reference, sampled every ``dt``, is inside).
    """
    lim = limits if limits is not None else ur10_limits()
    sets = _sets if _sets is not None else _reference_sets(lim)
    out: dict[str, dict[str, list[bool]]] = {}
    for name, (t_end, _) in EXPERIMENTS.items():
        t = np.arange(0.0, t_end + dt, dt)
        q, qd, _ = LineReference(Q_START, Q_END, t_end, f)(t)
        out[name] = {label: [bool(s.margin(np.stack([q[:, i], qd[:, i]], 1)).max() <= 1e-9)
                             for i, s in enumerate(group)] for label, group in sets.items()}
    return out


def accel_fraction_scan(fractions: Sequence[float] | None = None) -> list[dict[str, Any]]:
    """The paper's statements about the reference, checked for each ``f`` (see module doc).

    Returns:
        One dict per ``f``: ``f``, ``exp1_j1_outside_maximal``, ``exp1_j6_outside_maximal``,
        ``exp2_j1_between_eq7_eq8``, ``exp2_j1_inside_h4``, ``exp2_j1_outside_h3``,
        ``exp2_j3_between_eq7_eq8`` and ``all``: statements (a) and (b) of the module
        docstring together (joint 6's and joint 3's cannot hold with them, see there).
    """
    fs = np.round(np.arange(0.05, 0.5001, 0.01), 4) if fractions is None else fractions
    rows = []
    sets = _reference_sets(ur10_limits())
    for f in fs:
        p = reference_properties(float(f), _sets=sets)
        e1, e2 = p["exp1"], p["exp2"]
        row: dict[str, Any] = {
            "f": float(f),
            "exp1_j1_outside_maximal": not e1["maximal"][0],
            "exp1_j6_outside_maximal": not e1["maximal"][5],
            "exp2_j1_between_eq7_eq8": e2["maximal"][0] and not e2["eq8"][0],
            "exp2_j1_inside_h4": e2["h4"][0],
            "exp2_j1_outside_h3": not e2["h3"][0],
            "exp2_j3_between_eq7_eq8": e2["maximal"][2] and not e2["eq8"][2],
        }
        row["all"] = all(v for k, v in row.items() if k.startswith(("exp1_j1", "exp2_j1")))
        rows.append(row)
    return rows

def accel_fraction_windows(scan: Sequence[dict[str, Any]], key: str = "all"
                           ) -> list[tuple[float, float]]:
    """The ranges of ``f`` where ``key`` holds, as runs of consecutive rows of a scan.

    Args:
        scan: Rows of :func:`accel_fraction_scan`, in increasing ``f``.
        key: The column to read (``all``: statements (a) and (b) together).

    Returns:
        ``[(f_first, f_last), ...]``: each run's first and last ``f`` on the scan's grid.

    Examples:
        >>> rows = [{"f": f, "all": f in (0.2, 0.25, 0.4)} for f in (0.15, 0.2, 0.25, 0.3, 0.4)]
        >>> accel_fraction_windows(rows)
        [(0.2, 0.25), (0.4, 0.4)]
    """
    out: list[tuple[float, float]] = []
    start: float | None = None
    for prev, row in zip([None, *scan], scan, strict=False):
        if row[key] and start is None:
            start = float(row["f"])
        if not row[key] and start is not None and prev is not None:
            out.append((start, float(prev["f"])))
            start = None
    if start is not None:
        out.append((start, float(scan[-1]["f"])))
    return out


def reference_exit(f: float, name: str = "exp1", joint: int = 0, dt: float = 0.002
                   ) -> dict[str, Any]:
    """How one joint's reference meets its maximal set: peak speed, cap, and where it leaves.

    Args:
        f: Acceleration fraction of the trapezoid.
        name: ``exp1`` or ``exp2``.
        joint: Joint index (0-based).
        dt: Sampling step of the reference [s].

    Returns:
        ``peak_velocity`` (the reference's largest ``|q̇|`` [rad/s], signed as the motion),
        ``velocity_cap`` (the limit on that side [rad/s]), ``outside_maximal`` (the reference
        leaves the maximal set) and ``only_through_cap`` (it stays inside once the velocity
        limits are lifted above its peak, i.e. it leaves only by exceeding the cap).
    """
    lim = ur10_limits().joint(joint)
    t_end = EXPERIMENTS[name][0]
    q, qd, _ = LineReference(Q_START, Q_END, t_end, f)(np.arange(0.0, t_end + dt, dt))
    x = np.stack([q[:, joint], qd[:, joint]], 1)
    k = int(np.argmax(np.abs(x[:, 1])))
    peak = float(x[k, 1])
    lifted = dataclasses.replace(lim, v_min=min(lim.v_min, -1.01 * abs(peak)),
                                 v_max=max(lim.v_max, 1.01 * abs(peak)))
    outside = bool(MaximalSet(lim).margin(x).max() > 1e-9)
    return {"peak_velocity": peak, "velocity_cap": lim.v_max if peak >= 0 else lim.v_min,
            "outside_maximal": outside,
            "only_through_cap": outside and bool(MaximalSet(lifted).margin(x).max() <= 1e-9)}


def evaluate_claims(results: dict[str, dict[str, RunResult]]) -> list[dict[str, Any]]:
    """The paper's Section 5 statements, checked on the runs of :func:`run_all`.

    "Exceeds" means by more than :data:`EXCEED_TOL`, "never exceeds" by at most
    :data:`NEVER_TOL`, both on measured positions.

    Returns:
        One dict per statement: ``id``, ``claim`` (the paper's words, abridged), ``holds``
        (bool), ``detail`` (the figures behind it) and ``kind`` (``"claim"`` for the paper's
        claims about the closed loop, ``"remark"`` for its statements about the setting).
    """
    e1, e2 = results["exp1"], results["exp2"]
    m1 = {k: r.metrics() for k, r in e1.items()}
    m2 = {k: r.metrics() for k, r in e2.items()}
    out: list[dict[str, Any]] = []

    def add(cid: str, claim: str, holds: bool, detail: str, kind: str = "claim") -> None:
        out.append({"id": cid, "claim": claim, "holds": bool(holds), "detail": detail,
                    "kind": kind})

    _exp1_claims(m1, add)
    _exp2_claims(m2, add)
    _remarks(e1, m1, m2, add)
    return out


def _exp1_claims(m1: dict[str, dict[str, Any]], add: Callable[..., None]) -> None:
    """Experiment 1's claims: no bound and the box exceed ``q_max``, Eq. 8 is safe."""
    v = m1["none"]["max_violation"]
    worst = int(np.argmax(m1["none"]["max_violation_per_joint"])) + 1
    add("exp1_none_exceeds", "Exp. 1, no position bound: the joint exceeds q_max",
        v > EXCEED_TOL, f"max violation {v:.4f} rad (joint {worst})")
    b = m1["box"]
    add("exp1_box_infeasible_exceeds", "Exp. 1, box: the QP becomes infeasible and the "
        "joint exceeds q_max anyway", b["infeasible_steps"] > 0 and b["max_violation"]
        > EXCEED_TOL, f"{b['infeasible_steps']} infeasible steps from t = "
        f"{b['first_infeasible_time_s']} s, max violation {b['max_violation']:.4f} rad")
    q = m1["eq8"]
    add("exp1_eq8_safe", "Exp. 1, Eq. 8: never infeasible, never exceeds any limit",
        q["infeasible_steps"] == 0 and q["max_violation"] <= NEVER_TOL,
        f"{q['infeasible_steps']} infeasible, {q['fallback_steps']} fallback steps, max "
        f"violation {q['max_violation']:.2e} rad")


def _exp2_claims(m2: dict[str, dict[str, Any]], add: Callable[..., None]) -> None:
    """Experiment 2's claims: all safe, tracking improves with h, h = 4 holds the reference."""
    inf2 = sum(m["infeasible_steps"] for m in m2.values())
    viol2 = max(m["max_violation"] for m in m2.values())
    add("exp2_all_safe", "Exp. 2: every run feasible, no limit exceeded",
        inf2 == 0 and viol2 <= NEVER_TOL,
        f"{inf2} infeasible steps in total, max violation {viol2:.2e} rad")
    rms = [m2[k]["rms_tracking_error"][0] for k in ("eq8", "h3", "h4")]
    add("exp2_tracking_order", "Exp. 2, joint 1: tracking error eq8 > h = 3 > h = 4",
        rms[0] > rms[1] > rms[2],
        "RMS " + ", ".join(f"{k} {1e3 * x:.3f} mrad" for k, x in zip(("eq8", "h3", "h4"), rms,
                                                                    strict=True)))
    inside = m2["h4"]["reference_inside_set"][0]
    add("exp2_h4_contains_reference", "Exp. 2: the h = 4 polygon contains the whole "
        "reference of joint 1", inside, f"reference inside h = 4: {inside}; inside h = 3: "
        f"{m2['h3']['reference_inside_set'][0]}; inside Eq. 8: "
        f"{m2['eq8']['reference_inside_set'][0]}")


def _remarks(e1: dict[str, RunResult], m1: dict[str, dict[str, Any]],
             m2: dict[str, dict[str, Any]], add: Callable[..., None]) -> None:
    """The paper's statements about the setting (joints 6 and 3, the maximal set)."""
    v6 = m1["none"]["max_violation_per_joint"][5]
    add("exp1_joint6_exceeds", "Exp. 1, no position bound: joint 6 also exceeds its limit",
        v6 > EXCEED_TOL, f"joint 6 max violation {v6:.2e} rad, highest MPC position "
        f"{float(e1['none'].q_mpc[:, 5].max()):.4f} rad (limit "
        f"{float(e1['none'].limits.q_max[5]):g})", kind="remark")
    out_max = m1["none"]["reference_inside_maximal"]
    add("exp1_reference_outside_maximal", "Exp. 1: the references of joints 1 and 6 leave "
        "the maximal set", not out_max[0] and not out_max[5],
        f"inside the maximal set per joint: {out_max}", kind="remark")
    j3 = m2["eq8"]["reference_inside_set"][2]
    add("exp2_joint3_between", "Exp. 2: joint 3's reference lies between Eq. 7 and Eq. 8",
        m2["eq8"]["reference_inside_maximal"][2] and not j3,
        f"joint 3 reference inside Eq. 8: {j3}", kind="remark")
