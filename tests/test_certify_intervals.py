"""Admissible intervals: closed forms against brute force and LP references."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.strategies import joint_limits
from tests.test_certify_reference import (
    GRID,
    greedy_peak,
    lp_interval,
    max_position,
    min_position,
)
from viability.certify import REL_TOL, admissible_interval, joint_tolerance, sampled_polygon
from viability.certify.intervals import Interval, constraint_intervals, position_interval
from viability.certify.kernels import intersect, upper_position_bound
from viability.certify.maximal import maximal_interval, sampled_peak
from viability.certify.tolerance import RUN_LAND
from viability.errors import SetError
from viability.limits import JointLimits, RobotLimits
from viability.paper import ur10_joint1
from viability.sets import ConvexPolygon, MaximalSet, optimal_polygon

SETTINGS = settings(max_examples=60, deadline=None)
PERIODS = st.sampled_from([0.001, 0.008, 0.05, 0.2])


def interval(poly: ConvexPolygon, lim: JointLimits, x: object, T: float,
             tol: float = REL_TOL) -> Interval:
    """The arithmetic of :func:`admissible_interval` for *any* polygon (the per-requirement
    intervals, intersected): ``admissible_interval`` itself refuses a polygon that is not
    certified for ``T``, as the continuous-time polygons these tests probe often are."""
    eps = joint_tolerance(lim, T, tol)
    return intersect(*constraint_intervals(poly, lim, x, T, eps=eps).values())


@SETTINGS
@given(d=st.one_of(st.just(0.0), st.floats(1e-9, 2.0)),
       v=st.one_of(st.just(0.0), st.floats(1e-9, 5.0), st.floats(-5.0, -1e-9)), T=PERIODS)
def test_inter_sample_bound_is_the_largest_u_keeping_the_position_below_q_max(
        d: float, v: float, T: float) -> None:
    u = float(upper_position_bound(d, v, T))
    if not np.isfinite(u):
        assert v > 0 and (d == 0.0 or v**2 / d > 1e300)  # stopping needs infinite braking
        return
    scale = 1e-9 * (1.0 + abs(u))
    assert float(max_position(0.0, v, u, T)) <= d + 1e-12 * (1 + d + abs(v))
    assert float(max_position(0.0, v, u + scale + 1e-6 * abs(u) + 1e-6, T)) > d


def test_inter_sample_bound_is_minus_infinity_for_a_state_past_the_limit() -> None:
    lim = JointLimits.symmetric(1.0, 1.0, 1.0)
    lo, hi = position_interval(lim, [[1.1, 0.0], [-1.1, 0.0]], 0.01)
    assert hi[0] == -np.inf and lo[1] == np.inf


@SETTINGS
@given(lim=joint_limits(), T=PERIODS, h=st.integers(2, 12),
       s=st.tuples(st.floats(0, 1), st.floats(0, 1)))
def test_admissible_interval_matches_an_lp_with_the_inter_sample_bound_on_a_grid(
        lim: JointLimits, T: float, h: int, s: tuple[float, float]) -> None:
    poly = optimal_polygon(lim, h)
    x = np.array([lim.q_min + s[0] * lim.q_range, lim.v_min + s[1] * (lim.v_max - lim.v_min)])
    lo, hi = (float(a) for a in interval(poly, lim, x, T, tol=0))  # exact, as the LP
    ref = lp_interval(poly, lim, x, T)
    tol = 1e-6 * (lim.a_max - lim.a_min)
    if ref is None:
        assert lo > hi - tol
        return
    # The grid drops constraints, so the LP interval contains the exact one (up to tol) ...
    assert ref[0] <= lo + tol and hi <= ref[1] + tol
    # ... and is barely larger: at the LP's end points the exact inter-sample position misses
    # the limits by no more than the grid can hide, |u| (T / (GRID - 1))² / 8. (A bound on
    # the gap in u itself would not hold: near a limit, u moves a lot for a tiny position.)
    if lo <= hi:
        miss = max(-lim.a_min, lim.a_max) * (T / (GRID - 1)) ** 2 / 8 + 1e-12 * (1 + lim.q_range)
        for u in ref:
            assert float(max_position(x[0], x[1], u, T)) <= lim.q_max + miss
            assert float(min_position(x[0], x[1], u, T)) >= lim.q_min - miss


@SETTINGS
@given(lim=joint_limits(), T=PERIODS, s=st.tuples(st.floats(0, 1), st.floats(0, 1)),
       w=st.floats(0, 1))
def test_every_u_in_the_interval_keeps_limits_between_samples_and_lands_in_the_set(
        lim: JointLimits, T: float, s: tuple[float, float], w: float) -> None:
    poly = optimal_polygon(lim, 5)
    x = np.array([lim.q_min + s[0] * lim.q_range, lim.v_min + s[1] * (lim.v_max - lim.v_min)])
    lo, hi = (float(a) for a in interval(poly, lim, x, T))
    if lo > hi:
        return
    u = min(max(lo + w * (hi - lo), lo), hi)  # a point of [lo, hi], free of rounding
    tol = 1e-9 * (1 + lim.q_range)
    assert float(max_position(x[0], x[1], u, T)) <= lim.q_max + tol
    assert float(min_position(x[0], x[1], u, T)) >= lim.q_min - tol
    nxt = np.array([x[0] + T * x[1] + 0.5 * T**2 * u, x[1] + T * u])
    # The landing rows admit the certificate's round-off allowance (RUN_LAND ε per row), the
    # margin the certificate covers; a fixed 1e-9 relative was tighter than it (q in [0, 3],
    # T = 0.2 s: landed 4.512e-9 out, allowance 4.516e-9).
    eps = joint_tolerance(lim, T, REL_TOL)
    slack = RUN_LAND * eps.rows(poly.A) + 1e-15 * (1 + lim.q_range)
    assert (poly.A @ nxt - poly.b <= slack).all()
    assert lim.a_min <= u <= lim.a_max


def test_empty_interval_is_reported_not_raised() -> None:
    slow = JointLimits.symmetric(1.0, 0.05, 20.0)
    poly = optimal_polygon(slow, 4)  # not viable at 8 ms: some vertex has no input
    lo, hi = interval(poly, slow, poly.vertices, 0.008)
    assert np.any(lo > hi)
    with pytest.raises(SetError, match=r"is not certified for period 0\.008 s"):
        admissible_interval(poly, slow, poly.vertices, 0.008)  # the door refuses it
    outside = admissible_interval(sampled_polygon(slow, 4, 0.008), slow, [5.0, 3.0], 0.008)
    assert float(outside[0]) > float(outside[1])


def test_interval_is_vectorised_over_states_and_over_joints() -> None:
    robot = RobotLimits.symmetric(q=[1.0, 2.0, 3.0], v=[1.0, 0.5, 2.0], a=[3.0, 4.0, 5.0])
    polys = [sampled_polygon(j, 4, 0.008) for j in robot]
    x = np.zeros((7, 5, 3, 2))
    lo, hi = admissible_interval(polys, robot, x, 0.008)
    assert lo.shape == hi.shape == (7, 5, 3)
    one_lo, one_hi = admissible_interval(polys[1], robot.joint(1), x[..., 1, :], 0.008)
    np.testing.assert_array_equal(lo[..., 1], one_lo)
    np.testing.assert_array_equal(hi[..., 1], one_hi)


def test_interval_rejects_states_without_a_velocity_column_by_name() -> None:
    lim = ur10_joint1()
    with pytest.raises(SetError, match=r"^x must have shape \(\.\.\., 2\) as \(q, qd\), "
                                       r"got shape \(3,\)$"):
        admissible_interval(optimal_polygon(lim, 3), lim, [0.0, 0.0, 0.0], 0.008)


@pytest.mark.parametrize("period", [0.0, -1.0, float("nan")])
def test_interval_rejects_a_non_positive_period_by_name(period: float) -> None:
    lim = ur10_joint1()
    msg = ("period must be a finite number, got nan" if period != period
           else f"period must be > 0, got {period!r}")
    with pytest.raises(SetError, match=f"^{msg}$"):
        admissible_interval(optimal_polygon(lim, 3), lim, [0.0, 0.0], period)


def test_interval_for_several_sets_names_the_shape_mismatch() -> None:
    lim = ur10_joint1()
    polys = [optimal_polygon(lim, 3)] * 2
    with pytest.raises(SetError, match=r"^2 sets need 2 joint limits and x of shape "
                                       r"\(\.\.\., 2, 2\), got 2 limits and x \(3, 2\)$"):
        admissible_interval(polys, [lim, lim], np.zeros((3, 2)), 0.008)


@settings(max_examples=40, deadline=None)
@given(v=st.floats(0.0, 3.0), a=st.floats(0.5, 30.0), vb=st.floats(0.02, 3.0), T=PERIODS)
def test_sampled_peak_equals_simulated_greedy_braking(v: float, a: float, vb: float,
                                                      T: float) -> None:
    if v / (a * T) > 2000:
        return
    ref = greedy_peak(0.0, v, a, vb, T)
    assert abs(float(sampled_peak(0.0, v, a, vb, T)) - ref) <= 1e-9 * (1 + ref)


@settings(max_examples=15, deadline=None)
@given(v=st.floats(0.01, 1.0), a=st.floats(1.0, 30.0), vb=st.floats(0.02, 0.5),
       T=PERIODS, seed=st.integers(0, 2**31))
def test_no_admissible_acceleration_sequence_peaks_lower_than_greedy_braking(
        v: float, a: float, vb: float, T: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    greedy = float(sampled_peak(0.0, v, a, vb, T))
    for _ in range(10):
        q, w, best = 0.0, v, 0.0
        for _ in range(int(2 + 4 * v / (a * T))):
            if w <= 0:
                break
            lo = max(-a, (-vb - w) / T)
            u = lo + rng.uniform(0, 1) ** 4 * (a - lo)
            best = max(best, float(max_position(q, w, u, T)))
            q, w = q + T * w + 0.5 * T**2 * u, w + T * u
        if w <= 0:
            assert best >= greedy - 1e-12


@SETTINGS
@given(q=st.floats(-0.999, 0.999), v=st.floats(-0.99, 0.99), T=st.sampled_from([0.001, 0.008]))
def test_maximal_interval_is_del_prete_quadratic_when_full_braking_cannot_overshoot(
        q: float, v: float, T: float) -> None:
    lim = JointLimits.symmetric(1.0, 1.0, 3.0)  # a T <= |v_min|: V_T is Eq. 7
    a = 3.0
    _, hi = maximal_interval(MaximalSet(lim), [q, v], T)
    # Del Prete (RA-L 2018): T² u² + T (2 v + a T) u + v² - 2 a (q_max - q - T v) <= 0.
    qa, qb, qc = T**2, T * (2 * v + a * T), v**2 - 2 * a * (1.0 - q - T * v)
    disc = qb**2 - 4 * qa * qc
    if disc < 0:  # no real root: no u with qd+ >= 0 keeps x+ inside Eq. 7
        lo, _ = maximal_interval(MaximalSet(lim), [q, v], T)
        if float(lo) <= float(hi):  # what is left must reverse the joint (qd+ <= 0)
            assert v + T * float(hi) <= 1e-9
        return
    root = (-qb + np.sqrt(disc)) / (2 * qa)
    if v + T * root >= 0:  # the quadratic describes x+ moving towards q_max
        assert abs(float(hi) - root) <= 1e-6 * (1 + abs(root))


@SETTINGS
@given(s=st.tuples(st.floats(0, 1), st.floats(0, 1)), T=PERIODS)
def test_next_state_of_any_u_in_the_maximal_interval_stays_in_the_discrete_maximal_set(
        s: tuple[float, float], T: float) -> None:
    lim = JointLimits(q_min=-1.0, q_max=2.0, v_min=-0.1, v_max=0.3, a_min=-30.0, a_max=5.0)
    m = MaximalSet(lim)
    x = np.array([lim.q_min + s[0] * lim.q_range, lim.v_min + s[1] * (lim.v_max - lim.v_min)])
    lo, hi = (float(a) for a in admissible_interval(m, lim, x, T))
    for u in np.linspace(lo, hi, 5) if lo <= hi else []:
        qn, vn = x[0] + T * x[1] + 0.5 * T**2 * u, x[1] + T * u
        assert float(sampled_peak(qn, vn, 30.0, 0.1, T)) <= lim.q_max + 1e-9
        assert float(-sampled_peak(-qn, -vn, 5.0, 0.3, T)) >= lim.q_min - 1e-9


@pytest.mark.parametrize("T", [0.001, 0.008, 0.05, 0.2])
def test_maximal_interval_ends_are_tight_for_the_greedy_peak(T: float) -> None:
    lim = JointLimits(q_min=-1.0, q_max=2.0, v_min=-0.01, v_max=0.3, a_min=-300.0, a_max=5.0)
    rng = np.random.default_rng(3)
    x = np.stack([lim.q_max - rng.uniform(0, 1, 3000) ** 3 * 0.05,
                  rng.uniform(lim.v_min, lim.v_max, 3000)], axis=1)
    _, hi = maximal_interval(MaximalSet(lim), x, T)

    def peak(u: np.ndarray) -> np.ndarray:
        qn, vn = x[:, 0] + T * x[:, 1] + 0.5 * T**2 * u, x[:, 1] + T * u
        return np.asarray(sampled_peak(qn, vn, 300.0, 0.01, T))

    assert np.all(peak(hi) <= lim.q_max + 1e-12)
    assert np.all(peak(hi + 1e-9 * (1 + np.abs(hi))) > lim.q_max)


def test_every_name_in_certify_all_resolves() -> None:
    import viability.certify as certify

    assert len(set(certify.__all__)) == len(certify.__all__)  # (ruff keeps it sorted)
    for name in certify.__all__:
        assert getattr(certify, name) is not None


def test_braking_is_vectorised_over_joints_like_the_interval() -> None:
    from viability.certify import braking_acceleration, sampled_polygon

    robot = RobotLimits.symmetric(q=[1.0, 2.0], v=[0.05, 2.0], a=[20.0, 3.0])
    polys = [sampled_polygon(j, 6, 0.008) for j in robot]
    x = np.array([[[0.9, 0.05], [1.0, -1.0]], [[0.0, 0.0], [-1.9, -0.5]]])
    u = braking_acceleration(polys, robot, x, 0.008)
    assert u.shape == (2, 2)
    for i, (p, j) in enumerate(zip(polys, robot, strict=True)):
        np.testing.assert_array_equal(u[:, i], braking_acceleration(p, j, x[:, i, :], 0.008))


def test_interval_next_to_a_limit_is_the_exact_stopping_bound() -> None:
    """Regression (found by hypothesis): 0.36 µrad from q_min at -2.5 mrad/s, T = 1 ms.

    The joint must stop within d before q_min: u >= v² / (2 d), which a grid-based LP misses.
    """
    lim = JointLimits(q_min=0.0, q_max=3.0, v_min=-0.0025, v_max=0.02, a_min=-9.0, a_max=9.0)
    d, v = 1.192092896e-07 * 3.0, -0.0025
    poly = optimal_polygon(lim, 2)
    lo, hi = (float(a) for a in interval(poly, lim, [d, v], 0.001, tol=0))
    assert lo == pytest.approx(v**2 / (2 * d), rel=1e-9)
    assert lo <= hi
    # The runtime interval keeps the position ε_q / 2 inside the limit instead.
    eps = joint_tolerance(lim, 0.001)
    lo, hi = (float(a) for a in interval(poly, lim, [d, v], 0.001))
    assert lo == pytest.approx(v**2 / (2 * (d - 0.5 * eps.q)), rel=1e-9)
