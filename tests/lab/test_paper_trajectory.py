"""The reference of Eq. 33 and its trapezoidal timing law."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from viability.errors import SetError
from viability.lab.paper import LineReference, trapezoid
from viability.paper import Q_END, Q_START


@settings(max_examples=30, deadline=None)
@given(t_end=st.floats(0.5, 5.0), f=st.floats(0.05, 0.5))
def test_timing_law_runs_from_0_to_1_with_the_trapezoid_peak(t_end: float, f: float) -> None:
    t = np.linspace(-0.1, t_end + 0.1, 2001)
    r, rd, _ = trapezoid(t, t_end, f)
    assert r[0] == 0.0 and r[-1] == 1.0
    assert np.all(np.diff(r) >= -1e-15)
    assert rd.max() == pytest.approx(1.0 / (t_end * (1.0 - f)))
    np.testing.assert_allclose(r + trapezoid(t_end - t, t_end, f)[0], 1.0, atol=1e-12)


def test_timing_law_derivatives_match_finite_differences() -> None:
    t = np.linspace(0.0, 2.0, 4001)
    r, rd, rdd = trapezoid(t, 2.0, 0.3)
    np.testing.assert_allclose(np.gradient(r, t)[1:-1], rd[1:-1], atol=2e-3)
    inner = (np.abs(t - 0.6) > 0.01) & (np.abs(t - 1.4) > 0.01) & (t > 0.01) & (t < 1.99)
    np.testing.assert_allclose(np.gradient(rd, t)[inner], rdd[inner], atol=1e-6)


def test_line_reference_goes_from_start_to_end() -> None:
    ref = LineReference(Q_START, Q_END, 2.07)
    q, qd, _ = ref([0.0, 2.07, 3.0])
    np.testing.assert_allclose(q[0], Q_START)
    np.testing.assert_allclose(q[1], Q_END)
    np.testing.assert_allclose(qd[2], 0.0)


@pytest.mark.parametrize(("args", "message"), [
    ((1.0, 0.0), "f must be in (0, 0.5], got 0.0"),
    ((1.0, 0.6), "f must be in (0, 0.5], got 0.6"),
    ((-1.0, 0.3), "t_end must be > 0, got -1.0"),
])
def test_timing_law_rejects_bad_parameters(args: tuple[float, float], message: str) -> None:
    with pytest.raises(SetError) as e:
        trapezoid(0.0, *args)
    assert str(e.value) == message


def test_line_reference_needs_matching_shapes() -> None:
    with pytest.raises(SetError, match=r"q_start and q_end must have one shape \(n,\)"):
        LineReference(np.zeros(2), np.zeros(3), 1.0)
