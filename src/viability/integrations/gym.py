"""A gymnasium action wrapper: every action a policy takes, moved to the closest certified one.

:class:`ViabilityAction` wraps an environment (:class:`ViabilityAction`, a
``gymnasium.ActionWrapper``) or a vector environment (:class:`VectorViabilityAction`, a
``gymnasium.vector.VectorActionWrapper``) whose action is, per joint, an acceleration
(``kind="acceleration"``), a next velocity (``"velocity"``) or a position increment
(``"position_delta"``, ``Δq = T v⁺``), and clips it to the certified box of the current state
(:class:`~viability.certify.batch.BatchStepBounds`): the joints stay in their certified sets,
and within their limits, whatever the policy does. How far each action was moved is in
``info["viability_moved"]`` (and ``braked`` joints, outside their set, in
``info["viability_braked"]``), and in the attributes ``moved`` and ``braked``.

The wrapper needs the robots' stacked state ``(q_1..q_n, q̇_1..q̇_n)``: ``state(env)`` returns
it, shape (2 n,) (``(num_envs, 2 n)`` for a vector environment). ``pip install
'viability[gym]'`` (gymnasium).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium

from viability.certify.batch import BatchStepBounds
from viability.integrations.errors import IntegrationError

__all__ = ["KINDS", "VectorViabilityAction", "ViabilityAction"]

#: The action kinds and the projection of each.
KINDS: dict[str, str] = {"acceleration": "project_acceleration",
                         "velocity": "project_velocity",
                         "position_delta": "project_position_delta"}


def _projection(bounds: Any, kind: Any) -> Callable[[Any, Any], tuple[Any, Any, Any]]:
    if not isinstance(bounds, BatchStepBounds):
        raise IntegrationError(f"bounds must be a BatchStepBounds, got {type(bounds).__name__}")
    if kind not in KINDS:
        raise IntegrationError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if kind != "acceleration" and bounds.integration != "velocity":
        raise IntegrationError(f"kind={kind!r} needs bounds for integration='velocity', got "
                               f"{bounds.integration!r}")
    fn: Callable[[Any, Any], tuple[Any, Any, Any]] = getattr(bounds, KINDS[kind])
    return fn


class _Filter:
    """What both wrappers share: the projection and what it last did."""

    def _setup(self, bounds: BatchStepBounds, state: Callable[[Any], Any], kind: str) -> None:
        self.project = _projection(bounds, kind)
        if not callable(state):
            raise IntegrationError(f"state must be a callable env -> stacked state, got "
                                   f"{type(state).__name__}")
        self.bounds, self.kind, self.state = bounds, kind, state
        self.moved: Any = None
        self.braked: Any = None

    def _filter(self, env: Any, action: Any) -> Any:
        safe, self.moved, self.braked = self.project(self.state(env), action)
        return safe

    def step(self, action: Any) -> Any:
        """The wrapped step on the filtered action; ``info`` says how far it moved."""
        obs, reward, terminated, truncated, info = super().step(action)  # type: ignore[misc]
        return obs, reward, terminated, truncated, {
            **info, "viability_moved": self.moved, "viability_braked": self.braked}


class ViabilityAction(_Filter, gymnasium.ActionWrapper):  # type: ignore[misc]
    """An environment whose actions are clipped to the certified box (module docstring).

    Args:
        env: The environment; its action is ``n`` joints' accelerations, next velocities or
            position increments.
        bounds: The filter of its robot (:class:`~viability.certify.batch.BatchStepBounds`).
        state: ``state(env)`` → the stacked state (2 n,) [rad, rad/s] before the action.
        kind: ``"acceleration"``, ``"velocity"`` or ``"position_delta"`` (the last two need
            ``integration="velocity"`` bounds).

    Raises:
        IntegrationError: Bad arguments.
    """

    def __init__(self, env: Any, bounds: BatchStepBounds, state: Callable[[Any], Any],
                 kind: str = "acceleration") -> None:
        gymnasium.ActionWrapper.__init__(self, env)
        self._setup(bounds, state, kind)

    def action(self, action: Any) -> Any:
        """The certified action closest to ``action`` (``moved``, ``braked`` updated)."""
        return self._filter(self.env, action)


class VectorViabilityAction(_Filter, gymnasium.vector.VectorActionWrapper):  # type: ignore[misc]
    """A vector environment whose actions, (num_envs, n), are clipped to the certified boxes.

    As :class:`ViabilityAction`, with ``state(env)`` → (num_envs, 2 n); ``bounds`` may hold
    one robot for every environment or one per environment
    (:class:`~viability.certify.batch.BatchStepBounds` with ``E = num_envs``).
    """

    def __init__(self, env: Any, bounds: BatchStepBounds, state: Callable[[Any], Any],
                 kind: str = "acceleration") -> None:
        gymnasium.vector.VectorActionWrapper.__init__(self, env)
        self._setup(bounds, state, kind)

    def actions(self, actions: Any) -> Any:
        """The certified actions closest to ``actions`` (``moved``, ``braked`` updated)."""
        return self._filter(self.env, actions)
