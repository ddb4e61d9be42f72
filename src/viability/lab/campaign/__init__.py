"""Closed-loop fuzz campaigns (:mod:`viability.lab.campaign.runs`)."""

from viability.lab.campaign.runs import (
    FAULTS,
    MPC_VARIANTS,
    REFERENCES,
    SOLVER_FAULTS,
    Case,
    FaultyBackend,
    Outcome,
    draw_case,
    draw_limits,
    excursion,
    mpc_campaign,
    mpc_run,
    one_step_run,
    plant_step,
    reference,
    run_campaign,
    violation,
)

__all__ = ["FAULTS", "MPC_VARIANTS", "REFERENCES", "SOLVER_FAULTS", "Case", "FaultyBackend",
           "Outcome", "draw_case", "draw_limits", "excursion", "mpc_campaign", "mpc_run",
           "one_step_run", "plant_step", "reference", "run_campaign", "violation"]
