"""Exceptions of :mod:`viability.integrations`, all :class:`~viability.errors.ViabilityError`."""

from __future__ import annotations

from viability.errors import ViabilityError

__all__ = ["IntegrationError", "MissingExtraError", "SolverToleranceWarning", "StaleVelocityError"]


class IntegrationError(ViabilityError, ValueError):
    """A limit cannot be built or evaluated from the given arguments.

    Raised for constraints that do not fit the stack (continuous time, the acceleration scheme,
    not certified), a ``dt`` other than the certified period, joints the model lacks or cannot
    carry rows, and velocities of the wrong shape. The message names the argument and value.
    """


class StaleVelocityError(ViabilityError, RuntimeError):
    """The configuration moved but the limit was not told the velocity that moved it.

    The limit holds the velocity the stack integrated at the previous step (pink and mink
    keep none): call ``set_last_integration(v, dt)`` after each integration, or ``reset()``
    after moving the robot by other means.
    """


class MissingExtraError(ViabilityError, ImportError):
    """An integration module was imported without its stack installed.

    The message names the extra to install (``pip install 'viability[pink]'``).
    """


class SolverToleranceWarning(UserWarning):
    """The velocity integrated left the limit's box by more than the round-off allowance.

    Usually the QP solver's feasibility tolerance: DAQP accepts rows violated by up to its
    ``primal_tol`` (1e-6 by default, i.e. 1.6e-2 rad/s² at dt = 8 ms), OSQP its ``eps_abs``
    (1e-3). Project the solver's velocity onto the box before integrating it
    (``v, moved = limit.project(configuration, v)``), or pass a tight tolerance
    (``solve_ik(..., solver="daqp", primal_tol=1e-12)``).
    """
