"""The paper's experiments: reference, low-level loop, the UR10 closed-loop runs, Tables 1–2.

:mod:`~viability.lab.paper.trajectory` (the reference of Eq. 33), :mod:`~viability.lab.paper.loop`
(the joints' low-level loop), :mod:`~viability.lab.paper.experiments` (experiments 1–2, their
metrics and the paper's claims), :mod:`~viability.lab.paper.tables` (Tables 1–2) and
:mod:`~viability.lab.paper.report` (the reproduction report of ``viability reproduce``).

Examples:
    >>> from viability.lab.paper import trapezoid
    >>> float(trapezoid(1.0, t_end=2.0, f=0.3)[0])
    0.5
"""

from viability.lab.paper.experiments import (
    EXCEED_TOL,
    EXPERIMENTS,
    NEVER_TOL,
    RunResult,
    accel_fraction_scan,
    mode_config,
    reference_properties,
    run_all,
    run_experiment,
    simulate,
)
from viability.lab.paper.loop import LowLevelLoop
from viability.lab.paper.trajectory import DEFAULT_ACCEL_FRACTION, LineReference, trapezoid

__all__ = [
    "DEFAULT_ACCEL_FRACTION",
    "EXCEED_TOL",
    "EXPERIMENTS",
    "NEVER_TOL",
    "LineReference",
    "LowLevelLoop",
    "RunResult",
    "accel_fraction_scan",
    "mode_config",
    "reference_properties",
    "run_all",
    "run_experiment",
    "simulate",
    "trapezoid",
]
