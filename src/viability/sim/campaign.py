"""Deprecated alias of :mod:`viability.lab.campaign`, kept for one release.

Every name it had is forwarded with a :class:`DeprecationWarning` naming its new path, and
``python -m viability.sim.campaign`` still runs the campaign, with a warning: the command is
``viability campaign`` now.
"""

# ruff: noqa: F822 - the names of __all__ are forwarded by __getattr__, not defined here

import sys
import warnings

from viability._deprecation import moved_names

__all__ = [
    "FAULTS",
    "HUGE_WISH",
    "MPC_VARIANTS",
    "REFERENCES",
    "SOLVER_FAULTS",
    "Case",
    "FaultyBackend",
    "Outcome",
    "draw_case",
    "draw_limits",
    "excursion",
    "mpc_campaign",
    "mpc_run",
    "one_step_run",
    "plant_step",
    "reference",
    "run_campaign",
    "violation",
]

__getattr__ = moved_names("viability.sim.campaign",
                          dict.fromkeys(__all__, "viability.lab.campaign"))

if __name__ == "__main__":  # pragma: no cover - the long campaign, run by hand
    warnings.warn("python -m viability.sim.campaign is deprecated; run viability campaign",
                  DeprecationWarning, stacklevel=1)
    from viability.cli.main import main

    main(["campaign", *sys.argv[1:]])
