"""Joint-space MPC of the paper's Eq. 34: pure condensed QP build, QP backends, the controller.

* :mod:`viability.mpc.qp` — what every condensed per-joint QP has (:class:`BatchQP`): its
  step vectors, plan check and row stacking, shared by both MPCs.
* :mod:`viability.mpc.build` — the condensed per-joint QPs, built once (no solver).
* :mod:`viability.mpc.backend` — the backend protocol; :mod:`viability.mpc.daqp_` (default)
  and :mod:`viability.mpc.osqp_`, one file each.
* :mod:`viability.mpc.controller` — :class:`JointSpaceMPC`: build vectors → solve → check →
  fall back.
* :mod:`viability.mpc.jerk` — :class:`JerkMPC`, the jerk-input MPC of jerk-limited joints
  (:mod:`viability.jerk`), on the same backends.

Examples:
    >>> import numpy as np
    >>> from viability.mpc import JointSpaceMPC, MPCConfig
    >>> from viability.paper import ur10_limits
    >>> mpc = JointSpaceMPC(ur10_limits(), MPCConfig(position_mode="polygon", sides=4))
    >>> res = mpc.step(np.zeros(12), np.zeros((20, 6)))
    >>> res.status, res.predicted_q.shape
    ('solved', (20, 6))
"""

from viability.mpc.backend import STATUSES, BatchSolution, QPBackend, Screened, load_backend
from viability.mpc.build import CondensedQP, QPVectors, build_qp, horizon_maps, joint_sets
from viability.mpc.config import POLYGON_KINDS, POSITION_MODES, MPCConfig
from viability.mpc.controller import PLAN_TOL, JointSpaceMPC, StepResult, stop_braking
from viability.mpc.jerk import JerkMPC, JerkMPCConfig
from viability.mpc.qp import BatchQP

__all__ = [
    "PLAN_TOL",
    "POLYGON_KINDS",
    "POSITION_MODES",
    "STATUSES",
    "BatchQP",
    "BatchSolution",
    "CondensedQP",
    "JerkMPC",
    "JerkMPCConfig",
    "JointSpaceMPC",
    "MPCConfig",
    "QPBackend",
    "QPVectors",
    "Screened",
    "StepResult",
    "build_qp",
    "horizon_maps",
    "joint_sets",
    "load_backend",
    "stop_braking",
]
