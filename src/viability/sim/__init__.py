"""Deprecated alias of :mod:`viability.lab.paper` and the other modules of the lab.

Kept for one release. ``viability.sim`` moved into the lab wing: the experiments to
:mod:`viability.lab.paper` (``experiments``, ``trajectory``, ``loop``, ``tables``), the
campaign to :mod:`viability.lab.campaign`, the demos to :mod:`viability.lab.demos`
(``ik_demo`` is :mod:`~viability.lab.demos.ik`, ``jerk_demo`` :mod:`~viability.lab.demos.jerk`).
Every name this package and its modules had is forwarded to its new home with a
:class:`DeprecationWarning` naming the new path. The old modules are registered as aliases of
the same kind (no file: their old files moved), so ``import viability.sim.experiments`` works;
``viability.sim.campaign`` is a file of its own, so that ``python -m viability.sim.campaign``
still runs.
"""

import sys
import types

from viability._deprecation import moved_names

__all__ = ["DEFAULT_ACCEL_FRACTION", "EXCEED_TOL", "EXPERIMENTS", "NEVER_TOL", "LineReference",
           "LowLevelLoop", "RunResult", "accel_fraction_scan", "mode_config",
           "reference_properties", "run_all", "run_experiment", "simulate", "trapezoid"]

#: Old module -> its new home and the names it had (its ``__all__``, and those it was used for).
_MOVED: dict[str, tuple[str, tuple[str, ...]]] = {
    "experiments": ("viability.lab.paper.experiments", (
        "EXCEED_TOL", "EXPERIMENTS", "LOOP_GAIN", "NEVER_TOL", "SETTLE", "RunResult",
        "accel_fraction_scan", "accel_fraction_windows", "evaluate_claims", "mode_config",
        "reference_exit", "reference_properties", "run_all", "run_experiment", "simulate")),
    "trajectory": ("viability.lab.paper.trajectory",
                   ("DEFAULT_ACCEL_FRACTION", "LineReference", "trapezoid")),
    "loop": ("viability.lab.paper.loop", ("LowLevelLoop",)),
    "tables": ("viability.lab.paper.tables", ("compute_tables",)),
    "ik_demo": ("viability.lab.demos.ik", (
        "JOINTS", "LIMITED", "PANDA_ACCELERATIONS", "PANDA_LIMITS_YAML", "PERIOD", "QUICK_STEPS",
        "SCHEME", "STACKS", "STEPS", "VARIANTS", "IKDemo", "IKRun", "format_table",
        "panda_constraints", "panda_mujoco_model", "panda_urdf", "reference", "run_demo",
        "run_stack")),
    "jerk_demo": ("viability.lab.demos.jerk", (
        "PANDA", "SCENARIOS", "VARIANTS", "DemoResult", "panda_jerk_limits", "panda_reference",
        "run_demo", "run_variant", "violations")),
}


def _alias(name: str) -> types.ModuleType:
    """``viability.sim.NAME``: a deprecated alias of its new home, like this package."""
    new, names = _MOVED[name]
    old = f"{__name__}.{name}"
    module = types.ModuleType(old, f"Deprecated alias of :mod:`{new}`, kept for one release.")
    vars(module).update(__all__=list(names),
                        __getattr__=moved_names(old, dict.fromkeys(names, new)))
    return sys.modules.setdefault(old, module)


globals().update({name: _alias(name) for name in _MOVED})
__getattr__ = moved_names(__name__, dict.fromkeys(__all__, "viability.lab.paper"))
