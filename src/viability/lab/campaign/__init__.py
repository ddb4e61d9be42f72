r"""Closed-loop fuzz campaigns: the guarantee tried as an adversary would.

The promise of the library is one sentence: a joint whose state is in a certified set stays
inside its limits for ever, at and between samples, whatever the reference and whatever the
solver returns. A campaign draws random closed loops over the whole supported range and checks
it at every step, exactly:

* **limits** over the whole supported range (:func:`draw_limits`,
  :data:`viability.limits.SUPPORTED`): half robot-like (ranges 1e-4…10 rad, speeds
  1e-3…10 rad/s, accelerations 1e-1…1e3 rad/s²), half over every supported magnitude
  (1e-9…1e9), offsets up to ±1e9 rad with ranges down to the shortest the offset allows
  (2^20 units in the last place), some too short to reach their velocity cap, each side
  asymmetric by up to 100×; periods log-uniform over the supported 1 µs…10 s;
  ``h = 2…50`` sides; both integration schemes; on a share of the joints
  (:data:`~viability.lab.campaign.cases.DECEL_SHARE`) a ros2_control deceleration limit
  ``d ≠ a`` (:func:`draw_deceleration`: ``d < a`` and ``d > a``, over the same magnitudes,
  from a stream of the case's seed of its own), which the controller gets folded into its
  acceleration limits (:func:`~viability.limits.with_deceleration`) while the oracle judges
  every input against both bounds, ``a`` speeding up and ``d`` slowing down;
* **references** that push at the limits (:func:`reference`): steps to targets up to half a
  range beyond the limits, sines and ramps faster than the velocity limits allow, and
  bang-bang demands of ten times the acceleration limits;
* **a start** (:func:`start_state`, :data:`STARTS`): a vertex of the polygon, a vertex or a
  point on an edge of the *certified set* ``{A x <= b + 2h}`` itself (exactly on its boundary
  as far as doubles allow: :func:`boundary_state`), or a point inside;
* **a plant** stepped in floating point as a user's simulator would, its every step then
  judged in exact rational arithmetic (:mod:`~viability.lab.campaign.oracle`): the parabola's
  extreme between the samples, the velocity at the next sample, the input, and the state the
  float plant produced; a violation is any excess over a limit, however small (``> 0``);
* **faults**: the controller's wish is replaced, on random steps, by NaN, ±inf, ±1e300 or a
  plausible but wrong value (one-step runs); the MPC's solver raises, returns NaN, garbage,
  ±1e308 or a plan of the wrong shape marked solved, stops at its cap, claims infeasibility
  or returns an unknown status; and its first inputs are corrupted *after* the clip to the
  exact admissible interval (:func:`corrupt_after_clip`).

A run also counts the steps where its state was exactly inside the certified set with an
empty admissible interval or :class:`~viability.certify.StepBounds` box (must be 0), the steps
that end exactly outside it (must be 0), every exception (must be 0), and apart, the cases
the library refuses at construction with a :class:`~viability.errors.ViabilityError` (with
the time each refusal took: a slow refusal is a finding). :func:`one_step_run` tries the
one-step recipe (:func:`~viability.certify.safe_input` on a saturated-PD wish);
:func:`mpc_run` tries :class:`~viability.mpc.JointSpaceMPC` (two joints, every position mode
and set kind, :data:`MPC_VARIANTS`, both backends) with a :class:`FaultyBackend`;
:func:`run_campaign` runs many of one kind (``kind="onestep"`` or ``"mpc"``), in parallel
processes, and sums them up.

Modules: :mod:`~viability.lab.campaign.cases` (what is drawn),
:mod:`~viability.lab.campaign.batched` (the one-step loops of many cases through the batch
filter, :class:`~viability.certify.batch.BatchStepBounds`: ``run_campaign(..., batch=R)``,
``viability campaign --batched``),
:mod:`~viability.lab.campaign.oracle` (the exact judge), :mod:`~viability.lab.campaign.runs`
(the runs), :mod:`~viability.lab.campaign.summary` (what ``viability campaign`` prints),
:mod:`~viability.lab.campaign.sweep` (the range sweep: every vertex and edge point of a
certified set, both interval ends and the midpoint, judged by the same oracle;
``benchmarks/range_sweep.py``).
``viability campaign`` (or ``python -m viability.lab.campaign``, the same command) runs the
long campaign.
"""

from viability.lab.campaign.cases import (
    DECEL_SHARE,
    FAULTS,
    HUGE_WISH,
    REFERENCES,
    STARTS,
    Case,
    boundary_state,
    boundary_states,
    certified_vertices,
    decel_stream,
    draw_case,
    draw_deceleration,
    draw_limits,
    draw_period,
    inject,
    reference,
    start_state,
)
from viability.lab.campaign.oracle import (
    ExactJoint,
    ExactSet,
    exact_excess,
    excursion,
    judge_input,
    plant_step,
    violation,
)
from viability.lab.campaign.runs import (
    AFTER_CLIP_FAULTS,
    KINDS,
    MPC_FAULTS,
    MPC_VARIANTS,
    SOLVER_FAULTS,
    FaultyBackend,
    Outcome,
    corrupt_after_clip,
    mpc_campaign,
    mpc_run,
    one_step_run,
    run_campaign,
)
from viability.lab.campaign.summary import campaign_report

__all__ = [
    "AFTER_CLIP_FAULTS",
    "DECEL_SHARE",
    "FAULTS",
    "HUGE_WISH",
    "KINDS",
    "MPC_FAULTS",
    "MPC_VARIANTS",
    "REFERENCES",
    "SOLVER_FAULTS",
    "STARTS",
    "Case",
    "ExactJoint",
    "ExactSet",
    "FaultyBackend",
    "Outcome",
    "boundary_state",
    "boundary_states",
    "campaign_report",
    "certified_vertices",
    "corrupt_after_clip",
    "decel_stream",
    "draw_case",
    "draw_deceleration",
    "draw_limits",
    "draw_period",
    "exact_excess",
    "excursion",
    "inject",
    "judge_input",
    "mpc_campaign",
    "mpc_run",
    "one_step_run",
    "plant_step",
    "reference",
    "run_campaign",
    "start_state",
    "violation",
]
