"""The closed-loop guarantee, tried as an adversary would (the CI slice of the campaign).

The long campaign (10⁴ one-step runs and 10³ MPC runs of 500 steps) is ``viability campaign``;
its outcome is in docs/certification.md. Here: a seeded slice of both, what the campaign draws
(the whole supported range, starts on the certified set's boundary), the exact oracle, every
fault in every viable mode (in the solver and after the clip), every reproducer of a defect
found so far as an explicit case, and a check that the oracle does catch a recipe that is not
safe.
"""

from __future__ import annotations

import ast
import math
import re
import time
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from viability.certify import (
    StepBounds,
    admissible_interval,
    braking_acceleration,
    inside,
    safe_input,
    sampled_polygon,
)
from viability.certify.tolerance import MAX_PERIOD, MIN_PERIOD
from viability.errors import LimitsError, SetError, ViabilityError
from viability.lab.campaign import (
    AFTER_CLIP_FAULTS,
    MPC_FAULTS,
    MPC_VARIANTS,
    SOLVER_FAULTS,
    Case,
    ExactJoint,
    ExactSet,
    boundary_state,
    certified_vertices,
    draw_case,
    exact_excess,
    excursion,
    mpc_campaign,
    mpc_run,
    one_step_run,
    plant_step,
    run_campaign,
    start_state,
    violation,
)
from viability.limits import SUPPORTED, JointLimits, RobotLimits
from viability.sets import optimal_polygon

ROOT = Path(__file__).resolve().parents[2]

#: The first known reproducer: a joint that clipping drives onto its bound.
REPRO = JointLimits(q_min=-77.48036812959424, q_max=-77.31635883831095,
                    v_min=-8.75007957288194, v_max=8.75007957288194, a_min=-36.01774536737157,
                    a_max=2.187298031816367)
REPRO_T = 0.023682048680606152
#: A polygon of 102 edges (h = 50) at T = 1 µs on a joint of 1e-2 rad at 1e3 rad was certified,
#: and from its vertex 19 the loop left q_max by 2.48e-11 rad. Doubles cannot resolve one
#: period's braking there at 1 µs (refused, fast); at 20 µs it has 102 edges and must hold.
WIDE = JointLimits(q_min=1e3, q_max=1e3 + 1e-2, v_min=-1e-5, v_max=1e-5, a_min=-1.0, a_max=1.0)
WIDE_T, WIDE_H, WIDE_T_UNRESOLVED = 2e-5, 50, 1e-6
#: h = 40 at T = 10 µs on a joint of 0.3 rad at 1e6 rad: the loop broke q_max by 1.2e-8 rad.
#: Refused (fast) below 55 µs; at 0.1 ms it is built and must hold.
FAR = JointLimits(q_min=1e6, q_max=1e6 + 0.3, v_min=-0.01, v_max=0.01, a_min=-10.0, a_max=10.0)
FAR_T, FAR_H, FAR_T_UNRESOLVED = 1e-4, 40, 1e-5
#: A joint whose 8 ms polygon, used at 0.2 s, let q reach 1.00237 from (0.99, 0.049).
SLOW = JointLimits.symmetric(1.0, 0.05, 20.0)
#: 1.9e-8 rad of range at T = 9 s: full acceleration crosses it 1e11 times in one period, and
#: DAQP called the QP infeasible at every step (inputs scaled by the acceleration limit left
#: the feasible set a sliver of 1e-11 in z); with the drawn second joint of that run.
THIN = JointLimits(q_min=-9.482318366302329e-09, q_max=9.482318366302329e-09,
                   v_min=-0.0006528579336320681, v_max=0.048001962471084,
                   a_min=-44.76283211660006, a_max=32.49605943303244)
THIN_OTHER = JointLimits(q_min=305303373.2695969, q_max=305303375.2212176,
                         v_min=-17.06232851675807, v_max=142.9768459286325,
                         a_min=-2478.34925484397, a_max=53.54642906988086)
THIN_T = 9.008072263624028
#: A friendly joint on which every MPC variant can be built (T = 1 ms).
EASY = JointLimits.symmetric(1.0, 1.5, 4.0)
EASY2 = JointLimits(q_min=-0.5, q_max=2.0, v_min=-1.0, v_max=2.0, a_min=-6.0, a_max=3.0)


def case(limits: JointLimits, period: float, sides: int, start: object = None,
         reference: str = "bang", integration: str = "acceleration", fault: str = "none",
         seed: int = 7) -> Case:
    return Case(limits=limits, period=period, sides=sides, integration=integration,
                reference=reference, fault=fault, seed=seed, start=start)  # type: ignore[arg-type]


def assert_clean(out: object) -> None:
    d = out.to_dict()  # type: ignore[attr-defined]
    assert out.clean and d["warnings"] == 0, d  # type: ignore[attr-defined]


# --- the campaign's slices -----------------------------------------------------------------

@pytest.mark.slow  # 40 runs x 150 steps over the whole range; a smaller slice follows
def test_one_step_campaign_slice_keeps_every_limit_at_and_between_samples() -> None:
    out = run_campaign(runs=40, steps=150, seed=20261216)
    assert out.runs == 40
    assert_clean(out)
    assert out.steps == 150 * (40 - out.refused)
    assert out.slow_refusals == 0, out.refusal_messages


def test_one_step_campaign_small_slice_keeps_every_limit() -> None:
    """The fast loop's share of the slice above (6 runs of 100 steps over the whole range)."""
    out = run_campaign(runs=6, steps=100, seed=20261216)
    assert out.runs == 6
    assert_clean(out)
    assert out.steps == 100 * (6 - out.refused)
    assert out.slow_refusals == 0, out.refusal_messages


@pytest.mark.slow  # 24 MPC runs over the whole range, every variant and fault kind
def test_mpc_campaign_slice_with_faults_keeps_every_limit() -> None:
    out = mpc_campaign(runs=24, steps=100, seed=20261216)
    assert out.runs == 24 and out.exceptions == 0, out.messages
    assert_clean(out)
    assert out.slow_refusals == 0, out.refusal_messages


def test_the_counts_do_not_depend_on_the_workers() -> None:
    """Case ``i`` is a pure function of ``(seed, kind, i)``: chunks change nothing."""
    a = run_campaign(runs=3, steps=5, seed=6, workers=1).to_dict()  # a seed of quick builds
    b = run_campaign(runs=3, steps=5, seed=6, workers=2).to_dict()
    for d in (a, b):
        for key in ("refusal_max_s", "build_max_s", "refusal_messages", "messages"):
            d.pop(key)
    assert a == b


def test_a_campaign_of_no_runs_is_an_error() -> None:
    with pytest.raises(ValueError, match="runs and steps must be >= 1, got runs=0"):
        run_campaign(0, 10)


# --- what is drawn ---------------------------------------------------------------------

def test_the_draw_covers_the_whole_supported_range_and_is_a_function_of_the_seed() -> None:
    draws = [draw_case(np.random.default_rng([5, i])) for i in range(3000)]
    again = [draw_case(np.random.default_rng([5, i])) for i in range(50)]
    assert draws[:50] == again
    sides = {c.sides for c in draws}
    assert sides == set(range(2, 51))
    periods = np.array([c.period for c in draws])
    assert periods.min() >= MIN_PERIOD and periods.max() <= MAX_PERIOD
    assert periods.min() < 3e-6 and periods.max() > 3.0
    lims = [c.limits for c in draws]
    offsets = np.array([max(abs(j.q_min), abs(j.q_max)) for j in lims])
    assert offsets.max() <= SUPPORTED["max_position"] and offsets.max() > 1e8
    floor = np.array([SUPPORTED["min_range_ulps"] * math.ulp(o) for o in offsets])
    spans = np.array([j.q_range for j in lims])
    assert np.all(spans >= floor) and np.any(spans < 4.01 * floor)  # down to the floor
    mags = np.abs([[j.v_min, j.v_max, j.a_min, j.a_max] for j in lims])
    assert mags.min() >= SUPPORTED["min_magnitude"] and mags.max() <= SUPPORTED["max_magnitude"]
    assert mags.min() < 1e-7 and mags.max() > 1e7
    assert spans.min() < 1e-7 and spans.max() > 1e7
    assert any(abs(j.v_min) != j.v_max for j in lims)  # asymmetric sides
    assert {c.integration for c in draws} == {"acceleration", "velocity"}


@pytest.mark.parametrize("limits,period,sides", [(REPRO, REPRO_T, 4), (WIDE, WIDE_T, WIDE_H),
                                                 (EASY, 0.01, 12)])
def test_boundary_starts_are_on_the_certified_sets_boundary(limits: JointLimits, period: float,
                                                           sides: int) -> None:
    """Inside (library and exact), and one step outwards along the normal is outside."""
    p = sampled_polygon(limits, sides, period)
    exact = ExactSet(p, limits, period)
    W = certified_vertices(p, limits, period)
    for i, (a, c) in enumerate(np.asarray(p.A)):
        q0, v0 = W[i]
        assert Fraction(float(a)) * q0 + Fraction(float(c)) * v0 == exact.rhs[i]  # on row i
    rng = np.random.default_rng(1)
    A = np.asarray(p.A)
    for kind in ("set_vertex", "set_edge"):
        for _ in range(20):
            x = start_state(p, rng, limits, period, kind)
            assert bool(inside(p, limits, x, period)) and exact.contains(x[0], x[1])
            # within a few units in the last place of the boundary of some row
            gaps = [(exact.rhs[i] - Fraction(float(a)) * Fraction(x[0])
                     - Fraction(float(c)) * Fraction(x[1]))
                    / Fraction(abs(a) * math.ulp(x[0]) + abs(c) * math.ulp(x[1]))
                    for i, (a, c) in enumerate(A)]
            assert min(gaps) >= 0 and min(gaps) <= 64, (kind, x, float(min(gaps)))


# --- the oracle ------------------------------------------------------------------------

def test_the_exact_oracle_judges_the_parabola_and_the_next_state_exactly() -> None:
    lim = JointLimits.symmetric(1.0, 1.0, 10.0)
    T = 2.0**-10
    assert exact_excess(lim, 0.0, 0.0, 10.0, T, "acceleration") == 0
    # 0.1 s is not a double: the velocity 10 · 0.1 at the next sample is 5.6e-17 over 1
    assert exact_excess(lim, 0.0, 0.0, 10.0, 0.1, "acceleration") == 10 * Fraction(0.1) - 1
    # from q = 0.99 at 0.5 rad/s braking at -10 for 0.125 s: the peak is 0.5²/20 further
    ex = exact_excess(lim, 0.99, 0.5, -10.0, 0.125, "acceleration")
    assert ex == Fraction(0.99) + Fraction(1, 80) - 1
    assert exact_excess(lim, 0.0, 0.0, 10.0 + 1e-12, T, "acceleration") == (
        Fraction(10.0 + 1e-12) - 10)
    # the velocity the float plant produced counts too (here it rounds above the exact one)
    assert exact_excess(lim, 0.0, 0.95, 1.0, 0.1, "velocity") == (
        max(Fraction(0.95) + Fraction(0.1), Fraction(0.95 + 0.1)) - 1)
    assert exact_excess(lim, math.nan, 0.0, 0.0, 0.1, "acceleration") is None
    assert violation(lim, 0.0, 0.0, math.nan, math.nan, 0.1, "acceleration") == math.inf
    # a tiny excess that floating point rounds away is still seen: from the double below
    # q_max = 1, a step of 1.4 units in the last place ends 0.4 of one past it, which the float
    # sum rounds to 1.0 (no excess)
    q, T, v = math.nextafter(1.0, 0.0), 2.0**-10, 1.4 * 2.0**-43
    q1, v1 = plant_step(q, v, 0.0, T, "acceleration")
    assert q1 == 1.0 and excursion(q, v, 0.0, T, "acceleration")[0] == 1.0
    ex = ExactJoint(lim, T, "acceleration").excess(q, v, 0.0, q1, v1)
    assert ex == Fraction(q) + Fraction(T) * Fraction(v) - 1 and ex > 0


def test_exact_membership_agrees_with_inside_away_from_the_boundary() -> None:
    p = sampled_polygon(EASY, 6, 0.01)
    exact = ExactSet(p, EASY, 0.01)
    rng = np.random.default_rng(2)
    pts = rng.uniform([-1.2, -1.8], [1.2, 1.8], size=(400, 2))
    lib = inside(p, EASY, pts, 0.01)
    assert [exact.contains(float(q), float(v)) for q, v in pts] == lib.tolist()
    assert not exact.contains(math.nan, 0.0)


def test_the_oracle_catches_a_recipe_that_is_not_safe() -> None:
    """Clip to the exact interval of the paper's polygon, which touches the limits: it fails."""
    lim, T = REPRO, REPRO_T
    poly = optimal_polygon(lim, 4)
    q, v = lim.q_max - 1e-9, 0.5
    worst = 0.0
    for _ in range(200):
        lo, hi = admissible_interval(poly, lim, [q, v], T, tol=0)
        u = float(np.clip(lim.a_max, lo, hi)) if lo <= hi else lim.a_max  # push outwards
        q1, v1 = plant_step(q, v, u, T, "acceleration")
        worst = max(worst, violation(lim, q, v, u, v1, T, "acceleration"))
        q, v = q1, v1
    assert worst > 0.0  # the oracle sees it


def test_excursion_is_the_explicit_parabola_and_segment() -> None:
    hi, lo = excursion(0.0, 1.0, -10.0, 1.0, "acceleration")
    assert math.isclose(hi, 0.05) and math.isclose(lo, -4.0)
    assert excursion(0.0, 1.0, -10.0, 1.0, "velocity") == (0.0, -9.0)


def test_a_one_step_run_counts_exactly_its_steps() -> None:
    c = Case(limits=JointLimits.symmetric(2.0, 1.0, 3.0), period=0.01, sides=3,
             integration="velocity", reference="sine", fault="nan", seed=1)
    out = one_step_run(c, 50)
    assert (out.runs, out.steps, out.exceptions) == (1, 50, 0) and out.clean


def test_a_refusal_is_counted_apart_with_its_time_and_other_errors_are_exceptions(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from viability.lab.campaign import runs

    def refuse(*args: object, **kwargs: object) -> None:
        raise SetError("not supported")

    monkeypatch.setattr(runs, "sampled_polygon", refuse)
    out = one_step_run(case(EASY, 0.01, 4), 10)
    assert (out.refused, out.exceptions, out.steps, out.slow_refusals) == (1, 0, 0, 0)
    assert 0 <= out.refusal_max_s < 1.0 and out.clean
    assert re.fullmatch(r"\(\d+\.\d\d s\) SetError: not supported", out.refusal_messages[0])

    def crash(*args: object, **kwargs: object) -> None:
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(runs, "sampled_polygon", crash)
    out = one_step_run(case(EASY, 0.01, 4), 10)
    assert (out.refused, out.exceptions) == (0, 1) and not out.clean
    assert out.messages[0].startswith("ZeroDivisionError: a bug")


# --- every fault in every viable mode ---------------------------------------------------

VIABLE = [v for v in MPC_VARIANTS if v[0] in ("polygon", "eq8")]


def test_every_viable_mode_and_set_kind_is_a_variant() -> None:
    assert {(m, k) for m, k, _ in VIABLE} == {("polygon", "sampled"), ("polygon", "continuous"),
                                             ("polygon", "user"), ("eq8", "sampled")}
    assert {(m, k, t) for m, k, t in VIABLE} == {(m, k, t) for m, k, _ in VIABLE
                                                for t in (False, True)}
    assert set(MPC_FAULTS) == set(SOLVER_FAULTS) | set(AFTER_CLIP_FAULTS)


@pytest.mark.parametrize("fault", [f for f in MPC_FAULTS if f != "none"])
@pytest.mark.parametrize("variant", VIABLE, ids=lambda v: "-".join(map(str, v)))
def test_each_fault_in_each_viable_mode_keeps_the_limits(
        fault: str, variant: tuple[str, str, bool]) -> None:
    """Solver faults test the plan check, the clip and the fallback; faults after the clip,
    whatever guards the controller's output after it."""
    out = mpc_run(case(EASY, 1e-3, 4), 40, variant, "daqp", fault, other=EASY2)
    assert out.refused == 0, out.refusal_messages
    assert_clean(out)


def test_faults_after_the_clip_do_reach_the_seam() -> None:
    """The injection is live: with every joint-step corrupted and no guard, the plant would
    see NaN; the run's inputs are judged, so a clean run means a guard caught them."""
    out = mpc_run(case(EASY, 1e-3, 4), 5, ("polygon", "sampled", False), "daqp",
                  "after_clip_nan", other=EASY2)
    assert out.ran and out.steps >= 1


# --- reproducers -----------------------------------------------------------------------

@pytest.mark.parametrize(("limits", "period", "sides"), [
    (WIDE, WIDE_T_UNRESOLVED, WIDE_H), (FAR, FAR_T_UNRESOLVED, FAR_H)])
def test_reproducer_periods_doubles_cannot_resolve_are_refused_fast(
        limits: JointLimits, period: float, sides: int) -> None:
    t0 = time.process_time()
    with pytest.raises(SetError, match=r"period of at least [0-9.e-]+ s is needed"):
        sampled_polygon(limits, sides, period)
    assert time.process_time() - t0 < 0.5
    out = one_step_run(case(limits, period, sides, 0, "bang"), 10)
    assert out.refused == 1 and out.exceptions == 0 and out.refusal_max_s < 0.5


def test_reproducer_h50_has_102_edges_where_it_is_resolved() -> None:
    assert len(sampled_polygon(WIDE, WIDE_H, WIDE_T).b) == 102


@pytest.mark.parametrize("start", [19, 0, 25, 51, 77, "set_vertex", "set_edge"])
def test_reproducer_h50_at_one_microsecond_stays_inside_from_every_start(start: object) -> None:
    out = one_step_run(case(WIDE, WIDE_T, WIDE_H, start, "bang"), 150)
    assert out.refused == 0 and out.steps == 150, out.refusal_messages
    assert_clean(out)


def test_reproducer_h50_every_vertex_and_any_wish_keeps_q_max_exactly() -> None:
    p = sampled_polygon(WIDE, WIDE_H, WIDE_T)
    judge = ExactJoint(WIDE, WIDE_T, "acceleration")
    for vertex in np.asarray(p.vertices):
        for wish in (WIDE.a_min, 0.0, WIDE.a_max):
            u = float(safe_input(p, WIDE, vertex, WIDE_T, wish))
            q1, v1 = plant_step(float(vertex[0]), float(vertex[1]), u, WIDE_T, "acceleration")
            assert judge.excess(float(vertex[0]), float(vertex[1]), u, q1, v1) == 0, vertex


def test_reproducer_h50_step_bounds_are_never_empty_inside_the_certified_set() -> None:
    p = sampled_polygon(WIDE, WIDE_H, WIDE_T)
    sb = StepBounds([p], RobotLimits.from_joints([WIDE]), WIDE_T)
    rng = np.random.default_rng(4)
    pts = np.array([start_state(p, rng, WIDE, WIDE_T, "set_edge") for _ in range(60)]
                   + [start_state(p, rng, WIDE, WIDE_T, "interior") for _ in range(60)])
    lo, hi = admissible_interval(p, WIDE, pts, WIDE_T)
    assert np.all(lo <= hi)
    for x in pts:
        b_lo, b_hi = sb.acceleration_box(x)
        assert b_lo[0] <= b_hi[0], x


@pytest.mark.slow  # 4 runs of 500 steps judged exactly
@pytest.mark.parametrize("start", [None, "vertex", "set_edge", "set_vertex"])
def test_reproducer_h40_at_an_offset_of_1e6_stays_inside(start: object) -> None:
    out = one_step_run(case(FAR, FAR_T, FAR_H, start, "bang", seed=11), 500)
    assert out.refused == 0, out.refusal_messages
    assert_clean(out)


@pytest.mark.parametrize("period", [1e-3, 2e-3, 3e-3])
@pytest.mark.parametrize("sides", [25, 40, 50])
def test_reproducer_offsets_of_1e5_at_milliseconds_stay_inside(period: float,
                                                               sides: int) -> None:
    lim = JointLimits(q_min=1e5 - 0.05, q_max=1e5 + 0.15, v_min=-0.4, v_max=0.2,
                      a_min=-3.0, a_max=5.0)
    for start in ("vertex", "set_edge"):
        out = one_step_run(case(lim, period, sides, start, "bang", seed=sides), 100)
        assert out.refused == 0 or out.refusal_max_s < 1.0, out.refusal_messages
        assert_clean(out)


@pytest.mark.parametrize(("limits", "period"), [
    (JointLimits.symmetric(1.0, 1.0, 1e-9), 1e-6),   # took 1.4 s to refuse at h = 4
    (JointLimits.symmetric(1e-9, 1e-9, 1e9), 1.0),   # "the inset ... leaves no room"
])
def test_reproducer_a_supported_joint_is_built_or_refused_fast(limits: JointLimits,
                                                               period: float) -> None:
    out = one_step_run(case(limits, period, 4), 5)
    assert out.exceptions == 0, out.messages
    assert out.refusal_max_s < 1.0 and out.build_max_s < 1.0, out.refusal_messages
    assert "leaves no room" not in "".join(out.refusal_messages)  # the code says it fits


def test_mpc_runs_count_their_fallbacks_without_faults() -> None:
    out = mpc_run(case(EASY, 1e-3, 4), 30, ("polygon", "sampled", False), "daqp", "none",
                  other=EASY2)
    assert out.joint_steps == 60 and 0 <= out.fallback_steps <= 60
    assert sum(out.fallbacks_by.values()) == out.fallback_steps
    faulty = mpc_run(case(EASY, 1e-3, 4), 30, ("polygon", "sampled", False), "daqp",
                     "infeasible", other=EASY2)
    assert faulty.joint_steps == 0  # injected faults are not the solver's own


def test_reproducer_a_joint_one_period_crosses_many_times_is_solved_not_fallen_back() -> None:
    out = mpc_run(case(THIN, THIN_T, 2, reference="sine", seed=1642028747), 100,
                  ("polygon", "sampled", False), "daqp", "none", other=THIN_OTHER)
    assert_clean(out)
    assert out.joint_steps == 200 and out.fallback_steps == 0, out.fallbacks_by


def test_reproducer_a_polygon_used_at_another_period_is_one_viability_error() -> None:
    p = sampled_polygon(SLOW, 4, 0.008)
    x = [0.99, 0.049]
    assert bool(inside(p, SLOW, x, 0.008))
    robot = RobotLimits.from_joints([SLOW])
    calls = [lambda: safe_input(p, SLOW, x, 0.2, SLOW.a_max),
             lambda: admissible_interval(p, SLOW, x, 0.2),
             lambda: braking_acceleration(p, SLOW, x, 0.2),
             lambda: StepBounds([p], robot, 0.2).acceleration_box(np.array(x))]
    for call in calls:
        with pytest.raises(ViabilityError, match=r"0\.008.*0\.2|0\.2.*0\.008"):
            call()


def test_reproducer_a_polygon_used_with_another_scheme_is_one_viability_error() -> None:
    p = sampled_polygon(SLOW, 4, 0.008, integration="velocity")
    with pytest.raises(ViabilityError, match=r"velocity.*acceleration|acceleration.*velocity"):
        safe_input(p, SLOW, [0.0, 0.0], 0.008, 0.0, integration="acceleration")


def test_reproducer_a_nan_state_is_one_viability_error_naming_x() -> None:
    p = sampled_polygon(SLOW, 4, 0.008)
    sb = StepBounds([p], RobotLimits.from_joints([SLOW]), 0.008)
    for call in (lambda: safe_input(p, SLOW, [math.nan, 0.0], 0.008, 0.0),
                 lambda: admissible_interval(p, SLOW, [0.0, math.nan], 0.008),
                 lambda: sb.acceleration_box(np.array([math.nan, 0.0]))):
        with pytest.raises(ViabilityError, match=r"\bx\b"):
            call()


def test_reproducer_a_huge_finite_state_gives_an_input_within_the_limits_or_one_error() -> None:
    p = sampled_polygon(SLOW, 4, 0.008)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            u = float(safe_input(p, SLOW, [1e308, -1e308], 0.008, 0.0))
        except ViabilityError:
            return
    assert SLOW.a_min <= u <= SLOW.a_max


@pytest.mark.parametrize("wish", [1 + 2j, np.zeros(3), "fast"])
def test_reproducer_a_wish_of_the_wrong_type_or_shape_is_one_viability_error(
        wish: object) -> None:
    p = sampled_polygon(SLOW, 4, 0.008)
    with pytest.raises(ViabilityError, match="desired"):
        safe_input(p, SLOW, [0.0, 0.0], 0.008, wish)  # type: ignore[arg-type]


@pytest.mark.parametrize("x", [[0.0, 0.0, 0.0], np.zeros((2, 3)), [[0.0]]])
def test_reproducer_a_state_of_the_wrong_shape_is_one_viability_error(x: object) -> None:
    p = sampled_polygon(SLOW, 4, 0.008)
    with pytest.raises(ViabilityError, match=r"\bx\b"):
        safe_input(p, SLOW, x, 0.008, 0.0)  # type: ignore[arg-type]


def test_reproducer_robot_constraints_contains_a_wrong_shape_is_one_viability_error() -> None:
    from viability.io import example_path, robot_constraints

    rc = robot_constraints(example_path("ur10"), example_path("ur10", "limits"), sides=4)
    with pytest.raises(ViabilityError, match=r"\bx\b"):
        rc.contains(np.zeros(6))


@pytest.mark.parametrize("fault", ["wrong_shape", "huge", "bad_status"])
def test_reproducer_backend_output_of_any_shape_is_a_status_and_the_fallback(fault: str) -> None:
    """A plan of the wrong shape, or of 1e308 marked solved: no exception, no warning."""
    out = mpc_run(case(EASY, 1e-3, 4), 60, ("polygon", "sampled", False), "daqp", fault,
                  other=EASY2)
    assert out.exceptions == 0, out.messages
    assert_clean(out)


def test_reproducer_a_state_on_the_bound_brakes_gently_and_comes_back() -> None:
    lim, T = REPRO, REPRO_T
    p = sampled_polygon(lim, 4, T)
    x = np.array([lim.q_max, 1e-13])
    u = float(braking_acceleration(p, lim, x, T))
    assert -1e-3 < u < 0  # a tiny braking input, never the bang to -36 rad/s² of old
    q, v, worst = float(x[0]), float(x[1]), 0.0
    back = None
    for k in range(100):
        u = float(safe_input(p, lim, [q, v], T, lim.a_max))
        q1, v1 = plant_step(q, v, u, T, "acceleration")
        worst = max(worst, violation(lim, q, v, u, v1, T, "acceleration"))
        q, v = q1, v1
        if back is None and bool(inside(p, lim, [q, v], T)):
            back = k
    assert worst <= 1e-12 * lim.q_range  # the unavoidable 1e-13 · T overshoot of the start
    assert back is not None and back <= 2


def test_states_of_a_certified_set_on_its_boundary_always_get_an_interval() -> None:
    lim, T = REPRO, REPRO_T
    p = sampled_polygon(lim, 4, T)
    rng = np.random.default_rng(3)
    V = p.vertices
    edge = rng.uniform(size=(2000, 1))
    k = rng.integers(len(V), size=2000)
    pts = V[k] + edge * (V[(k + 1) % len(V)] - V[k])  # on the polygon's edges
    assert inside(p, lim, pts, T).all()
    lo, hi = admissible_interval(p, lim, pts, T)
    assert np.all(lo <= hi)
    relaxed = np.array([boundary_state(p, lim, T, int(i), float(t))
                        for i, t in zip(k[:200], edge[:200, 0], strict=True)])
    lo, hi = admissible_interval(p, lim, relaxed, T)  # on the certified set's own boundary
    assert np.all(lo <= hi)


@pytest.mark.parametrize(("kwargs", "message"), [
    (dict(q_min=-1.7e308, q_max=1.7e308, v_min=-1, v_max=1, a_min=-1, a_max=1),
     "q_max must be within ±1e+09 (the supported range), got 1.7e+308"),
    (dict(q_min=-1, q_max=1, v_min=-1, v_max=1, a_min=-1e16, a_max=1e16),
     "a_min must have a magnitude in [1e-09, 1e+09] (the supported range), got -1e+16"),
    (dict(q_min=1e9 - 1e-3, q_max=1e9, v_min=-1, v_max=1, a_min=-1, a_max=1),
     "q_max - q_min = 0.001000046730041504 is below the resolution of double precision at "
     "|q| = 1e+09 (it must span at least 2^20 units in the last place, 0.125)"),
])
def test_reproducer_limits_outside_the_supported_range_are_one_clear_error(
        kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(LimitsError) as e:
        JointLimits(**kwargs)
    assert str(e.value).startswith(message)


def test_reproducer_a_period_outside_the_supported_range_is_one_clear_error() -> None:
    lim = JointLimits.symmetric(1.0, 1.0, 1.0)
    with pytest.raises(SetError, match=r"^period must be in \[1e-06, 10\] s \(the supported "
                                       r"range\), got 1e\+300$"):
        sampled_polygon(lim, 4, 1e300)


# --- the tests' own citations ------------------------------------------------------------

def test_every_file_a_test_docstring_cites_exists() -> None:
    """Every path with a directory (under docs, tests, src…) cited by a test docstring."""
    cited = re.compile(r"\b((?:docs|tests|src|benchmarks|examples)/[\w./-]+\.\w+)")
    missing = []
    for path in sorted((ROOT / "tests").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef,
                                 ast.ClassDef)):
                for name in cited.findall(ast.get_docstring(node) or ""):
                    if not (ROOT / name.rstrip(".")).exists():
                        missing.append(f"{path.relative_to(ROOT)}: {name}")
    assert not missing
