r"""The velocity-level IK step, certified: the logic behind pink's and mink's limits.

pink and mink solve, at every step, for a displacement ``Δq = v⁺ dt`` in the tangent space and
integrate ``q⁺ = q ⊕ Δq``: for a one-dof joint, the *velocity* scheme of
:mod:`viability.certify.scheme`,

.. math::

    \dot q^+ = \dot q + T u, \qquad q^+ = q + T \dot q^+,

with ``u = (v⁺ - q̇)/T`` the acceleration the step implies. The state of the joint is ``(q, q̇)``
with ``q̇`` the velocity integrated at the *previous* step — which neither stack keeps, so
:class:`VelocityStep` holds it. At each step it returns the exact box of next velocities,
:meth:`~viability.certify.StepBounds.velocity_box` on the constrained joints, as the rows

.. math::

    \begin{bmatrix} P \\ -P \end{bmatrix} \Delta q \le
    \begin{bmatrix} T\, v^+_{hi} \\ -T\, v^+_{lo} \end{bmatrix},
    \qquad P = I_{nv}[\text{v\_index}], \quad \text{shape } (2n, nv),

on the stack's own step variable. Any ``Δq`` meeting them keeps every constrained joint
inside its certified set and its position, velocity and acceleration limits, for ever (the
sets must be certified for ``integration="velocity"`` and the period ``T = dt``).

**The held velocity.** It starts at ``velocity`` (default zero: the robot at rest) and is
replaced by :meth:`VelocityStep.set_last_integration` with the velocity the stack integrated
(what ``solve_ik`` returned). If the configuration moves between two steps without that call,
the next step raises :class:`~viability.integrations.errors.StaleVelocityError` instead of
guessing; :meth:`VelocityStep.reset` starts again (after moving the robot by other means).

**A joint outside its set** (a start state outside it, a velocity that was not the one
integrated) has no admissible velocity; its box becomes the single velocity of the braking law
(:meth:`~viability.certify.StepBounds.braking`: least violation, back to rest inside the
limits), so the QP stays feasible, and its name is listed in :attr:`VelocityStep.outside`.

**A loose solver.** The guarantee needs the integrated velocity inside the box up to
round-off, and a QP solver meets its rows only to its tolerance (DAQP's default
``primal_tol = 1e-6``; OSQP's ``eps_abs = 1e-3`` on ``Δq``). :meth:`VelocityStep.project`
clips the solver's velocity to the box before it is integrated, which makes the guarantee
independent of the solver's accuracy. Without it, :meth:`VelocityStep.set_last_integration`
measures how far the integrated velocity is outside the last box
(:attr:`VelocityStep.excess`, [rad/s]) and warns once
(:class:`~viability.integrations.errors.SolverToleranceWarning`) when that exceeds a quarter
of the velocity allowance.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_reals, first_non_finite
from viability.certify import StepBounds
from viability.certify.tolerance import REL_TOL, tolerance
from viability.integrations.errors import (
    IntegrationError,
    SolverToleranceWarning,
    StaleVelocityError,
)
from viability.integrations.layout import JointLayout, check_velocity
from viability.io import RobotConstraints
from viability.limits import JointLimits, RobotLimits

__all__ = ["VelocityStep", "step_limits"]

#: Relative tolerance on ``dt`` against the certified period.
DT_RTOL = 1e-9


def step_limits(constraints: RobotConstraints) -> RobotLimits:
    """The joints' limits as :class:`~viability.limits.RobotLimits`, for :class:`StepBounds`.

    A continuous joint (velocity band) has no position limits; it gets a placeholder range
    ``±L`` with ``L = max(1, q̇²/|q̈|)`` [rad], wide enough for its speeds, so that the round-off
    allowance of its velocity is never larger than the band's. Its rows ignore the position.
    """
    joints = []
    for j in constraints.joints:
        s = j.spec
        if s.bounded:
            joints.append(s.limits())
            continue
        L = max(1.0, max(s.v_max, -s.v_min) ** 2 / min(-s.a_min, s.a_max))
        joints.append(JointLimits(q_min=-L, q_max=L, v_min=s.v_min, v_max=s.v_max,
                                  a_min=s.a_min, a_max=s.a_max, name=s.name))
    return RobotLimits.from_joints(joints)


def _check_constraints(constraints: RobotConstraints) -> float:
    if constraints.period is None:
        raise IntegrationError("constraints are certified in continuous time; a velocity-level "
                               "IK steps with a period: build them with period=dt")
    if constraints.integration not in (None, "velocity"):
        raise IntegrationError(f"constraints are certified for the {constraints.integration} "
                               f"scheme, but pink and mink integrate q+ = q + dt v+: build "
                               f"them with integration='velocity'")
    bad = [j.name for j in constraints.joints if not j.certified]
    if bad:
        raise IntegrationError(f"joints {', '.join(bad)} are not certified for period "
                               f"{constraints.period:g} s (see their certificate's witness)")
    return float(constraints.period)


class VelocityStep:
    """Certified next-velocity box of a velocity-level IK, on a stack's own vectors.

    Args:
        constraints: Certified constraints (``period = dt``, ``integration="velocity"``).
        layout: Where their joints sit in the stack's ``q`` and ``v``
            (:func:`~viability.integrations.layout.pinocchio_layout`,
            :func:`~viability.integrations.layout.mujoco_layout`).
        velocity: The velocity held at the start [rad/s], shape (nv,); default zero.
        tol: Relative tolerance of the round-off allowance.

    Attributes:
        constraints: The constraints; ``period``: their period ``T`` [s].
        layout: The joint layout.
        bounds: The :class:`~viability.certify.StepBounds` (velocity scheme) of the joints.
        projection_matrix: ``P``, shape (n, nv); ``G = [P; -P]``, shape (2 n, nv), read-only.
        outside: Names of the joints outside their set at the last step (braked).
        excess: How far the last integrated velocity was outside the last box [rad/s].

    Examples:
        >>> import numpy as np
        >>> from viability.io import example_path, robot_constraints
        >>> from viability.integrations.layout import JointLayout
        >>> rc = robot_constraints(example_path("ur10"), example_path("ur10", "limits"),
        ...                        period=0.008, integration="velocity")
        >>> layout = JointLayout(rc.names, np.arange(6), np.arange(6), nq=6, nv=6)
        >>> step = VelocityStep(rc, layout)
        >>> G, h = step.inequalities(np.zeros(6), dt=0.008)
        >>> G.shape, h.shape, round(float(h[0]), 6)  # from rest: |v+| <= T * 3 rad/s^2
        ((12, 6), (12,), 0.000192)
    """

    def __init__(self, constraints: RobotConstraints, layout: JointLayout,
                 velocity: ArrayLike | None = None, *, tol: float = REL_TOL) -> None:
        if not isinstance(layout, JointLayout):
            raise IntegrationError(f"layout must be a JointLayout, got {type(layout).__name__}")
        if tuple(constraints.names) != layout.names:
            raise IntegrationError(f"layout names {list(layout.names)} differ from the "
                                   f"constraints' {list(constraints.names)}")
        self.period = _check_constraints(constraints)
        self.constraints = constraints
        self.layout = layout
        limits = step_limits(constraints)
        self.bounds = StepBounds(constraints.polygons, limits, self.period,
                                 integration="velocity", tol=tol)
        self._slack = np.array([0.25 * tolerance(j, self.period, tol).v for j in limits])
        self._slack_min = float(self._slack.min())
        self._warned = False
        n, nv = layout.n, layout.nv
        P = np.zeros((n, nv))
        P[np.arange(n), layout.v_index] = 1.0
        self.projection_matrix = P
        self.G = np.vstack([P, -P])
        for arr in (P, self.G):
            arr.setflags(write=False)
        self._q_take = np.maximum(layout.q_index, 0)
        self._q_used = None if bool(np.all(layout.q_index >= 0)) else layout.q_index >= 0
        self.reset(velocity)

    def reset(self, velocity: ArrayLike | None = None) -> None:
        """Forget the history: hold ``velocity`` [rad/s] (nv,), default zero (at rest)."""
        v = (np.zeros(self.layout.nv) if velocity is None
             else check_velocity(velocity, self.layout.nv))
        v.setflags(write=False)
        self._v = v
        self._q_seen: NDArray[np.float64] | None = None
        self._told = True
        self._box: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self.outside: tuple[str, ...] = ()
        self.excess = 0.0

    @property
    def velocity(self) -> NDArray[np.float64]:
        """The held velocity [rad/s], shape (nv,): the one integrated at the last step."""
        return self._v

    def set_last_integration(self, velocity: ArrayLike, dt: float) -> None:
        """Hold the velocity the stack integrated, ``q⁺ = q ⊕ velocity · dt``.

        Args:
            velocity: Tangent velocity [rad/s], shape (nv,) (what ``solve_ik`` returned).
            dt: Integration timestep [s]; must be the certified period.
        """
        self.check_dt(dt)
        v = check_velocity(velocity, self.layout.nv)
        v.setflags(write=False)
        self._v = v
        self._told = True
        if self._box is not None:
            self._check_excess(v[self.layout.v_index], *self._box)

    def _check_excess(self, v: NDArray[np.float64], lo: NDArray[np.float64],
                      hi: NDArray[np.float64]) -> None:
        over = np.maximum(v - hi, lo - v)
        self.excess = max(float(over.max()), 0.0)
        if self._warned or self.excess <= self._slack_min:
            return
        worst = int(np.argmax(over - self._slack))
        if over[worst] <= self._slack[worst]:
            return
        self._warned = True
        warnings.warn(f"the velocity integrated leaves the limit's box by {over[worst]:.3g} "
                      f"rad/s at joint {self.layout.names[worst]!r}, more than the round-off "
                      f"allowance ({self._slack[worst]:.3g} rad/s): the QP solver meets its "
                      f"rows only to its tolerance (DAQP's default primal_tol is 1e-6); pass "
                      f"primal_tol=1e-12 to solve_ik, or project v onto the box before "
                      f"integrating it (v, moved = limit.project(configuration, v))",
                      SolverToleranceWarning, stacklevel=3)

    def check_dt(self, dt: float) -> float:
        """``dt`` if it is the certified period (relative 1e-9), else an IntegrationError."""
        if not (isinstance(dt, (int, float)) and math.isclose(dt, self.period,
                                                                 rel_tol=DT_RTOL)):
            raise IntegrationError(f"dt must be the period the sets are certified for "
                                   f"({self.period:g} s), got dt={dt!r}; build the limit "
                                   f"with that dt")
        return float(dt)

    def state(self, q: ArrayLike) -> NDArray[np.float64]:
        """The stacked state ``(q_1..q_n, q̇_1..q̇_n)`` (2 n,) from the stack's ``q`` (nq,).

        Velocities are the held ones; a continuous joint's position is 0 (its rows ignore it).
        """
        qs = check_reals("configuration q", q, exc=IntegrationError)
        if qs.shape != (self.layout.nq,):
            raise IntegrationError(f"configuration q must have shape ({self.layout.nq},), got "
                                   f"{qs.shape}")
        bad = first_non_finite(qs)
        if bad is not None:
            raise IntegrationError(f"configuration q must hold finite numbers, got {bad}")
        pos = qs[self._q_take]
        if self._q_used is not None:
            pos = np.where(self._q_used, pos, 0.0)
        return np.concatenate((pos, self._v[self.layout.v_index]))

    def velocity_box(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Admissible next velocities ``[v⁺_lo, v⁺_hi]`` [rad/s] of each joint, each (n,).

        Also records the joints outside their set (their box is the braking velocity) in
        :attr:`outside`, and raises :class:`StaleVelocityError` if the configuration moved
        since the last call without :meth:`set_last_integration`.
        """
        x = self.state(q)
        pos = x[:self.layout.n]
        if not self._told and self._q_seen is not None and bool((pos != self._q_seen).any()):
            raise StaleVelocityError(
                "the configuration moved since the last step, but the limit was not told the "
                "velocity that moved it: call limit.set_last_integration(v, dt) after each "
                "configuration.integrate_inplace(v, dt), or limit.reset() after moving the "
                "robot otherwise")
        self._q_seen, self._told = pos, False
        lo, hi = self.bounds.velocity_box(x)
        bad = ~(lo <= hi)
        self.outside = ()
        if bad.any():
            stop = x[self.layout.n:] + self.period * self.bounds.braking(x)
            lo, hi = np.where(bad, stop, lo), np.where(bad, stop, hi)
            self.outside = tuple(np.asarray(self.layout.names)[bad].tolist())
        self._box = (lo, hi)
        return lo, hi

    def project(self, q: ArrayLike, velocity: ArrayLike
                ) -> tuple[NDArray[np.float64], float]:
        """The solver's velocity clipped to the box of this step: the post-solve safety net.

        Each constrained joint's entry of ``velocity`` is clipped to its ``[v⁺_lo, v⁺_hi]``
        (:meth:`velocity_box`: the held velocity and the positions of ``q``; the box the
        rows of this step were built from, reused when ``q`` is the configuration they saw);
        a joint outside its set gets its braking velocity (and is listed in :attr:`outside`);
        every other entry (a free flyer, a mimic, a joint without rows) is returned as it is.
        An entry that is not finite (a failed solve: NaN, ±inf) is replaced by the joint's
        braking velocity, or by 0 where the entry has no rows, and ``moved`` is then ``inf``:
        what comes back can always be integrated.

        Args:
            q: The stack's configuration the rows were built at, shape (nq,).
            velocity: The solver's tangent velocity [rad/s] (m/s for a slide), shape (nv,).

        Returns:
            ``(velocity, moved)``: the clipped velocity, a new array of shape (nv,), and
            ``moved = max |clipped - velocity|`` [rad/s], the ∞-norm (0.0 when it was in the
            box, ``inf`` when an entry was not finite).

        Raises:
            IntegrationError: ``q`` or ``velocity`` of the wrong shape or not real numbers.
            StaleVelocityError: As :meth:`velocity_box`.
        """
        v = check_velocity(velocity, self.layout.nv, finite=False)
        box = self._box
        if (box is None or self._told or self._q_seen is None
                or bool((self.state(q)[:self.layout.n] != self._q_seen).any())):
            box = self.velocity_box(q)
        idx = self.layout.v_index
        out = v.copy()
        out[idx] = np.minimum(np.maximum(v[idx], box[0]), box[1])
        failed = ~np.isfinite(v)
        if not failed.any():
            return out, float(np.max(np.abs(out[idx] - v[idx])))
        x = self.state(q)  # a failed solve: its joints brake, entries without rows stop
        stop = x[self.layout.n:] + self.period * self.bounds.braking(x)
        out[idx] = np.where(failed[idx], stop, out[idx])
        out[~np.isfinite(out)] = 0.0
        return out, math.inf

    def inequalities(self, q: ArrayLike, dt: float
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The rows ``G Δq ≤ h`` on the step ``Δq = v⁺ dt`` (nv,): ``G`` (2 n, nv), ``h`` (2 n,).

        Args:
            q: The stack's configuration, shape (nq,).
            dt: Integration timestep [s]: the certified period.
        """
        T = self.check_dt(dt)
        lo, hi = self.velocity_box(q)
        return self.G, np.concatenate((T * hi, -T * lo))
