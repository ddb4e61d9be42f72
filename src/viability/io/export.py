"""Constraints out: numpy, JSON and NPZ files that load back, and solver hand-offs.

Every function takes any *constraints* object with ``A`` (dense or :mod:`scipy.sparse`, shape
(m, k)) and ``b`` (shape (m,)): a :class:`~viability.io.RobotConstraints`, a
:class:`~viability.sets.StackedConstraints`, a single :class:`~viability.sets.ConvexPolygon`
(``k = 2``) or an :class:`ExportedConstraints` read back from a file. The constraint is always
``A x <= b``; for a robot ``x = (q_1…q_n, q̇_1…q̇_n)`` [rad, rad/s].

**JSON schema** (``viability.robot_constraints/1``, written by :func:`save_json`): the object's
``to_dict()``. Keys always present: ``A`` (list of m rows of k numbers), ``b`` (m numbers).
For a robot also: ``schema``, ``state_order`` (``"q_1..q_n, qd_1..qd_n"``), ``n``, ``names``,
``sides``, ``period`` (s, or null for continuous time), ``certified`` (all joints),
``rows`` (n ``[start, stop)`` pairs into A), ``skipped`` (URDF joint -> reason), and
``joints``: in stacked order, objects with ``name``, ``type`` (revolute / prismatic /
continuous), ``limits`` (``q_min``…``a_max``, null where the joint has none, and ``effort``
[N m] or null), ``A`` (the
joint's own rows on its ``(q, q̇)``, m_i × 2), ``b``, ``set`` (``polygon`` or
``velocity_band``), ``vertices``, ``area``, ``area_ratio``, ``quarter_area_ratio``,
``certified``, ``certificate`` (``viable``, ``worst_margin`` [rad/s²], ``vertices_checked``,
``witness``, ``mode``, ``period``, ``margins``…) and ``sources`` (quantity -> file,
``default``, ``default PATTERN`` or ``torque``). With accelerations from torque limits, also
``torque`` (``a_max``, ``effort``, ``b_bar``, ``M_bar_diag``, ``samples``, ``margin``,
``convergence``, ``check_ratio``, ``guarantee``). ``skipped`` holds every joint without rows
and why (fixed, mimic, passive, no range, ``velocity="0"``, excluded…); a robot whose movable
joints are all skipped has ``n`` = 0 and no row. Non-finite numbers are written as null.
:meth:`ExportedConstraints.select` / :meth:`~ExportedConstraints.reorder` pick joints by
name, as :class:`~viability.io.RobotConstraints` does; :mod:`viability.io.pinocchio` maps
either onto a pinocchio model's ``q`` / ``v``.

**NPZ schema** (:func:`save_npz`, loads with ``allow_pickle=False``): ``A`` float64 (m, k)
dense, ``b`` float64 (m,), ``names`` str (n,), ``rows`` int64 (n, 2), ``types`` str (n,),
``limits`` float64 (n, 6) in ``q_min, q_max, v_min, v_max, a_min, a_max`` order (NaN where
the joint has none), ``certified`` bool (n,), ``period`` float64 () (NaN: continuous time),
``sides`` int64 () (-1: unknown), ``schema`` and ``state_order`` str (), and ``metadata``
str (): the JSON document without ``A`` and ``b``, from which :func:`load_npz` restores
everything else exactly.

Examples:
    >>> from viability.limits import RobotLimits
    >>> from viability.sets import robot_polygons, stack
    >>> c = stack(robot_polygons(RobotLimits.symmetric(3.0, [2.0, 3.0], 3.0), sides=2))
    >>> back = ExportedConstraints.from_dict(c.to_dict())
    >>> back.A.shape, back.names, back.joint_rows(1)[0].shape
    ((12, 4), ('joint1', 'joint2'), (6, 2))
"""

from __future__ import annotations

from viability.io.exported import (
    SCHEMA,
    Constraints,
    ExportedConstraints,
    as_arrays,
)
from viability.io.exported import check_names as check_names
from viability.io.serialize import load_json, load_npz, save_json, save_npz
from viability.io.solvers import to_casadi, to_cvxpy, to_qpsolvers

__all__ = [
    "SCHEMA",
    "Constraints",
    "ExportedConstraints",
    "as_arrays",
    "load_json",
    "load_npz",
    "save_json",
    "save_npz",
    "to_casadi",
    "to_cvxpy",
    "to_qpsolvers",
]
