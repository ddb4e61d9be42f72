"""The pink and mink runs of the IK demo (:mod:`viability.lab.demos.ik`): ``q⁺ = q + T v⁺``.

Each stack solves a ``PostureTask`` on all joints with its own limits (``own``), a held-velocity
box (``box``) or :class:`viability.integrations.pink.ViabilityLimit` /
:class:`viability.integrations.mink.ViabilityLimit` (``viability``: the solver's velocity is
also projected onto the certified box before it is integrated, ``limit.project``).
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.lab.demos.ik import (
    FINGERS,
    JOINTS,
    PERIOD,
    Q0,
    SOLVER,
    SOLVER_OPTIONS,
    IKRun,
    _box,
    _brake,
    _Clock,
    _run,
    _times,
    panda_constraints,
    panda_mujoco_model,
    panda_urdf,
    reference,
)
from viability.limits import RobotLimits

__all__ = ["run_velocity_stack"]

_Arr = NDArray[np.float64]


class _HeldBox:
    """Eqs. 4–6 with ``q⁺ = q + T v⁺`` as rows on ``Δq`` (nv,); holds the last velocity."""

    def __init__(self, lim: RobotLimits, q_index: NDArray[np.intp], v_index: NDArray[np.intp],
                 nv: int) -> None:
        self.lim, self.qi, self.vi = lim, q_index, v_index
        P = np.zeros((7, nv))
        P[np.arange(7), v_index] = 1.0
        self.G = np.vstack([P, -P])
        self.v = np.zeros(nv)

    def rows(self, q: _Arr, dt: float) -> tuple[_Arr, _Arr]:
        v = self.v[self.vi]
        lo, hi = _box(self.lim, q[self.qi], v, PERIOD**2)
        return self.G, np.r_[dt * (v + dt * hi), -dt * (v + dt * lo)]


def _pink_limits(variant: str, model: Any, lim: RobotLimits) -> tuple[list[Any], list[Any]]:
    """The limits passed to ``pink.solve_ik`` and those that hold the last velocity."""
    from pink.limits import AccelerationLimit, ConfigurationLimit, Limit, VelocityLimit

    from viability.integrations.pink import ViabilityLimit

    if variant == "viability":
        ours = ViabilityLimit(model, panda_constraints("velocity"))
        return [ours], [ours]
    if variant == "own":
        acc = np.zeros(model.nv)
        acc[:7] = lim.a_max
        held = AccelerationLimit(model, acc)
        return [ConfigurationLimit(model), VelocityLimit(model), held], [held]

    class PinkBox(Limit):  # type: ignore[misc]
        def __init__(self) -> None:
            self.box = _HeldBox(lim, np.arange(7), np.arange(7), model.nv)

        def compute_qp_inequalities(self, configuration: Any, dt: float) -> Any:
            return self.box.rows(configuration.q, dt)

        def set_last_integration(self, v: _Arr, dt: float) -> None:
            self.box.v = np.array(v, dtype=float)

    box = PinkBox()
    return [box], [box]


def _mink_limits(variant: str, model: Any, lim: RobotLimits) -> tuple[list[Any], list[Any]]:
    import mink

    from viability.integrations.mink import ViabilityLimit

    if variant == "viability":
        ours = ViabilityLimit(model, panda_constraints("velocity"))
        return [ours], [ours]
    if variant == "own":
        vel = {n: float(x) for n, x in zip(JOINTS, lim.v_max, strict=True)}
        return [mink.ConfigurationLimit(model), mink.VelocityLimit(model, vel)], []

    class MinkBox(mink.Limit):  # type: ignore[misc]
        def __init__(self) -> None:
            self.box = _HeldBox(lim, np.asarray(model.jnt_qposadr[:7]),
                                np.asarray(model.jnt_dofadr[:7]), model.nv)

        def compute_qp_inequalities(self, configuration: Any, dt: float) -> Any:
            return mink.Constraint(*self.box.rows(configuration.data.qpos, dt))

        def set_last_integration(self, v: _Arr, dt: float) -> None:
            self.box.v = np.array(v, dtype=float)

    box = MinkBox()
    return [box], [box]


@contextmanager
def _quiet() -> Iterator[None]:
    """Silence pink's per-step "out of limits" warnings (the run measures them itself)."""
    previous = logging.root.manager.disable
    logging.disable(logging.WARNING)
    try:
        yield
    finally:
        logging.disable(previous)


def run_velocity_stack(stack: str, variant: str, steps: int) -> IKRun:
    """Run pink or mink with a ``PostureTask`` on all joints, integrated ``q⁺ = q + T v⁺``."""
    lim = panda_constraints("velocity").description.robot_limits()
    T = PERIOD
    t = _times(steps)
    q_ref = reference(t)[0]
    q, v = np.zeros((steps + 1, 7)), np.zeros((steps + 1, 7))
    q[0] = Q0
    clock = _Clock()
    with _quiet(), np.errstate(invalid="ignore"):
        conf, task, solve, limits, held, no_solution = _setup(stack, variant, lim)
        for k in range(steps):
            task.set_target(np.r_[q_ref[k + 1], FINGERS, FINGERS])
            with clock.step():
                try:
                    vel = solve(conf, [task], T, solver=SOLVER, limits=limits,
                                **SOLVER_OPTIONS)
                    if variant == "viability":  # the solver's v onto the certified box
                        vel, _ = limits[0].project(conf, vel)
                    failed = False
                except no_solution:
                    failed = True
            clock.failed.append(failed)
            if failed:
                vel = np.zeros(conf.model.nv)
                vel[:7] = v[k] + T * _brake(lim, v[k])
            conf.integrate_inplace(vel, T)
            for h in held:
                h.set_last_integration(vel, T)
            q[k + 1], v[k + 1] = np.asarray(conf.q)[:7], vel[:7]
    return _run(stack, variant, lim, t, q, v, clock)


def _setup(stack: str, variant: str, lim: RobotLimits) -> tuple[Any, ...]:
    """Configuration, posture task, solve function, limits, held limits, failure exception."""
    q0 = np.r_[Q0, FINGERS, FINGERS]
    if stack == "pink":
        import pink
        import pinocchio as pin
        from pink.exceptions import NoSolutionFound as PinkFailure
        from pink.tasks import PostureTask

        model = pin.buildModelFromUrdf(str(panda_urdf()))
        conf = pink.Configuration(model, model.createData(), q0)
        limits, held = _pink_limits(variant, model, lim)

        def solve(*args: Any, **kw: Any) -> Any:
            return pink.solve_ik(*args, safety_break=False, **kw)

        return conf, PostureTask(cost=1.0), solve, limits, held, PinkFailure
    import mink

    model = panda_mujoco_model()
    conf = mink.Configuration(model, q0)
    limits, held = _mink_limits(variant, model, lim)
    return (conf, mink.PostureTask(model, cost=1.0), mink.solve_ik, limits, held,
            mink.NoSolutionFound)
