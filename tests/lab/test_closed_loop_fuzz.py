"""The closed-loop guarantee, tried as an adversary would (the CI slice of the campaign).

The long campaign (10⁴ one-step runs and 10³ MPC runs of 500 steps) is ``viability campaign``;
its outcome is in docs/certification.md. Here: a seeded slice of
both, the known reproducers, and a check that the oracle does catch a recipe that is not safe.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from viability.certify import (
    admissible_interval,
    braking_acceleration,
    inside,
    safe_input,
    sampled_polygon,
)
from viability.errors import LimitsError, SetError
from viability.lab.campaign import (
    MPC_VARIANTS,
    Case,
    excursion,
    mpc_campaign,
    mpc_run,
    one_step_run,
    plant_step,
    run_campaign,
    violation,
)
from viability.limits import JointLimits
from viability.sets import optimal_polygon

#: The first known reproducer: a joint that clipping drives onto its bound.
REPRO = JointLimits(q_min=-77.48036812959424, q_max=-77.31635883831095,
                    v_min=-8.75007957288194, v_max=8.75007957288194, a_min=-36.01774536737157,
                    a_max=2.187298031816367)
REPRO_T = 0.023682048680606152


@pytest.mark.slow  # 160 runs x 150 steps; a smaller slice follows
def test_one_step_campaign_slice_keeps_every_limit_at_and_between_samples() -> None:
    out = run_campaign(runs=160, steps=150, seed=20261216)
    assert out.runs == 160 and out.steps >= 150 * (160 - out.refused)
    assert out.clean, out.to_dict()
    assert out.refused <= 3, out.messages


def test_one_step_campaign_small_slice_keeps_every_limit() -> None:
    """The fast loop's share of the slice above (24 runs of 100 steps)."""
    out = run_campaign(runs=24, steps=100, seed=20261216)
    assert out.runs == 24 and out.steps >= 100 * (24 - out.refused)
    assert out.clean, out.to_dict()


def test_mpc_campaign_slice_with_solver_faults_keeps_every_limit() -> None:
    out = mpc_campaign(runs=24, steps=100, seed=20261216)
    assert out.runs == 24 and out.exceptions == 0, out.messages
    assert out.clean, out.to_dict()


@pytest.mark.parametrize("fault", ["raise", "nan", "iteration_limit", "infeasible", "garbage"])
@pytest.mark.parametrize("variant", [v for v in MPC_VARIANTS if v[1] == "sampled"
                                     and v[0] == "polygon"])
def test_each_solver_fault_in_each_viable_mode_keeps_the_limits(
        fault: str, variant: tuple[str, str, bool]) -> None:
    case = Case(limits=JointLimits.symmetric(1.0, 1.5, 4.0), period=0.01, sides=4,
                integration="acceleration", reference="bang", fault="none", seed=7)
    out = mpc_run(case, 120, variant, "daqp", fault)
    assert out.clean and out.refused == 0, out.to_dict()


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


def test_a_one_step_run_counts_exactly_its_steps() -> None:
    case = Case(limits=JointLimits.symmetric(2.0, 1.0, 3.0), period=0.01, sides=3,
                integration="velocity", reference="sine", fault="nan", seed=1)
    out = one_step_run(case, 50)
    assert (out.runs, out.steps, out.exceptions) == (1, 50, 0) and out.clean


def test_excursion_is_the_explicit_parabola_and_segment() -> None:
    hi, lo = excursion(0.0, 1.0, -10.0, 1.0, "acceleration")
    assert math.isclose(hi, 0.05) and math.isclose(lo, -4.0)
    assert excursion(0.0, 1.0, -10.0, 1.0, "velocity") == (0.0, -9.0)
