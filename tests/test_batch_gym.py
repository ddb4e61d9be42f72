"""The gymnasium wrappers: a policy that drives the joints into their limits is stopped in time."""

from __future__ import annotations

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
pytest.importorskip("array_api_compat")

from viability.certify import sampled_polygon  # noqa: E402
from viability.certify.batch import BatchStepBounds  # noqa: E402
from viability.integrations.errors import IntegrationError  # noqa: E402
from viability.integrations.gym import VectorViabilityAction, ViabilityAction  # noqa: E402
from viability.paper import ur10_limits  # noqa: E402

LIM, T = ur10_limits(), 0.008


class Joints(gymnasium.Env):
    """Six double integrators sampled at T: the action is the acceleration (clipped to its
    limits, as robot learning does by hand), the observation the stacked state."""

    def __init__(self) -> None:
        self.action_space = gymnasium.spaces.Box(-np.inf, np.inf, (6,), dtype=np.float64)
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (12,), dtype=np.float64)
        self.x = np.zeros(12)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = np.zeros(12)
        return self.x.copy(), {}

    def step(self, action):
        u = np.clip(action, LIM.a_min, LIM.a_max)
        q, v = self.x[:6], self.x[6:]
        self.x = np.r_[q + T * v + 0.5 * T * T * u, v + T * u]
        return self.x.copy(), 0.0, False, False, {"u": u}


def _within(x: np.ndarray) -> bool:
    q, v = x[..., :6], x[..., 6:]
    return bool((q >= LIM.q_min).all() and (q <= LIM.q_max).all()
                and (v >= LIM.v_min).all() and (v <= LIM.v_max).all())


BB = BatchStepBounds([sampled_polygon(j, 4, T) for j in LIM], LIM, T)


def test_the_wrapper_stops_a_policy_that_clipping_alone_does_not() -> None:
    push = LIM.a_max * 10.0  # full throttle towards the upper limits
    bare = Joints()
    bare.reset()
    for _ in range(400):
        bare.step(push)
    assert not _within(bare.x)  # the clip kept the acceleration, not the position
    env = ViabilityAction(Joints(), BB, lambda e: e.unwrapped.x)
    env.reset()
    moved = []
    for _ in range(400):
        _, _, _, _, info = env.step(push)
        assert _within(env.unwrapped.x) and BB.inside(env.unwrapped.x).all()
        moved.append(float(info["viability_moved"]))
        assert not info["viability_braked"].any()
    assert min(moved) > 0 and env.moved == moved[-1]


def test_the_vector_wrapper_filters_every_environment() -> None:
    venv = gymnasium.vector.SyncVectorEnv([Joints for _ in range(3)])
    env = VectorViabilityAction(venv, BB, lambda e: np.stack([s.x for s in e.envs]))
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(300):
        wish = rng.uniform(-3, 3, (3, 6)) * LIM.a_max + LIM.a_max * 5.0 * np.r_[1, -1, 1][:, None]
        _, _, _, _, info = env.step(wish)
        states = np.stack([s.x for s in venv.envs])
        assert _within(states) and BB.inside(states).all()
    assert info["viability_moved"].shape == (3,) and (info["viability_moved"] > 0).all()


def test_bad_arguments_are_named() -> None:
    with pytest.raises(IntegrationError, match=r"^bounds must be a BatchStepBounds, got int$"):
        ViabilityAction(Joints(), 3, lambda e: e.x)  # type: ignore[arg-type]
    with pytest.raises(IntegrationError, match=r"^kind must be one of acceleration, velocity, "
                                               r"position_delta, got 'torque'$"):
        ViabilityAction(Joints(), BB, lambda e: e.x, kind="torque")
    with pytest.raises(IntegrationError, match=r"^kind='velocity' needs bounds for "
                                               r"integration='velocity'"):
        ViabilityAction(Joints(), BB, lambda e: e.x, kind="velocity")
    with pytest.raises(IntegrationError, match=r"^state must be a callable"):
        ViabilityAction(Joints(), BB, None)  # type: ignore[arg-type]
