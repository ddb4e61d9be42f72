"""Hypothesis strategies shared by the tests: random valid joint limits.

Ranges cover asymmetric limits, joints too short to reach their velocity cap before braking,
reduced-speed joints with strong drives, and (:func:`wild_joint_limits`) limits over many
orders of magnitude with large offsets, as an adversary would pick them.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from viability.limits import JointLimits

pos = st.floats(min_value=1e-2, max_value=1e2, allow_nan=False, allow_infinity=False)


@st.composite
def joint_limits(draw: st.DrawFn) -> JointLimits:
    """Random valid JointLimits: asymmetric, short ranges and reduced speeds included."""
    q_min = draw(st.floats(min_value=-5.0, max_value=5.0))
    q_range = draw(st.floats(min_value=1e-3, max_value=10.0))
    v_max = draw(st.floats(min_value=0.02, max_value=10.0))
    v_min = -v_max * draw(st.floats(min_value=0.1, max_value=10.0))
    a_max = draw(st.floats(min_value=0.1, max_value=50.0))
    a_min = -a_max * draw(st.floats(min_value=0.1, max_value=10.0))
    return JointLimits(q_min=q_min, q_max=q_min + q_range, v_min=v_min, v_max=v_max,
                       a_min=a_min, a_max=a_max)


@st.composite
def short_joint_limits(draw: st.DrawFn) -> JointLimits:
    """Random limits whose range is too short to reach the velocity cap before braking."""
    lim = draw(joint_limits())
    v_max = draw(st.floats(min_value=1.0, max_value=10.0))
    a = draw(st.floats(min_value=0.1, max_value=5.0))
    q_range = v_max**2 / (2 * a) * draw(st.floats(min_value=0.01, max_value=0.9))
    return JointLimits(q_min=lim.q_min, q_max=lim.q_min + q_range, v_min=-v_max * 0.7,
                       v_max=v_max, a_min=-a, a_max=a * 1.3)


@st.composite
def wild_joint_limits(draw: st.DrawFn) -> JointLimits:
    """Adversarial limits: ranges 1e-4…10 rad at offsets up to ±1e3 rad, speeds 1e-3…10 and
    accelerations 1e-1…1e3 over many orders of magnitude, asymmetric by up to 100×."""
    q_range = 10 ** draw(st.floats(-4.0, 1.0))
    offset = draw(st.sampled_from([0.0, 1.0, -1.0])) * 10 ** draw(st.floats(-2.0, 3.0))
    v_max = 10 ** draw(st.floats(-3.0, 1.0))
    a_max = 10 ** draw(st.floats(-1.0, 3.0))
    ratio = st.floats(-2.0, 2.0).map(lambda e: 10**e)
    return JointLimits(q_min=offset - q_range / 2, q_max=offset + q_range / 2,
                       v_min=-v_max * draw(ratio), v_max=v_max,
                       a_min=-a_max * draw(ratio), a_max=a_max)


#: Sampling periods of the adversarial campaigns [s].
wild_periods = st.floats(-3.0, np.log10(0.2)).map(lambda e: float(10**e))
