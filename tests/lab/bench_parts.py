"""Synthetic ``batch`` and ``realtime`` parts of a results file, shaped as the runner writes them.

The figures are those of a quick run (AMD EPYC, 2 shared cores, 2026-12-23), rounded; the
tests change one figure and look for it on the page.
"""

from __future__ import annotations

import copy
from typing import Any

_SIZE = {"1": (225e-6, 8.6e-6), "256": (649e-6, 19.1e-6), "4096": (6.05e-3, 167.4e-6)}


def batch_part(libraries: tuple[str, ...] = ("numpy", "torch", "jax")) -> dict[str, Any]:
    """A ``batch`` part holding ``libraries``, each with the quick run's three batch sizes."""
    out: dict[str, Any] = {"machine": {"cpu": "X", "cores": 2},
                           "robot": "panda (example-robot-data)", "joints": 7, "sides": 4,
                           "period": 0.008, "sizes": [1, 256, 4096], "rounds": 3,
                           "quick": True, "torch_threads": 1 if "torch" in libraries else None,
                           "target": {"joint_steps_per_s": 14e6, "clip_ratio": 1.5}}
    for k, lib in enumerate(libraries):
        by: dict[str, Any] = {}
        for B, (step, clip) in _SIZE.items():
            step *= 1 + k  # each library a little slower than the one before
            by[B] = {"step_s": step, "clip_s": clip, "joint_steps_per_s": 7 * int(B) / step,
                     "clip_ratio": step / clip}
        by["clip_ratio"] = by["4096"]["clip_ratio"]
        out[lib] = by
    ref = out.get("numpy", {}).get("4096")
    out["met"] = None if ref is None else {
        "joint_steps_per_s": ref["joint_steps_per_s"] >= 14e6, "clip_ratio": ref["clip_ratio"]
        <= 1.5}
    return out


_STRESS: dict[str, Any] = {
    "median_s": 95.0e-6, "p99_s": 182.7e-6, "max_s": 564.6e-6, "python_median_s": 306.4e-6,
    "python_p99_s": 468.7e-6, "python_max_s": 1.97e-3, "floor_median_s": 54.0e-6,
    "floor_p99_s": 136.4e-6, "floor_max_s": 463.1e-6, "cpu_p99_s": 182.7e-6,
    "python_cpu_p99_s": 445.2e-6, "fallback_steps": 0, "python_fallback_steps": 0,
    "max_abs_du": 0.0, "same_status": True, "steps": 1500, "repeats": 1,
    "first_step_s": 503.7e-6, "first_step_again_s": 422.5e-6, "alone_median_s": 76.9e-6,
    "alone_p99_s": 159.9e-6, "python_alone_median_s": 291.1e-6, "python_alone_p99_s": 577.2e-6,
    "median_ratio": 0.31, "p99_ratio": 0.39, "max_ratio": 0.29, "cpu_p99_ratio": 0.41,
    "floor_ratio": 1.76, "first_step_ratio": 1.19}


def _jerk_run(scenario: str, p99: float, control_p99: float) -> dict[str, Any]:
    return {"scenario": scenario, "steps": 2600, "median_s": 450e-6, "p99_s": p99,
            "max_s": 4.8e-3, "python_median_s": 720e-6, "python_p99_s": 1.16e-3,
            "python_max_s": 5.0e-3, "median_ratio": 0.625, "first_s": 610e-6,
            "python_first_s": 900e-6, "first_hot_s": 567e-6, "first_iterations": 5,
            "iterations_p99": 7.0, "iterations_max": 13, "not_solved_steps": 0,
            "same_jerks_steps": 2600, "construct_given_polytopes_s": 11.4e-3,
            "control": {"median_s": 430e-6, "p99_s": control_p99, "max_s": 4.6e-3},
            "compiled": True, "python_compiled": False}


def realtime_part(jerk: bool = False, control_p99: float = 760e-6) -> dict[str, Any]:
    """A ``realtime`` part (a quick run's: no ``jerk`` unless asked for)."""
    out: dict[str, Any] = {
        "stress": copy.deepcopy(_STRESS), "construct_s": 0.6, "import_s": 1.05,
        "fresh_process": {"import_s": 1.05, "construct_s": 0.6, "core": "compiled"},
        "construct_python_s": 0.0606, "construct_first_in_process_s": 0.0695,
        "construct_warm_s": 0.0271,
        "targets": {"median_ratio": 0.3, "p99_ratio": 0.4, "floor_ratio": 2.0},
        "onestep7_s": 2.89e-6, "onestep7_python_s": 23.6e-6, "onestep7_ratio": 23.6 / 2.89,
        "onestep7_other_s": {"compiled_velocity_box": 2.93e-6, "compiled_braking": 2.8e-6,
                             "compiled_inside": 2.13e-6},
        "onestep7_compiled": True, "onestep7_construct_s": 1.14e-3,
        "onestep7_checked": "64/64", "onestep7_met": True}
    if jerk:
        ramp, step = _jerk_run("ramp", 717e-6, control_p99), _jerk_run("step", 782e-6,
                                                                        control_p99)
        out["jerk"] = {**{k: ramp[k] for k in ("median_s", "p99_s", "max_s", "python_median_s",
                                               "python_p99_s", "python_max_s", "median_ratio",
                                               "first_s", "first_hot_s")},
                       "construct_s": 27.5, "interval7_s": 3.2e-6,
                       "interval7_python_s": 215.6e-6, "interval7_checked": "64/64",
                       "control": ramp["control"], "met": {"p99": False, "max": False},
                       "runs": [ramp, step]}
    return out
