"""The one interval kernel over the whole supported numeric range, judged exactly.

The certificate, the runtime interval, the braking law and :class:`StepBounds` share one kernel
evaluated in the set's frame (:mod:`viability.certify.kernels`); the supported range is the
limits of :data:`viability.limits.SUPPORTED`, the periods, and the room the allowance needs at
that period (:func:`viability.certify.tolerance.room_error`). The oracle is the campaign's
(:mod:`viability.lab.campaign.oracle`), the sweep :mod:`viability.lab.campaign.sweep`: both
judge in rational arithmetic.
"""

from __future__ import annotations

import time
from fractions import Fraction

import numpy as np
import pytest

from viability.certify import (
    StepBounds,
    admissible_interval,
    certify_polygon,
    inside,
    joint_tolerance,
    safe_input,
    sampled_polygon,
)
from viability.certify.intervals import polygon_interval
from viability.certify.kernels import offset_vertices
from viability.certify.tolerance import CERT_STATES, allowance, room_error
from viability.errors import SetError
from viability.lab.campaign.cases import draw_limits, draw_period
from viability.lab.campaign.oracle import ExactJoint, ExactSet, judge_input
from viability.lab.campaign.sweep import check_case, probe_states
from viability.limits import JointLimits, RobotLimits

F = Fraction

#: Joints at large offsets with many sides (the cases a vertex-chain kernel got wrong).
FAR = [
    (JointLimits(q_min=1e6, q_max=1e6 + 0.3, v_min=-0.01, v_max=0.01, a_min=-10.0, a_max=10.0),
     40, 1e-3),
    (JointLimits(q_min=-5e8, q_max=-5e8 + 3.0, v_min=-2.0, v_max=1.0, a_min=-3.0, a_max=30.0),
     50, 1e-2),
    (JointLimits(q_min=1e5, q_max=1e5 + 0.5, v_min=-0.3, v_max=0.2, a_min=-50.0, a_max=20.0),
     50, 1e-3),
    (JointLimits(q_min=-1.0, q_max=2.0, v_min=-1.0, v_max=3.0, a_min=-4.0, a_max=2.0), 50, 0.008),
    (JointLimits(q_min=1e3, q_max=1e3 + 1e-2, v_min=-1e-5, v_max=1e-5, a_min=-1.0, a_max=1.0),
     30, 1e-5),
]


def _robot(js: list[JointLimits]) -> RobotLimits:
    return RobotLimits.from_joints(js)


def _interior(rng: np.random.Generator, poly, n: int) -> np.ndarray:
    V = np.asarray(poly.vertices)
    w = rng.dirichlet(np.full(len(V), 0.3), size=n)
    return np.asarray(w @ V)


@pytest.mark.parametrize("scheme", ["acceleration", "velocity"])
def test_step_bounds_is_bit_identical_to_the_one_joint_interval(scheme: str) -> None:
    rng = np.random.default_rng(5)
    js = [j for j, _, _ in FAR[:4]]
    T = 1e-2
    sets = [sampled_polygon(j, h, T, integration=scheme) for j, (_, h, _) in zip(js, FAR,
                                                                                 strict=False)]
    assert max(s.n_edges for s in sets) > 48
    sb = StepBounds(sets, _robot(js), T, integration=scheme)
    pts = [np.vstack([np.asarray(s.vertices), _interior(rng, s, 60),
                      np.asarray(s.vertices)[::-1]]) for s in sets]
    empty = 0
    for k in range(len(pts[0])):
        xs = np.array([p[k] for p in pts])
        lo, hi = sb.acceleration_box(np.concatenate([xs[:, 0], xs[:, 1]]))
        for i, (s, j) in enumerate(zip(sets, js, strict=True)):
            lo1, hi1 = admissible_interval(s, j, xs[i], T, integration=scheme)
            assert float(lo1) == lo[i] and float(hi1) == hi[i], (i, k)
            empty += int(not lo1 <= hi1)
        got = sb.inside(np.concatenate([xs[:, 0], xs[:, 1]]))
        want = [bool(inside(s, j, xs[i], T)) for i, (s, j) in enumerate(zip(sets, js,
                                                                            strict=True))]
        assert got.tolist() == want
    assert empty == 0  # every probed state is in its certified set


def test_a_joint_double_precision_cannot_move_in_one_period_is_refused_at_once() -> None:
    # 1 µs of 1 rad/s² moves a joint at 1e3 rad by 4 units in the last place: no set can
    # be certified there (a vertex-chain kernel once certified one that was not viable).
    far = JointLimits(q_min=1e3, q_max=1e3 + 1e-2, v_min=-1e-5, v_max=1e-5, a_min=-1.0,
                      a_max=1.0)
    t0 = time.process_time()
    with pytest.raises(SetError, match=r"^no polygon can be certified for joint \(unnamed\) at "
                                       r"period 1e-06 s with acceleration integration: the "
                                       r"position allowance 7.28e-12 rad .* a T\^2/4 = "
                                       r"2.5e-13 rad, .*\|q\| up to 1000.01 rad.*a period "
                                       r"of at least 5.39e-06 s is needed$"):
        sampled_polygon(far, 50, 1e-6)
    # 1e6 rad, 0.3 rad, 0.01 rad/s, 10 rad/s², 10 µs: a vertex-chain kernel certified a set
    # whose closed loop then broke q_max.
    with pytest.raises(SetError, match=r"a period of at least 5.46e-05 s is needed$"):
        sampled_polygon(FAR[0][0], 40, 1e-5)
    assert time.process_time() - t0 < 0.5
    assert room_error(far, 1e-4, allowance(far, 1e-4, 1e-9)) is None
    poly = sampled_polygon(far, 8, 1e-4)
    assert certify_polygon(poly, far, 1e-4).viable


def test_an_allowance_as_wide_as_the_joint_is_a_set_error_not_an_inset_error() -> None:
    # The velocity limits (1e-9 rad/s) are below the velocity allowance at 2.5 s.
    lim = JointLimits(q_min=-58.43733529417848, q_max=-58.43528979024823, v_min=-1e-09,
                      v_max=1.2873662434940976e-09, a_min=-34399.19628156821,
                      a_max=602.8003707283391)
    with pytest.raises(SetError, match=r"^no polygon can be certified .* at period 2.5 s with "
                                       r"velocity integration: the (position|velocity) allowance"):
        sampled_polygon(lim, 48, 2.5, integration="velocity")


def test_moved_out_vertices_are_exact_to_a_unit_in_the_last_place_at_large_offsets() -> None:
    # Vertex k of {A x <= b + 2.125 h} meets rows k - 1 and k and keeps every other row, to
    # a few units in the last place of |q| (exact arithmetic on the floats returned).
    for lim, h, T in FAR[:3]:
        poly = sampled_polygon(lim, h, T)
        eps = joint_tolerance(lim, T)
        off = CERT_STATES * eps.rows(poly.A)
        V = offset_vertices(poly, off)
        assert V.shape == np.asarray(poly.vertices).shape
        A = [(F(float(r[0])), F(float(r[1]))) for r in poly.A]
        c = [F(float(bi)) + F(float(oi)) for bi, oi in zip(poly.b, off, strict=True)]
        ulp = F(float(np.spacing(max(abs(lim.q_min), abs(lim.q_max)))))
        m = len(A)
        for k in range(m):
            q, v = F(float(V[k, 0])), F(float(V[k, 1]))
            res = [A[i][0] * q + A[i][1] * v - c[i] for i in range(m)]
            assert max(res) <= 4 * ulp
            assert abs(res[k - 1]) <= 4 * ulp and abs(res[k]) <= 4 * ulp


@pytest.mark.parametrize("scheme", ["acceleration", "velocity"])
@pytest.mark.parametrize("case", range(len(FAR)))
def test_far_joints_with_many_sides_keep_every_end_and_loop_inside_exactly(
        case: int, scheme: str) -> None:
    lim, h, T = FAR[case]
    c = check_case(lim, h, T, scheme, np.random.default_rng(case), loops=2, steps=120,
                   max_states=40)
    assert c.built == 1 and c.states >= 30
    assert (c.empty, c.bad_ends, c.bad_steps) == (0, 0, 0)


def test_the_polygon_interval_has_one_kernel_for_any_number_of_rows() -> None:
    # A 102-row polygon at an offset: every row's bound is taken, none interpolated.
    lim, h, T = FAR[1]
    poly = sampled_polygon(lim, h, T)
    assert poly.n_edges > 48
    x = np.asarray(poly.vertices)[::7] * (1 - 1e-13)
    lo, hi = polygon_interval(poly, x, T)
    joint = ExactJoint(lim, T, "acceleration")
    for (q, v), a, bb in zip(x.tolist(), lo.tolist(), hi.tolist(), strict=True):
        for u in (a, bb):  # each end lands on the polygon to round-off, the other rows hold
            nq, nv = joint.step(q, v, u)
            worst = max(float(F(float(r[0])) * nq + F(float(r[1])) * nv - F(float(bi)))
                        for r, bi in zip(poly.A, poly.b, strict=True))
            assert abs(worst) <= 64 * np.spacing(5e8)


def test_a_sweep_slice_over_the_supported_range_has_no_violation_and_no_slow_refusal() -> None:
    totals = dict(built=0, refused=0, empty=0, bad_ends=0, bad_steps=0, slow=0)
    for i in range(12):
        rng = np.random.default_rng([2, i])
        lim, T = draw_limits(rng), draw_period(rng)
        h = int(rng.integers(2, 51))
        scheme = "acceleration" if i % 2 else "velocity"
        c = check_case(lim, h, T, scheme, rng, loops=1, steps=60, max_states=20)
        totals["built"] += c.built
        totals["refused"] += c.refused
        totals["empty"] += c.empty
        totals["bad_ends"] += c.bad_ends
        totals["bad_steps"] += c.bad_steps
        totals["slow"] += sum(t > 1.0 for t in c.refuse_cpu)
        assert c.other_errors == 0, c.messages
    assert totals["built"] >= 3 and totals["refused"] >= 1
    assert (totals["empty"], totals["bad_ends"], totals["bad_steps"], totals["slow"]) == (
        0, 0, 0, 0)


def test_boundary_states_are_exactly_in_the_certified_set_and_safe_input_keeps_them() -> None:
    lim, h, T = FAR[2]
    poly = sampled_polygon(lim, h, T)
    joint, cert = ExactJoint(lim, T, "acceleration"), ExactSet(poly, lim, T)
    states = probe_states(poly, lim, T, np.random.default_rng(0), max_states=10**6)
    assert len(states) >= 2 * poly.n_edges - 4
    assert all(cert.contains(q, v) for q, v in states)
    xs = np.array(states)  # on the boundary: the float predicate may go either way
    lo, hi = admissible_interval(poly, lim, xs, T)
    assert (lo <= hi).all()
    for wish in (lim.a_min * 3, lim.a_max * 3):
        u = safe_input(poly, lim, xs, T, np.full(len(xs), wish))
        assert all(judge_input(joint, cert, q, v, float(uu))
                   for (q, v), uu in zip(states, u, strict=True))
