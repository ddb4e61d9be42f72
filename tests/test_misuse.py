"""Misuse that used to be silent: a polygon at another period or scheme, bad states and wishes.

Every case is one :class:`~viability.errors.ViabilityError` whose message names the parameter
(or both periods), or, for a finite state far outside the limits, a finite input within them.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from viability.certify import (
    StepBounds,
    admissible_interval,
    braking_acceleration,
    certify_band,
    certify_polygon,
    inside,
    safe_input,
    sampled_band,
    sampled_polygon,
)
from viability.certify.braking import brake_states
from viability.certify.far import REACH, reach_box, stand_in
from viability.certify.intervals import runtime_interval
from viability.certify.tolerance import REL_TOL
from viability.errors import LimitsError, SetError, ViabilityError
from viability.integrations import (
    IntegrationError,
    JointLayout,
    VelocityStep,
    constraints_from_specs,
    joint_spec,
)
from viability.io import example_path, load_json, robot_constraints, save_json
from viability.limits import JointLimits, RobotLimits
from viability.paper import ur10_limits
from viability.sets import ConvexPolygon, MaximalSet, VelocityBand, optimal_polygon, stack

#: The reproducer's joint: q_max = 1, a reduced speed, a strong drive.
LIM = JointLimits(q_min=-1.0, q_max=1.0, v_min=-0.05, v_max=0.05, a_min=-20.0, a_max=20.0,
                  name="slow")
P8 = sampled_polygon(LIM, 4, 0.008)
UR10 = ur10_limits()
SB = StepBounds([sampled_polygon(j, 4, 0.008) for j in UR10], UR10, 0.008)

ONE_JOINT: list[Callable[..., Any]] = [
    lambda s, x, T, **k: safe_input(s, LIM, x, T, 0.0, **k),
    lambda s, x, T, **k: braking_acceleration(s, LIM, x, T, **k),
    lambda s, x, T, **k: admissible_interval(s, LIM, x, T, **k),
    lambda s, x, T, **k: inside(s, LIM, x, T, **k),
]


# --- what a polygon is certified for --------------------------------------------------------


def test_a_sampled_polygon_records_its_period_scheme_and_tolerance() -> None:
    p = sampled_polygon(LIM, 3, 0.01, integration="velocity", tol=1e-8)
    assert (p.period, p.integration, p.tol) == (0.01, "velocity", 1e-8)
    d = json.loads(json.dumps(p.to_dict()))
    assert (d["period"], d["integration"], d["tol"]) == (0.01, "velocity", 1e-8)
    cont = optimal_polygon(LIM, 3)
    assert (cont.period, cont.integration, cont.tol) == (None, None, None)
    assert cont.to_dict()["integration"] is None


@pytest.mark.parametrize("call", ONE_JOINT)
def test_the_reproducer_a_polygon_for_8_ms_is_refused_at_200_ms(call: Any) -> None:
    with pytest.raises(SetError, match=r"the polygon for joint 'slow' was certified for period "
                                       r"0\.008 s, acceleration integration; this call uses "
                                       r"period 0\.2 s, acceleration integration"):
        call(P8, [0.99, 0.049], 0.2)


def test_without_the_check_the_reproducer_leaves_the_limits() -> None:
    """What the refusal prevents: the recipe on the 8 ms polygon at 200 ms lets q pass 1."""
    T, x, worst = 0.2, np.array([0.99, 0.049]), -np.inf
    t = np.linspace(0.0, T, 2001)
    for _ in range(10):  # safe_input's arithmetic, without its certified-for check
        lo, hi = runtime_interval(P8, LIM, x[None], T, "acceleration", REL_TOL)
        u = (float(np.clip(LIM.a_max, lo[0], hi[0])) if lo[0] <= hi[0]
             else float(brake_states(P8, LIM, x, T, "acceleration", REL_TOL)))
        worst = max(worst, float(np.max(x[0] + t * x[1] + 0.5 * t * t * u)))
        x = np.array([x[0] + T * x[1] + 0.5 * T * T * u, x[1] + T * u])
    assert worst == pytest.approx(1.00237, abs=1e-5)


@pytest.mark.parametrize("call", ONE_JOINT[:3])
def test_another_scheme_is_refused_naming_both(call: Any) -> None:
    with pytest.raises(SetError, match=r"certified for period 0\.008 s, acceleration "
                                       r"integration; this call uses period 0\.008 s, velocity "
                                       r"integration"):
        call(P8, [0.0, 0.0], 0.008, integration="velocity")


def test_inside_reads_the_scheme_the_polygon_records() -> None:
    pv = sampled_polygon(LIM, 3, 0.008, integration="velocity")
    assert bool(inside(pv, LIM, [0.0, 0.0], 0.008))
    with pytest.raises(SetError, match=r"velocity integration; this call uses period 0\.008 s, "
                                       r"acceleration integration"):
        inside(pv, LIM, [0.0, 0.0], 0.008, integration="acceleration")


def test_step_bounds_refuses_a_polygon_for_another_period_at_construction() -> None:
    sets = [sampled_polygon(j, 4, 0.008) for j in UR10]
    with pytest.raises(SetError, match=r"^sets\[0\] \(joint 'shoulder_pan'\) was certified for "
                                       r"period 0\.008 s, acceleration integration; this call "
                                       r"uses period 0\.004 s"):
        StepBounds(sets, UR10, 0.004)
    with pytest.raises(SetError, match=r"this call uses period 0\.008 s, velocity integration"):
        StepBounds(sets, UR10, 0.008, integration="velocity")


def test_an_uncertified_polygon_is_certified_on_first_use_or_refused_with_the_witness() -> None:
    ok = sampled_polygon(LIM, 3, 0.008)
    plain = ConvexPolygon(ok.A, ok.b, ok.vertices)  # viable, but it records nothing
    assert float(safe_input(plain, LIM, [0.0, 0.0], 0.008, 99.0)) == float(
        safe_input(ok, LIM, [0.0, 0.0], 0.008, 99.0))
    assert len(plain.__dict__["_certified_for"]) == 1  # the verdict is kept
    safe_input(plain, LIM, [0.0, 0.0], 0.008, 1.0)
    assert len(plain.__dict__["_certified_for"]) == 1  # ... and reused
    cont = optimal_polygon(LIM, 4)  # touches the limits: not certified with the allowance
    assert not certify_polygon(cont, LIM, 0.008).viable
    for call in ONE_JOINT:
        with pytest.raises(SetError, match=r"^the polygon for joint 'slow' is not certified for "
                                           r"period 0\.008 s, acceleration integration \(tol "
                                           r"1e-09\) and the certificate refuses it there: "
                                           r"vertex \d+"):
            call(cont, [0.0, 0.0], 0.008)
    with pytest.raises(SetError, match=r"^sets\[0\] \(joint 'slow'\) is not certified"):
        StepBounds([cont], RobotLimits.from_joints([LIM]), 0.008)


def test_a_polygon_used_with_another_tolerance_or_other_limits_is_certified_again() -> None:
    p = sampled_polygon(LIM, 3, 0.008)
    lo, hi = admissible_interval(p, LIM, [0.0, 0.0], 0.008, tol=0.0)  # certified at tol=0
    assert float(lo) <= float(hi)
    wider = JointLimits(q_min=-2.0, q_max=2.0, v_min=-0.05, v_max=0.05, a_min=-20.0,
                        a_max=20.0)
    assert float(safe_input(p, wider, [0.0, 0.0], 0.008, 0.0)) == 0.0
    narrow = JointLimits(q_min=-0.5, q_max=0.5, v_min=-0.05, v_max=0.05, a_min=-20.0,
                         a_max=20.0)
    with pytest.raises(SetError, match=r"is not certified for period 0\.008 s"):
        safe_input(p, narrow, [0.0, 0.0], 0.008, 0.0)


def test_bands_and_maximal_sets_hold_for_any_period() -> None:
    band = VelocityBand(-0.05, 0.05)
    for T in (0.001, 0.2):
        assert float(safe_input(band, LIM, [0.0, 0.0], T, 0.0)) == 0.0
        assert bool(inside(MaximalSet(LIM), LIM, [0.0, 0.0], T))


def test_robot_constraints_feed_step_bounds_for_their_own_period_only() -> None:
    rc = robot_constraints(example_path("ur10"), example_path("ur10", "limits"), sides=4)
    assert all(p.period == 0.008 and p.integration == "acceleration" for p in rc.polygons)
    StepBounds(rc.polygons, rc.limits, 0.008)
    with pytest.raises(SetError, match=r"certified for period 0\.008 s, acceleration "
                                       r"integration; this call uses period 0\.016 s"):
        StepBounds(rc.polygons, rc.limits, 0.016)


# --- states, wishes, shapes and types --------------------------------------------------------


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.0, np.inf], [[0.0, 0.0], [-np.inf, 0.0]]])
@pytest.mark.parametrize("call", ONE_JOINT)
def test_a_non_finite_state_is_refused_by_name(call: Any, bad: Any) -> None:
    with pytest.raises(SetError, match=r"^x must hold finite numbers \(q, qd\), got (nan|inf|"
                                       r"-inf) at index"):
        call(P8, bad, 0.008)


@pytest.mark.parametrize("bad", [np.array([0.0, 1j]), ["0", "0.1"], [True, False], [None, 0.0],
                                 [[0.0, 0.0], [0.0]]])
@pytest.mark.parametrize("call", ONE_JOINT)
def test_a_state_that_is_not_real_numbers_is_refused_by_name(call: Any, bad: Any) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning on the way
        with pytest.raises(SetError, match=r"^x must be an array of numbers \(q, qd\), got "):
            call(P8, bad, 0.008)


@pytest.mark.parametrize("wish", [1j, np.array([1.0 + 0j]), "1.0", None, [1.0, "a"]])
def test_a_wish_that_is_not_a_number_is_refused_by_name(wish: Any) -> None:
    with pytest.raises(SetError, match=r"^desired must be a real number or an array of them, "
                                       r"got "):
        safe_input(P8, LIM, [0.0, 0.0], 0.008, wish)


def test_a_wish_of_the_wrong_shape_is_refused_naming_both_shapes() -> None:
    with pytest.raises(SetError, match=r"^desired must broadcast to the states' shape \(3,\), "
                                       r"got shape \(2,\)$"):
        safe_input(P8, LIM, np.zeros((3, 2)), 0.008, [1.0, 2.0])


def test_a_non_finite_or_huge_wish_falls_back_to_braking_as_documented() -> None:
    x = [0.0, 0.04]
    brake = float(braking_acceleration(P8, LIM, x, 0.008))
    for wish in (np.nan, np.inf, -np.inf):
        assert float(safe_input(P8, LIM, x, 0.008, wish)) == brake
    lo, hi = admissible_interval(P8, LIM, x, 0.008)
    assert float(safe_input(P8, LIM, x, 0.008, 1e300)) == float(hi)
    assert float(safe_input(P8, LIM, x, 0.008, -1e300)) == float(lo)


@pytest.mark.parametrize("x", [(1e308, -1e308), (-1e308, 1e308), (0.0, 1e308), (1e308, 0.0),
                               (1e20, 1e20), (0.0, -1e17)])
def test_a_finite_state_far_outside_gets_a_finite_braking_input_without_warnings(
        x: tuple[float, float]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for scheme in ("acceleration", "velocity"):
            p = sampled_polygon(LIM, 4, 0.008, integration=scheme)
            u = float(safe_input(p, LIM, x, 0.008, 0.0, integration=scheme))
            b = float(braking_acceleration(p, LIM, x, 0.008, integration=scheme))
            assert LIM.a_min <= u <= LIM.a_max and u == b
            if x[1] > 0:
                assert u == LIM.a_min
            lo, hi = admissible_interval(p, LIM, x, 0.008, integration=scheme)
            assert not float(lo) <= float(hi)  # outside: no admissible input
            assert not bool(inside(p, LIM, x, 0.008))


def test_only_states_beyond_the_reach_box_are_replaced_by_their_stand_in() -> None:
    q_lo, q_hi, v_lo, v_hi = reach_box(LIM, 0.008)
    span_v = LIM.v_max - LIM.v_min + 0.008 * (LIM.a_max - LIM.a_min)
    assert (v_lo, v_hi) == (LIM.v_min - REACH * span_v, LIM.v_max + REACH * span_v)
    assert q_hi - LIM.q_max == pytest.approx(REACH * (LIM.q_range + 0.008 * span_v))
    within = np.array([[0.5 * q_hi, 0.5 * v_lo], [q_lo, v_hi]])
    np.testing.assert_array_equal(stand_in(within, LIM, 0.008), within)
    beyond = np.array([[2.0 * q_hi, 1e300]])
    np.testing.assert_array_equal(stand_in(beyond, LIM, 0.008), [[q_hi, v_hi]])
    assert float(braking_acceleration(P8, LIM, beyond[0], 0.008)) == float(
        braking_acceleration(P8, LIM, [q_hi, v_hi], 0.008)) == LIM.a_min


def test_step_bounds_refuses_bad_states_by_name_and_brakes_far_ones() -> None:
    with pytest.raises(SetError, match=r"^x must hold finite numbers \(q_1\.\.q_n, qd_1\.\.qd_n\)"
                                       r", got nan at index 3$"):
        SB.acceleration_box(np.where(np.arange(12) == 3, np.nan, 0.0))
    for method in (SB.acceleration_box, SB.velocity_box, SB.inside, SB.braking):
        with pytest.raises(SetError, match=r"^x must hold finite numbers"):
            method(np.full(12, np.inf))
        with pytest.raises(SetError, match=r"^x must be an array of numbers \(q_1\.\.q_n, "
                                           r"qd_1\.\.qd_n\), got an array of dtype complex128"):
            method(np.zeros(12, dtype=complex))
        with pytest.raises(SetError, match=r"^x must be the stacked state .* of shape \(12,\), "
                                           r"got shape \(6,\)$"):
            method(np.zeros(6))
    x = np.zeros(12)
    x[0], x[6] = 1e308, -1e308
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lo, hi = SB.acceleration_box(x)
        u = SB.braking(x)
        ins = SB.inside(x)
    assert not lo[0] <= hi[0] and (lo[1:] <= hi[1:]).all()
    assert np.isfinite(u).all() and (UR10.a_min <= u).all() and (u <= UR10.a_max).all()
    assert u[0] == UR10.a_max[0] and ins.tolist() == [False] + [True] * 5


def test_step_bounds_takes_lists_and_integers() -> None:
    lo, hi = SB.acceleration_box([0] * 12)
    assert lo.tolist() == (-hi).tolist()


def test_stacked_constraints_refuse_a_state_of_the_wrong_shape_by_name(tmp_path: Any) -> None:
    rc = robot_constraints(example_path("ur10"), example_path("ur10", "limits"), sides=4)
    path = tmp_path / "c.json"
    save_json(rc, path)
    for c in (rc, stack(rc.polygons), load_json(path)):
        with pytest.raises(SetError, match=r"^x must have shape \(\.\.\., 12\) "):
            c.contains(np.zeros(6))
        with pytest.raises(SetError, match=r"^x must hold finite numbers"):
            c.margin(np.full(12, np.nan))
        with pytest.raises(SetError, match=r"^x must be an array of numbers"):
            c.margin(["a"] * 12)
        assert bool(c.contains(np.zeros(12)))


@pytest.mark.parametrize("bad", [np.array(["acceleration", "velocity"]), 3, None])
def test_an_integration_that_is_not_a_scheme_name_is_refused(bad: Any) -> None:
    with pytest.raises(SetError, match=r"^integration must be one of acceleration, velocity"):
        admissible_interval(P8, LIM, [0.0, 0.0], 0.008, integration=bad)


def test_every_refusal_is_a_viability_error_and_a_value_error() -> None:
    with pytest.raises(ViabilityError):
        safe_input(P8, LIM, [0.0, 0.0], 0.2, 0.0)
    with pytest.raises(ValueError):
        safe_input(P8, LIM, [np.nan, 0.0], 0.008, 0.0)


# --- the rest of the public API ---------------------------------------------------------------


@pytest.mark.parametrize(("call", "exc", "pattern"), [
    (lambda: VelocityBand(np.nan, 1.0), SetError, r"^v_min must be a finite number, got nan$"),
    (lambda: VelocityBand("a", 1.0), SetError, r"^v_min must be a finite number, got 'a'$"),
    (lambda: VelocityBand(1.0, -1.0), SetError, r"^v_min must be < v_max"),
    (lambda: sampled_band(-1.0, 1.0, np.nan, 1.0, 0.008), LimitsError,
     r"^a_min must be a finite number, got nan$"),
    (lambda: certify_band(VelocityBand(-1.0, 1.0), -1.0, np.inf, 0.008), LimitsError,
     r"^a_max must be a finite number, got inf$"),
    (lambda: stack(["x"]), SetError, r"^polygons\[0\] must be a set with rows A and offsets b"),
    (lambda: ConvexPolygon.from_vertices(np.array([[0, 0], [1, 0], [0, 1j]])), SetError,
     r"^vertices must be an array of numbers of shape \(m, 2\), got an array of dtype "
     r"complex128"),
    (lambda: ConvexPolygon.from_halfplanes([["a", 0]], [1.0]), SetError,
     r"^A must be an array of numbers of shape \(m, 2\)"),
    (lambda: joint_spec("j", "revolute", (np.nan, 1.0), 1.0, 1.0, "model"), IntegrationError,
     r"^joint 'j': q_min must be a finite number, got nan$"),
    (lambda: joint_spec("j", "revolute", (0.0, 1.0), 1j, 1.0, "model"), IntegrationError,
     r"^joint 'j': velocity limit must be a finite number > 0, got 1j$"),
])
def test_constructors_refuse_non_finite_or_non_real_values_by_name(call: Any, exc: Any,
                                                                   pattern: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(exc, match=pattern):
            call()


def test_the_velocity_step_refuses_a_bad_configuration_or_velocity_by_name() -> None:
    specs = [joint_spec(f"j{i}", "revolute", (-1.0, 1.0), 1.0, 2.0, "model") for i in range(2)]
    rc = constraints_from_specs("two", specs, dt=0.008)
    step = VelocityStep(rc, JointLayout(rc.names, np.arange(2), np.arange(2), nq=2, nv=2))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(IntegrationError, match=r"^configuration q must hold finite numbers, "
                                                   r"got nan at index 0$"):
            step.velocity_box(np.array([np.nan, 0.0]))
        with pytest.raises(IntegrationError, match=r"^configuration q must be an array of "
                                                   r"numbers, got an array of dtype complex128"):
            step.velocity_box(np.array([1j, 0.0]))
        with pytest.raises(IntegrationError, match=r"^velocity must be an array of numbers of "
                                                   r"shape \(2,\), got an array of dtype "
                                                   r"complex128"):
            step.set_last_integration(np.array([1j, 0.0]), 0.008)


def test_the_sets_measure_a_huge_finite_state_without_warnings() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for s in (MaximalSet(LIM), P8, VelocityBand(-0.05, 0.05)):
            m = s.margin([[1e308, 1e308], [-1e308, 1e200]])
            assert (m > 1e199).all()
