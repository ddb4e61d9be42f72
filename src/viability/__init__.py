"""viability: joint limits that optimisation-based robot controllers can never get stuck on.

Layers, ground floor first (each imports only from the floors below it):

1. :mod:`viability.limits` — validated joint and robot limits.
2. :mod:`viability.sets` — maximal (Eq. 7), linear (Eq. 8) and optimal polygon (Eq. 23) sets.
3. :mod:`viability.certify` — discrete-time certificates, admissible accelerations, braking.
4. :mod:`viability.jerk` — the same for jerk-limited joints (third order).
5. :mod:`viability.mpc` — QP build (pure) and solve (one adapter per backend), MPC loops.
6. :mod:`viability.sim` — trajectories, the low-level joint loop, the paper's experiments.
7. :mod:`viability.plots`, :mod:`viability.report`, :mod:`viability.cli` — optional extras.

The full table of floors (with :mod:`viability.io`, :mod:`viability.integrations` and
:mod:`viability.bench`) is the README's "Layout".

Examples:
    >>> import viability as vb
    >>> joint = vb.JointLimits.symmetric(q=3.0, v=2.0, a=3.0)
    >>> poly = vb.optimal_polygon(joint, sides=4)
    >>> poly.A.shape[1], bool(poly.contains([0.0, 0.0]))
    (2, True)
"""

from viability.certify import (
    Certificate,
    admissible_interval,
    braking_acceleration,
    certify_polygon,
    sampled_polygon,
)
from viability.errors import LimitsError, SetError, SolverError, ViabilityError
from viability.limits import JointLimits, RobotLimits
from viability.sets import (
    ConvexPolygon,
    MaximalSet,
    StackedConstraints,
    ViablePolygon,
    linear_set,
    optimal_polygon,
    quarter_area_ratio,
    robot_polygons,
    stack,
)

__version__ = "0.2.0"

__all__ = [
    "Certificate",
    "ConvexPolygon",
    "JointLimits",
    "LimitsError",
    "MaximalSet",
    "RobotLimits",
    "SetError",
    "SolverError",
    "StackedConstraints",
    "ViabilityError",
    "ViablePolygon",
    "__version__",
    "admissible_interval",
    "braking_acceleration",
    "certify_polygon",
    "linear_set",
    "optimal_polygon",
    "quarter_area_ratio",
    "robot_polygons",
    "sampled_polygon",
    "stack",
]
