"""viability: joint limits that optimisation-based robot controllers can never get stuck on.

The names of the tour, at the top: the limits (:class:`JointLimits`, :class:`RobotLimits`),
the paper's polygon (:func:`optimal_polygon`, :func:`quarter_area_ratio`), the polygon
certified for a sampling period and its certificate (:func:`sampled_polygon`,
:func:`certify_polygon`), the one-step recipe (:func:`safe_input`, :class:`StepBounds`), a
robot file's constraints (:func:`robot_constraints`), the MPC (:class:`JointSpaceMPC`,
:class:`MPCConfig`) and the one error to catch (:class:`ViabilityError`). Everything else
lives in its layer, ground floor first (each imports only from the floors below it):

1. :mod:`viability.limits` — validated joint and robot limits; :mod:`viability.errors`.
2. :mod:`viability.sets` — maximal (Eq. 7), linear (Eq. 8) and optimal polygon (Eq. 23) sets.
3. :mod:`viability.certify` — discrete-time certificates, admissible accelerations, braking.
4. :mod:`viability.jerk` — the same for jerk-limited joints (third order).
5. :mod:`viability.mpc` — QP build (pure) and solve (one adapter per backend), MPC loops;
   :mod:`viability.io` — robot files in, solver-ready constraints out.
6. :mod:`viability.integrations` — pink and mink limits.
7. :mod:`viability.plots`, :mod:`viability.cli` — optional extras; the lab
   (:mod:`viability.lab`: benchmarks, the paper's experiments and report, the campaign, the
   demos) beside the CLI, which is the only way into it.

The full table of floors is the README's "Layout" (and the documentation's).

``JointSpaceMPC``, ``MPCConfig`` and ``robot_constraints`` are loaded on first use, so that
``import viability`` stays fast and needs no extra.

Examples:
    >>> import viability as vb
    >>> joint = vb.JointLimits.symmetric(q=3.0, v=2.0, a=3.0)
    >>> poly = vb.optimal_polygon(joint, sides=4)
    >>> poly.A.shape[1], bool(poly.contains([0.0, 0.0]))
    (2, True)
"""

import typing as _typing

from viability._deprecation import moved_names as _moved_names
from viability.certify import StepBounds, certify_polygon, safe_input, sampled_polygon
from viability.errors import ViabilityError
from viability.limits import JointLimits, RobotLimits
from viability.sets import optimal_polygon, quarter_area_ratio

if _typing.TYPE_CHECKING:
    from viability.io import robot_constraints
    from viability.mpc import JointSpaceMPC, MPCConfig

__version__ = "0.2.0"

__all__ = [
    "JointLimits",
    "JointSpaceMPC",
    "MPCConfig",
    "RobotLimits",
    "StepBounds",
    "ViabilityError",
    "certify_polygon",
    "optimal_polygon",
    "quarter_area_ratio",
    "robot_constraints",
    "safe_input",
    "sampled_polygon",
]

#: Loaded on first use (the MPC and the robot readers are heavier than the core).
_LAZY = {"JointSpaceMPC": "viability.mpc", "MPCConfig": "viability.mpc",
         "robot_constraints": "viability.io"}

#: Names that left the top level: still importable from here for one release, with a
#: DeprecationWarning naming their home.
_MOVED = {
    "Certificate": "viability.certify",
    "ConvexPolygon": "viability.sets",
    "LimitsError": "viability.errors",
    "MaximalSet": "viability.sets",
    "SetError": "viability.errors",
    "SolverError": "viability.errors",
    "StackedConstraints": "viability.sets",
    "ViablePolygon": "viability.sets",
    "admissible_interval": "viability.certify",
    "braking_acceleration": "viability.certify",
    "linear_set": "viability.sets",
    "robot_polygons": "viability.sets",
    "stack": "viability.sets",
}

__getattr__ = _moved_names(__name__, _MOVED, _LAZY)


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
