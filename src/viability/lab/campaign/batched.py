r"""The one-step campaign run batched: many closed loops at once through the batch filter.

:func:`batched_one_step_run` runs the closed loops of :func:`~viability.lab.campaign.runs.
one_step_run` — the same drawn cases, the same saturated-PD or bang-bang wishes, the same
faults, the same float plant — but every step of every loop takes its input from one call of
:meth:`BatchStepBounds.project_acceleration <viability.certify.batch.BatchStepBounds.
project_acceleration>` on the stacked states of the whole batch (numpy; one environment per
loop, each with its own limits and polygon), instead of :func:`~viability.certify.safe_input`
on one state. The same exact oracle (:mod:`~viability.lab.campaign.oracle`) judges every step
of every loop, and the same counts come out (an :class:`~viability.lab.campaign.runs.Outcome`):
violations, empty boxes where the state is exactly inside the certified set (the batch box,
:meth:`~viability.certify.batch.BatchStepBounds.acceleration_box`), steps ending outside it,
exceptions, refusals, warnings.

**What is batched.** The batch filter shares one period, scheme and tolerance among its
environments, while every drawn case has a period of its own (log-uniform over 1 µs…10 s):
cases are grouped by ``(period, scheme)`` and each group is one filter (a group of drawn
cases is almost always one case). So that a batch is a batch, each case runs ``replicas``
closed loops side by side: replica 0 is exactly the loop of :func:`one_step_run` (its start,
reference, gains and faults from the case's seed), replica ``r > 0`` draws its own from the
stream ``(seed, r)``. With ``replicas=1`` a batched campaign repeats the unbatched one step
for step (the batch filter equals :func:`safe_input` on these states: the tests check the
counts are equal). No drawn one-step case is beyond the batch filter (sampled polygons of
``h = 2…50`` sides, both schemes, deceleration limits folded into the controller's limits):
none is skipped; the count of skipped cases stays in :data:`SKIPPED` for the record.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from viability.certify import StepBounds, sampled_polygon
from viability.certify.batch import BatchStepBounds
from viability.lab.campaign.cases import Case, draw_case, inject, reference, start_state
from viability.lab.campaign.oracle import ExactJoint, ExactSet, plant_step, to_float
from viability.lab.campaign.runs import Outcome, _build, _cases, _counting_warnings, _lost
from viability.limits import RobotLimits
from viability.sets import ConvexPolygon

__all__ = ["SKIPPED", "batched_job", "batched_one_step_run"]

#: Case kinds the batch filter cannot take, and so skips (none among the one-step cases).
SKIPPED: tuple[str, ...] = ()


@dataclass
class _Loop:
    """One closed loop of a batch: its case, exact judges, reference, gains and stream."""

    case: Case
    joint: ExactJoint
    cert: ExactSet
    ref: NDArray[np.float64]
    w: float
    zeta: float
    rng: np.random.Generator
    label: str
    q: float
    v: float
    live: bool = True


def _loop(case: Case, poly: ConvexPolygon, steps: int, replica: int) -> _Loop:
    """The draws of one loop in :func:`one_step_run`'s order (replica 0: its very draws)."""
    lim, T = case.controlled, case.period
    rng = np.random.default_rng(case.seed if replica == 0 else [case.seed, replica])
    q, v = (float(c) for c in start_state(poly, rng, lim, T, case.start))
    ref = reference(case.reference, lim, T, steps, rng)
    a_abs = max(-lim.a_min, lim.a_max)
    w = min(math.sqrt(a_abs / lim.q_range) * rng.uniform(0.3, 3.0), 0.5 / T)
    zeta = rng.uniform(0.2, 2.0)
    return _Loop(case=case, joint=ExactJoint(case.limits, T, case.integration,
                                             case.deceleration),
                 cert=ExactSet(poly, lim, T), ref=ref, w=w, zeta=float(zeta), rng=rng,
                 label=f"{case.integration}/{case.fault}", q=q, v=v)


def batched_one_step_run(cases: Sequence[Case], steps: int, replicas: int = 1) -> Outcome:
    """Run ``replicas`` one-step loops of every case, batched by period and scheme.

    Args:
        cases: The cases (as :func:`~viability.lab.campaign.runs.one_step_run` takes them).
        steps: Steps per loop.
        replicas: Closed loops per case (>= 1); replica 0 is :func:`one_step_run`'s.

    Returns:
        The summed :class:`~viability.lab.campaign.runs.Outcome`: ``runs`` counts loops
        (cases × replicas, refused cases once each). Never raises.

    Raises:
        ValueError: ``replicas`` or ``steps`` < 1.
    """
    if replicas < 1 or steps < 1:
        raise ValueError(f"replicas and steps must be >= 1, got replicas={replicas!r}, "
                         f"steps={steps!r}")
    total = Outcome()
    groups: dict[tuple[float, str], list[tuple[Case, ConvexPolygon]]] = {}
    for case in cases:
        built = Outcome()  # the construction's time and warnings; a refusal is a run
        poly = _build(built, lambda c=case: sampled_polygon(  # type: ignore[misc]
            c.controlled, c.sides, c.period, integration=c.integration), str(case))
        built.runs = int(poly is None)
        total.add(built)
        if poly is not None:
            groups.setdefault((case.period, case.integration), []).append((case, poly))
    for members in groups.values():
        total.add(_group(members, steps, replicas))
    return total


def _group(members: list[tuple[Case, ConvexPolygon]], steps: int, replicas: int) -> Outcome:
    """The loops of the cases of one period and scheme, one batch filter for all.

    Each case's :class:`~viability.certify.StepBounds` is built here, as ``one_step_run``
    builds it in its loop (a failure is an exception, not a refusal).
    """
    out = Outcome(runs=len(members) * replicas)
    where = f"batch of {len(members)} case(s) x {replicas}: {members[0][0]}"
    try:
        with _counting_warnings(out):
            loops = [_loop(c, p, steps, r) for c, p in members for r in range(replicas)]
            one = [StepBounds([p], RobotLimits.from_joints([c.controlled]), c.period,
                              integration=c.integration) for c, p in members]
            bb = BatchStepBounds.from_bounds([b for b in one for _ in range(replicas)])
            for lp in loops:
                out.ran[lp.label] = out.ran.get(lp.label, 0) + 1
                out.decel_runs += int(lp.case.deceleration is not None)
            _batch_loop(loops, bb, steps, out)
    except Exception as e:
        out.fail(e, where)
    return out


def _batch_loop(loops: list[_Loop], bb: BatchStepBounds, steps: int, out: Outcome) -> None:
    """Step every live loop together; judge each step exactly (as ``_one_step_loop`` does)."""
    T = bb.period
    for k in range(steps):
        live = [lp for lp in loops if lp.live]
        if not live:
            return
        x = np.array([[lp.q, lp.v] for lp in loops])
        b_lo, b_hi = bb.acceleration_box(x)
        wish = np.empty(len(loops))
        for i, lp in enumerate(loops):
            if not lp.live:
                wish[i] = 0.0
                continue
            lim = lp.case.controlled
            if lp.cert.contains(lp.q, lp.v) and not b_lo[i, 0] <= b_hi[i, 0]:
                if not out.empty_inside:
                    out.note(f"empty inside at step {k}, x = ({lp.q!r}, {lp.v!r}): batch box "
                             f"[{float(b_lo[i, 0])!r}, {float(b_hi[i, 0])!r}] | {lp.case}")
                out.empty_inside += 1
            a_abs = max(-lim.a_min, lim.a_max)
            raw = (10 * a_abs * math.copysign(1.0, lp.ref[k] - lp.q)
                   if lp.case.reference == "bang"
                   else lp.w * lp.w * (lp.ref[k] - lp.q) - 2 * lp.zeta * lp.w * lp.v)
            wish[i] = inject(lp.case.fault, raw, lim, lp.rng)
        u_all = bb.project_acceleration(x, wish[:, None])[0][:, 0]
        for i, lp in enumerate(loops):
            if not lp.live:
                continue
            q, v, u = lp.q, lp.v, float(u_all[i])
            q1, v1 = plant_step(q, v, u, T, lp.case.integration)
            out.steps += 1
            out.decel_steps += int(lp.case.deceleration is not None)
            excess = lp.joint.excess(q, v, u, q1, v1)
            if excess is None or excess > 0:
                out.violate(lp.label, to_float(excess), f"at step {k}, x = ({q!r}, {v!r}), "
                            f"u = {u!r} | {lp.case} (batched)", lp.case.deceleration is not None)
                if _lost(lp.case.controlled, q1, v1):
                    lp.live = False
                    continue
            if not lp.cert.contains(q1, v1):
                out.leave(lp.label, f"at step {k}: x = ({q!r}, {v!r}), u = {u!r} -> ({q1!r}, "
                          f"{v1!r}) | {lp.case} (batched)")
            lp.q, lp.v = q1, v1


def batched_job(args: tuple[int, int, int, int, bool], replicas: int = 1) -> Outcome:
    """One chunk of a batched one-step campaign: the cases ``start..stop-1`` of ``seed``.

    The cases are those of the one-step campaign (the same streams), so a batched campaign
    runs the unbatched campaign's cases.
    """
    seed, start, stop, steps, faults = args
    cases = [draw_case(rng, faults) for rng in _cases(seed, "onestep", start, stop)]
    return batched_one_step_run(cases, steps, replicas)
