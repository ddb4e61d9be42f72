"""The report's data: everything ``results.json`` holds, computed from the runs, JSON-ready.

:func:`results_data` assembles the document (settings read from the runs' configurations,
the metrics of every run, the claims, Tables 1–2, the f scan, the certificates of the paper's
polygons, the sensitivity re-runs, the machine); :func:`sensitivity` re-runs every claim for
other f and joint lags (:data:`SENSITIVITY_F`, :data:`SENSITIVITY_LAG`).
"""

from __future__ import annotations

import os
import platform
from collections.abc import Callable
from typing import Any

import numpy as np

from viability.certify import joint_tolerance
from viability.lab.bench.machine import cpu_model, load_average
from viability.lab.paper import EXCEED_TOL, EXPERIMENTS, NEVER_TOL, RunResult, run_all
from viability.lab.paper.experiments import (
    LOOP_GAIN,
    SETTLE,
    accel_fraction_windows,
    evaluate_claims,
    reference_exit,
)
from viability.lab.paper.report.captions import FIGURES
from viability.limits import RobotLimits
from viability.mpc.controller import PLAN_TOL
from viability.paper import MPC_PERIOD, Q_END, Q_START, ur10_limits
from viability.sets import linear_set, optimal_polygon

__all__ = ["F_SCAN", "SENSITIVITY_F", "SENSITIVITY_LAG", "certification", "machine",
           "results_data", "sensitivity"]

#: Acceleration fractions of the f-sensitivity section.
SENSITIVITY_F: tuple[float, ...] = (0.2, 0.225, 0.25, 0.35)
#: Joint lags [s] of the low-level-loop sensitivity section.
SENSITIVITY_LAG: tuple[float, ...] = (0.02,)
#: The f scan of the 'Choice of f' section: 0.05 to 0.5, step 0.005.
F_SCAN: tuple[float, ...] = tuple(round(0.05 + 0.005 * k, 4) for k in range(91))

_Results = dict[str, dict[str, RunResult]]


def sensitivity(f: float, lag: float, tick: Callable[[str], None]) -> dict[str, Any]:
    """Every claim re-run for each f of :data:`SENSITIVITY_F` and lag of :data:`SENSITIVITY_LAG`.

    Args:
        f: The main runs' acceleration fraction (the lag re-runs use it).
        lag: The main runs' joint lag [s] (the f re-runs use it).
        tick: Called with a label after each re-run.

    Returns:
        ``{"f": {str(f): row}, "lag": {str(lag): row}}``, rows as :func:`_sensitivity_row`.
    """
    sens: dict[str, Any] = {"f": {}, "lag": {}}
    for fv in SENSITIVITY_F:
        sens["f"][str(fv)] = _sensitivity_row(run_all(f=fv, lag=lag))
        tick(f"f = {fv}")
    for lv in SENSITIVITY_LAG:
        sens["lag"][str(lv)] = _sensitivity_row(run_all(f=f, lag=lv))
        tick(f"lag = {lv}")
    return sens


def machine() -> str:
    """The CPU, logical cores, Python and the 1-minute load average, in one line."""
    load = load_average()
    return (f"{cpu_model()}, {os.cpu_count()} logical cores, Python "
            f"{platform.python_version()}, load average "
            f"{'unknown' if load is None else f'{load[0]:.2f}'}")


def results_data(results: _Results, *, started: str, f: float, lag: float, quick: bool,
                 claims: list[dict[str, Any]], tables: list[dict[str, Any]],
                 scan: list[dict[str, Any]], polygons: list[dict[str, Any]],
                 sens: dict[str, Any], words: dict[str, Any]) -> dict[str, Any]:
    """The document ``results.json`` holds, but the captions and the wall time.

    Args:
        results: The main runs (:func:`~viability.lab.paper.run_all`).
        started: When the report started (UTC, ``%Y-%m-%d %H:%M:%S UTC``).
        f: Acceleration fraction of the main runs.
        lag: Joint lag of the main runs [s].
        quick: Whether the sensitivity re-runs were skipped.
        claims: :func:`~viability.lab.paper.experiments.evaluate_claims` of ``results``.
        tables: :func:`~viability.lab.paper.tables.compute_tables`.
        scan: :func:`~viability.lab.paper.accel_fraction_scan` over :data:`F_SCAN`.
        polygons: :func:`certification`.
        sens: :func:`sensitivity` (empty when ``quick``).
        words: What the figures say (:func:`~viability.lab.paper.report.figures.run_figures`).
    """
    return {
        "paper": "Faroni et al., Viability and Feasibility of Constrained Kinematic Control of "
                 "Manipulators, Robotics 2018",
        "generated_utc": started,
        "settings": _run_settings(results, f, lag),
        "experiments": {name: {"t_end": EXPERIMENTS[name][0],
                               "runs": {m: r.metrics() for m, r in runs.items()}}
                        for name, runs in results.items()},
        "claims": claims,
        "tables": tables,
        "accel_fraction_scan": scan,
        "polygons": polygons,
        "sensitivity": sens,
        "figures": dict(FIGURES),
        "figure_text": words,
        "machine": machine(),
        "quick": quick,
        "main_run": _sensitivity_row(results),
        "f_windows": accel_fraction_windows(scan),
        "reference_exit": reference_exit(f),
    }


def certification() -> list[dict[str, Any]]:
    """Continuous-time polygons certified for the sampled system at T, and vs sampled_polygon."""
    from viability.certify import certify_polygon, sampled_polygon

    rows = []
    for i, j in enumerate(ur10_limits()):
        for label, poly in (("eq8", linear_set(j)), ("h3", optimal_polygon(j, 3)),
                            ("h4", optimal_polygon(j, 4))):
            cert = certify_polygon(poly, j, MPC_PERIOD, tol=0.0)  # the paper's, exactly
            row: dict[str, Any] = {"joint": i + 1, "set": label, "viable_at_T": bool(cert.viable),
                                   "worst_margin": _finite(cert.worst_margin),
                                   "area": poly.area}
            if label != "eq8":
                s = sampled_polygon(j, int(label[1:]), MPC_PERIOD)
                row["sampled_area"] = s.area
                row["area_loss_sampled"] = (poly.area - s.area) / poly.area
            rows.append(row)
    return rows


def _finite(x: Any) -> float | None:
    """A JSON-safe float (None for inf/NaN)."""
    v = float(x)
    return v if np.isfinite(v) else None


def _claims_summary(results: _Results) -> dict[str, bool]:
    return {c["id"]: c["holds"] for c in evaluate_claims(results)}


def _sensitivity_row(results: _Results) -> dict[str, Any]:
    m = {f"{e}/{k}": r.metrics() for e, runs in results.items() for k, r in runs.items()}
    return {
        "claims": _claims_summary(results),
        "exp1_violation_j1": {k: m[f"exp1/{k}"]["max_violation_per_joint"][0]
                              for k in ("none", "box", "eq8")},
        "exp1_box_infeasible_steps": m["exp1/box"]["infeasible_steps"],
        "exp2_rms_j1": {k: m[f"exp2/{k}"]["rms_tracking_error"][0] for k in ("eq8", "h3", "h4")},
        "max_violation_viable_modes": max(m[k]["max_violation"] for k in
                                          ("exp1/eq8", "exp2/eq8", "exp2/h3", "exp2/h4")),
        "exp1_none_peak_q_j1": float(results["exp1"]["none"].q_meas[:, 0].max()),
        "exp2_ref_inside_h3_j1": m["exp2/h3"]["reference_inside_set"][0],
        "max_measured_minus_mpc": max(x["max_measured_minus_mpc"] for x in m.values()),
    }


def _run_settings(results: _Results, f: float, lag: float
                  ) -> dict[str, Any]:
    """The settings the runs used, read from their configurations and limits.

    Args:
        results: The runs of :func:`~viability.lab.paper.run_all`.
        f: Acceleration fraction of the trapezoid.
        lag: Joint velocity-tracking lag [s].

    Returns:
        ``period`` [s], ``horizon``, ``lam``, ``f``, ``lag`` [s], ``kp`` [1/s], ``settle`` [s],
        ``solver``, ``screen``, ``polygon_kind``, ``tol``, ``plan_tol``, ``allowance_q`` [rad],
        ``exceed_tol`` and ``never_tol`` [rad], ``limits`` (:func:`_limits_dict`), ``q_start``
        and ``q_end`` [rad].
    """
    runs = [r for block in results.values() for r in block.values()]
    cfg, lim = runs[0].config, runs[0].limits
    kinds = sorted({r.config.polygon_kind for r in runs
                    if r.config.position_mode == "polygon" and r.config.polygons is None})
    return {"period": cfg.period, "horizon": cfg.horizon, "lam": cfg.lam, "f": f, "lag": lag,
            "kp": LOOP_GAIN, "settle": SETTLE,
            "solver": ", ".join(sorted({r.config.solver for r in runs})),
            "screen": any(r.config.screen for r in runs), "polygon_kind": ", ".join(kinds),
            "tol": cfg.tol, "plan_tol": PLAN_TOL,
            "allowance_q": joint_tolerance(lim.joint(0), cfg.period, cfg.tol).q,
            "exceed_tol": EXCEED_TOL, "never_tol": NEVER_TOL, "limits": _limits_dict(lim),
            "q_start": [float(x) for x in Q_START], "q_end": [float(x) for x in Q_END]}


def _limits_dict(lim: RobotLimits) -> dict[str, list[float]]:
    """The runs' limits, JSON-ready: ``q_min`` … ``a_max`` per joint [rad, rad/s, rad/s²]."""
    return {k: [float(x) for x in getattr(lim, k)]
            for k in ("q_min", "q_max", "v_min", "v_max", "a_min", "a_max")}
