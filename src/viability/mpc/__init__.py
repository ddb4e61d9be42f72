"""Joint-space MPC of the paper's Eq. 34: pure condensed QP build, QP backends, the controller.

* :mod:`viability.mpc.qp` — what every condensed per-joint QP has (:class:`BatchQP`): its
  step vectors, plan check and row stacking, shared by both MPCs.
* :mod:`viability.mpc.build` — the condensed per-joint QPs, built once (no solver).
* :mod:`viability.mpc.backend` — the backend protocol and registry
  (:func:`register_backend`); :mod:`viability.mpc.daqp_` (default) and
  :mod:`viability.mpc.osqp_`, one file each.
* :mod:`viability.mpc.controller` — :class:`JointSpaceMPC`: build vectors → solve → check →
  fall back.
* :mod:`viability.mpc.core` — the same step compiled (numba), one call per step, driving DAQP
  through the C interface declared and checked in :mod:`viability.mpc.daqp_c`
  (``MPCConfig(core=...)``, ``VIABILITY_CORE``; loaded at construction, never at import).
* :mod:`viability.mpc.jerk` — :class:`JerkMPC`, the jerk-input MPC of jerk-limited joints
  (:mod:`viability.jerk`), on the same backends; :mod:`viability.mpc.jerk_core` its step
  compiled (``JerkMPCConfig(core=...)``).
* :mod:`viability.mpc.kernel` — what both compiled steps share: DAQP's C calls, the per-joint
  vectors, solve, plan check and clip, the workspaces.

Examples:
    >>> import numpy as np
    >>> from viability.mpc import JointSpaceMPC, MPCConfig
    >>> from viability.paper import ur10_limits
    >>> mpc = JointSpaceMPC(ur10_limits(), MPCConfig(position_mode="polygon", sides=4))
    >>> res = mpc.step(np.zeros(12), np.zeros((20, 6)))
    >>> res.status, res.predicted_q.shape
    ('solved', (20, 6))
"""

from viability._deprecation import moved_names
from viability.mpc.backend import (
    STATUSES,
    BackendFactory,
    BatchSolution,
    QPBackend,
    ReportsActive,
    load_backend,
    register_backend,
    registered_backends,
)
from viability.mpc.build import CondensedQP, QPVectors
from viability.mpc.config import MPCConfig
from viability.mpc.controller import JointSpaceMPC, StepResult
from viability.mpc.jerk import JerkMPC, JerkMPCConfig
from viability.mpc.qp import BatchQP

__all__ = [
    "STATUSES",
    "BackendFactory",
    "BatchQP",
    "BatchSolution",
    "CondensedQP",
    "JerkMPC",
    "JerkMPCConfig",
    "JointSpaceMPC",
    "MPCConfig",
    "QPBackend",
    "QPVectors",
    "ReportsActive",
    "StepResult",
    "load_backend",
    "register_backend",
    "registered_backends",
]

#: Names that left the package's API: still importable from here for one release, with a
#: DeprecationWarning naming their module.
__getattr__ = moved_names(__name__, {
    "PLAN_TOL": "viability.mpc.controller",
    "POLYGON_KINDS": "viability.mpc.config",
    "POSITION_MODES": "viability.mpc.config",
    "Screened": "viability.mpc.backend",
    "build_qp": "viability.mpc.build",
    "horizon_maps": "viability.mpc.build",
    "joint_sets": "viability.mpc.build",
    "stop_braking": "viability.mpc.controller",
})
