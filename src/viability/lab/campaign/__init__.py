r"""Closed-loop fuzz campaigns: the guarantee tried as an adversary would.

The promise of the library is one sentence: a joint whose state is in a certified set stays
inside its limits for ever, at and between samples, whatever the reference and whatever the
solver returns. A campaign draws random closed loops and checks it at every step:

* **limits** over many orders of magnitude (:func:`draw_limits`: ranges 1e-4…10 rad, some too
  short to reach their velocity cap, offsets up to ±1e3 rad, speeds 1e-3…10 rad/s,
  accelerations 1e-1…1e3 rad/s², each side asymmetric by up to 100×), periods 1…200 ms,
  ``h = 2…12`` sides, both integration schemes;
* **references** that push at the limits (:func:`reference`): steps to targets up to half a
  range beyond the limits, sines and ramps faster than the velocity limits allow, and
  bang-bang demands of ten times the acceleration limits;
* **a start** anywhere in the certified set, its boundary often (vertices of the set);
* **an exact plant**: the double integrator of the scheme, stepped in floating point as a
  user's simulator would;
* **faults**: the controller's wish is replaced, on random steps, by NaN, ±inf, ±1e300 or a
  plausible but wrong value.

The oracle is independent of the library's closed forms: the position's extremes over a
period are those of the explicit parabola (or of the segment, velocity scheme), and a
violation is any excess over a limit, however small (``> 0``, no tolerance). A run also
counts the steps where its state was inside the certified set with an empty admissible
interval (must be 0) and every exception (must be 0). :func:`one_step_run` tries the one-step
recipe (:func:`~viability.certify.safe_input` on a saturated-PD wish); :func:`mpc_run` tries
:class:`~viability.mpc.JointSpaceMPC` (two joints, every position mode, sampled and
continuous polygons, terminal-only, both backends) with a :class:`FaultyBackend` that makes
the solver raise, return NaN, stop at its iteration cap, claim infeasibility, or return
plausible garbage marked "solved"; :func:`run_campaign` runs many of one kind
(``kind="onestep"`` or ``"mpc"``), in parallel processes, and sums them up.

Modules: :mod:`~viability.lab.campaign.cases` (what is drawn),
:mod:`~viability.lab.campaign.oracle` (the exact plant and the excess over a limit),
:mod:`~viability.lab.campaign.runs` (the runs), :mod:`~viability.lab.campaign.summary` (what
``viability campaign`` prints). ``viability campaign`` (or ``python -m viability.lab.campaign``,
the same command) runs the long campaign.
"""

from viability.lab.campaign.cases import (
    FAULTS,
    HUGE_WISH,
    REFERENCES,
    Case,
    draw_case,
    draw_limits,
    inject,
    reference,
    start_state,
)
from viability.lab.campaign.oracle import excursion, plant_step, violation
from viability.lab.campaign.runs import (
    KINDS,
    MPC_VARIANTS,
    SOLVER_FAULTS,
    FaultyBackend,
    Outcome,
    mpc_campaign,
    mpc_run,
    one_step_run,
    run_campaign,
)
from viability.lab.campaign.summary import campaign_report

__all__ = [
    "FAULTS",
    "HUGE_WISH",
    "KINDS",
    "MPC_VARIANTS",
    "REFERENCES",
    "SOLVER_FAULTS",
    "Case",
    "FaultyBackend",
    "Outcome",
    "campaign_report",
    "draw_case",
    "draw_limits",
    "excursion",
    "inject",
    "mpc_campaign",
    "mpc_run",
    "one_step_run",
    "plant_step",
    "reference",
    "run_campaign",
    "start_state",
    "violation",
]
