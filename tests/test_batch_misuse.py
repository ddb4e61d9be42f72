"""BatchStepBounds refuses bad arguments once, at the edge, naming the parameter and value."""

from __future__ import annotations

import numpy as np
import pytest

from viability.certify import StepBounds, sampled_polygon
from viability.certify.batch import BatchStepBounds
from viability.errors import SetError, ViabilityError
from viability.paper import ur10_limits

LIM, T = ur10_limits(), 0.008
SETS = [sampled_polygon(j, 4, T) for j in LIM]
BB = BatchStepBounds(SETS, LIM, T)


@pytest.mark.parametrize(("x", "message"), [
    (np.zeros((4, 11)), r"^x must be stacked states \(q_1\.\.q_n, qd_1\.\.qd_n\) of shape "
                        r"\(\.\.\., 12\), got shape \(4, 11\)$"),
    (np.float64(1.0), r"got shape \(\)$"),
    (np.zeros((2, 12)) + 1j, r"^x must be an array of real numbers"),
    ([["a"] * 12], r"^x must be an array of real numbers"),
])
def test_a_bad_state_is_named(x: object, message: str) -> None:
    for method in (BB.acceleration_box, BB.velocity_box, BB.inside, BB.braking):
        with pytest.raises(SetError, match=message):
            method(x)


def test_a_bad_action_is_named() -> None:
    x = np.zeros((4, 12))
    with pytest.raises(SetError, match=r"^u must have shape \(\.\.\., 6\) broadcasting to the "
                                       r"states' \(4, 6\), got shape \(4, 5\)$"):
        BB.project_acceleration(x, np.zeros((4, 5)))
    with pytest.raises(SetError, match=r"got shape \(3, 6\)$"):
        BB.project_acceleration(x, np.zeros((3, 6)))
    with pytest.raises(SetError, match=r"^v_next must be an array of real numbers"):
        BB.project_velocity(x, np.zeros((4, 6)) + 1j)
    out, moved, _ = BB.project_acceleration(x, np.zeros(6))  # one action for every robot
    assert out.shape == (4, 6) and moved.shape == (4,)


def test_a_position_delta_needs_the_velocity_scheme() -> None:
    with pytest.raises(SetError, match=r"^position_delta_box needs integration='velocity'"):
        BB.position_delta_box(np.zeros(12))
    with pytest.raises(SetError, match=r"^project_position_delta needs"):
        BB.project_position_delta(np.zeros(12), np.zeros(6))


def test_bad_construction_is_named_with_its_environment() -> None:
    with pytest.raises(SetError, match=r"^limits must be a RobotLimits or a sequence of them "
                                       r"\(one per environment\), got 'ur10'$"):
        BatchStepBounds(SETS, "ur10", T)  # type: ignore[arg-type]
    with pytest.raises(SetError, match=r"^limits\[1\] must be a RobotLimits, got int$"):
        BatchStepBounds([SETS, SETS], [LIM, 3], T)  # type: ignore[list-item]
    with pytest.raises(SetError, match=r"^sets must hold one sequence of sets per environment "
                                       r"\(2\), got 1$"):
        BatchStepBounds([SETS], [LIM, LIM], T)
    with pytest.raises(SetError, match=r"^environment 1: sets must hold one set per joint "
                                       r"\(6\), got 5$"):
        BatchStepBounds([SETS, SETS[:5]], [LIM, LIM], T)
    with pytest.raises(SetError, match=r"^environment 0: period must be"):
        BatchStepBounds([SETS], [LIM], float("nan"))
    with pytest.raises(SetError, match=r"^environment 0: .*certified for period 0\.008 s"):
        BatchStepBounds([SETS], [LIM], 0.004)


def test_environments_must_share_joints_period_scheme_and_tolerance() -> None:
    a = StepBounds(SETS, LIM, T)
    b = StepBounds(SETS, LIM, T, tol=1e-10)
    with pytest.raises(SetError, match=r"environment 1 has tol 1e-10, environment 0 1e-09$"):
        BatchStepBounds.from_bounds([a, b])
    with pytest.raises(SetError, match=r"^bounds must be a StepBounds or a sequence of them"):
        BatchStepBounds.from_bounds([])
    with pytest.raises(SetError, match=r"^bounds\[1\] must be a StepBounds, got str$"):
        BatchStepBounds.from_bounds([a, "b"])  # type: ignore[list-item]
    assert issubclass(SetError, ViabilityError) and BatchStepBounds.from_bounds([a, a]).envs == 2


def test_jax_without_float64_is_refused_with_the_fix() -> None:
    pytest.importorskip("jax")
    import subprocess
    import sys

    code = ("import numpy as np, jax.numpy as jnp\n"
            "from viability.certify import sampled_polygon\n"
            "from viability.certify.batch import BatchStepBounds\n"
            "from viability.errors import SetError\n"
            "from viability.paper import ur10_limits\n"
            "lim = ur10_limits()\n"
            "bb = BatchStepBounds([sampled_polygon(j, 4, 0.008) for j in lim], lim, 0.008)\n"
            "try:\n    bb.acceleration_box(jnp.zeros((2, 12)))\n"
            "except SetError as e:\n    print(e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={**__import__("os").environ, "JAX_ENABLE_X64": "0"})
    assert out.stdout.startswith("x must be convertible to float64 in its library, got "
                                 "float32 (for JAX: jax.config.update('jax_enable_x64', True))")


def test_importing_viability_imports_no_array_library() -> None:
    import subprocess
    import sys

    code = ("import sys, viability, viability.certify, viability.certify.batch\n"
            "print(sorted(m for m in ('torch', 'jax', 'array_api_compat', 'gymnasium') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"
