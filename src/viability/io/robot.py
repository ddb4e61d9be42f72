"""Certified viable constraints for every joint of a robot description, in one call.

:func:`robot_constraints` reads a URDF (positions, velocities) and optionally a MoveIt
``joint_limits.yaml`` (accelerations, overrides), builds each joint's viable set, certifies
it, and stacks the rows into one ``A x <= b`` on ``x = (q_1…q_n, q̇_1…q̇_n)``, shape (2 n,),
joints in URDF document order.

* **Revolute and prismatic joints** get :func:`~viability.certify.sampled_polygon` for the
  sampling period ``T`` (the paper's 8 ms by default), certified by
  :func:`~viability.certify.certify_polygon` for that ``T``; with ``period=None`` they get
  :func:`~viability.sets.optimal_polygon`, certified in continuous time (Nagumo).
* **Continuous joints** have no position limit, so no state is ever forced to brake: their
  maximal viable set is the velocity band ``{(q, q̇): q̇_min <= q̇ <= q̇_max}``, unbounded in
  ``q`` (``q̈ = 0`` keeps any state of it, in discrete and continuous time). It is
  represented exactly, as a :class:`~viability.sets.VelocityBand` with the two rows
  ``[0, ±1] (q, q̇)``, so its stacked rows act on ``q̇`` only, and certified by
  :func:`~viability.certify.certify_band`. No position limit is invented.

The per-joint rows are stacked by :func:`~viability.sets.stack` (zeros dropped from the
sparse ``A``).

Where a limit comes from: the URDF's ``<limit>`` gives positions and velocity; the YAML's
values replace them (see :mod:`viability.io.moveit`); accelerations come from the YAML or
from ``default_acceleration`` (``±default`` for every joint the YAML leaves without one). A
joint with no acceleration limit from either is an error naming it.

Examples:
    >>> from viability.io import example_path, robot_constraints
    >>> rc = robot_constraints(example_path("ur10"), example_path("ur10", "limits"), sides=4)
    >>> rc.n, rc.A.shape, rc.certified
    (6, (60, 12), True)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_int, check_stacked
from viability.certify import BandCertificate, Certificate, certify_band, sampled_band
from viability.certify.certificate import certify_unchecked
from viability.certify.sampled import sampled_unchecked
from viability.certify.scheme import check_integration
from viability.certify.tolerance import REL_TOL, check_period
from viability.errors import SetError
from viability.io.describe import (
    Defaults,
    JointSpec,
    RobotDescription,
    describe_robot,
)
from viability.io.export import SCHEMA, check_names
from viability.io.moveit import LimitOverride
from viability.io.urdf import URDFModel
from viability.limits import RobotLimits
from viability.sets import (
    MAX_SIDES,
    MaximalSet,
    VelocityBand,
    ViablePolygon,
    optimal_polygon,
    stack,
)
from viability.sets.polygon import quarter_area_ratio

__all__ = [
    "SCHEMA",
    "JointConstraints",
    "RobotConstraints",
    "build_constraints",
    "robot_constraints",
]


@dataclass(frozen=True, eq=False)
class JointConstraints:
    """One joint's viable set, its rows on ``(q, q̇)`` and its certificate.

    Attributes:
        spec: The joint's limits.
        viable_set: A :class:`~viability.sets.ViablePolygon` (bounded joint) or a
            :class:`~viability.sets.VelocityBand` (continuous joint).
        certificate: :class:`~viability.certify.Certificate` or
            :class:`~viability.certify.BandCertificate`.
    """

    spec: JointSpec
    viable_set: ViablePolygon | VelocityBand
    certificate: Certificate | BandCertificate

    def __post_init__(self) -> None:
        s, c = self.viable_set, self.certificate
        period, scheme = getattr(s, "period", None), getattr(s, "integration", None)
        if (period is not None and scheme is not None and isinstance(c, Certificate)
                and (c.period != period or c.integration != scheme)):
            got = ("continuous time" if c.period is None
                   else f"period {c.period:g} s, {c.integration} integration")
            raise SetError(f"joint {self.spec.name!r}: its polygon was certified for period "
                           f"{period:g} s, {scheme} integration, but the certificate given "
                           f"with it is for {got}")

    @property
    def name(self) -> str:
        """Joint name."""
        return self.spec.name

    @property
    def A(self) -> NDArray[np.float64]:
        """Rows on the joint's own ``(q, q̇)``, shape (m_i, 2)."""
        return self.viable_set.A

    @property
    def b(self) -> NDArray[np.float64]:
        """Offsets, shape (m_i,)."""
        return self.viable_set.b

    @property
    def certified(self) -> bool:
        """Whether the certificate accepts the set."""
        return bool(self.certificate.viable)

    @property
    def area_ratio(self) -> float:
        """Area of the set over the maximal set's (Eq. 7); 1.0 for a band (it is maximal)."""
        if isinstance(self.viable_set, VelocityBand):
            return 1.0
        return self.viable_set.area / MaximalSet(self.spec.limits()).area

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready entry: name, type, limits, A, b, certificate, area figures, sources."""
        s = self.viable_set
        poly = s if isinstance(s, ViablePolygon) else None
        return {"name": self.name, "type": self.spec.type, "limits": self.spec.to_dict(),
                "A": self.A.tolist(), "b": self.b.tolist(),
                "set": "velocity_band" if poly is None else "polygon",
                "vertices": None if poly is None else poly.vertices.tolist(),
                "area": None if poly is None else poly.area, "area_ratio": self.area_ratio,
                "quarter_area_ratio": None if poly is None else quarter_area_ratio(poly),
                "certified": self.certified, "certificate": self.certificate.to_dict(),
                "sources": dict(self.spec.sources), "notes": list(self.spec.notes),
                "ignored": list(self.spec.ignored)}


@dataclass(frozen=True, eq=False)
class RobotConstraints:
    """Certified per-joint sets stacked into ``A x <= b`` on ``x = (q_1…q_n, q̇_1…q̇_n)``.

    Same interface as :class:`~viability.sets.StackedConstraints` (``A``, ``b``, ``rows``,
    ``names``, ``n``, ``dense``, ``margin``, ``contains``, ``to_dict``), plus the
    certificates.

    Attributes:
        A: Sparse CSR matrix, shape (m, 2 n); joint ``i``'s rows act on columns ``i`` and
            ``n + i`` only (column ``n + i`` only, for a continuous joint).
        b: Offsets, shape (m,).
        rows: ``rows[i]`` is the slice of rows of joint ``i``.
        joints: Per-joint sets and certificates, in stacked order.
        sides: Edges per bound ``h`` of the polygons.
        period: Sampling period [s] certified, or None (continuous time).
        description: The merged limits the sets were built from.
    """

    A: sp.csr_matrix
    b: NDArray[np.float64]
    rows: tuple[slice, ...]
    joints: tuple[JointConstraints, ...]
    sides: int
    period: float | None
    description: RobotDescription

    def __post_init__(self) -> None:
        for j in self.joints:
            c = j.certificate
            if c.period != self.period:
                got = "continuous time" if c.period is None else f"period {c.period:g} s"
                want = "continuous time" if self.period is None else f"period {self.period:g} s"
                raise SetError(f"joint {j.name!r} is certified for {got}, but the constraints "
                               f"are for {want}")

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

    @property
    def names(self) -> tuple[str, ...]:
        """Joint names, in stacked order."""
        return tuple(j.name for j in self.joints)

    @property
    def polygons(self) -> tuple[ViablePolygon | VelocityBand, ...]:
        """The per-joint sets, in stacked order."""
        return tuple(j.viable_set for j in self.joints)

    @property
    def certified(self) -> bool:
        """Whether every joint's set is certified."""
        return all(j.certified for j in self.joints)

    @property
    def limits(self) -> RobotLimits:
        """The joints' limits, in stacked order (e.g. for :class:`~viability.certify.StepBounds`).

        A continuous joint has no position limit; its entries here are the placeholders
        ``±1``, which nothing reads for a velocity band.
        """
        specs = [j.spec for j in self.joints]
        return RobotLimits(
            q_min=np.array([-1.0 if s.q_min is None else s.q_min for s in specs]),
            q_max=np.array([1.0 if s.q_max is None else s.q_max for s in specs]),
            v_min=np.array([s.v_min for s in specs]), v_max=np.array([s.v_max for s in specs]),
            a_min=np.array([s.a_min for s in specs]), a_max=np.array([s.a_max for s in specs]),
            names=tuple(s.name for s in specs))

    @property
    def integration(self) -> str | None:
        """The integration scheme the polygons are certified for, or None.

        None in continuous time and when every joint is a velocity band (a band holds for
        either scheme); polygons built in one call share one scheme.
        """
        if self.period is None:
            return None
        schemes = {j.certificate.integration for j in self.joints
                   if isinstance(j.certificate, Certificate)}
        return schemes.pop() if len(schemes) == 1 else None

    def dense(self) -> NDArray[np.float64]:
        """``A`` as a dense array, shape (m, 2 n)."""
        return np.asarray(self.A.toarray())

    def margin(self, x: ArrayLike) -> NDArray[np.float64]:
        """``max(A x - b)`` per stacked state; ``x`` shape (..., 2 n), finite, result (...,).

        Raises:
            SetError: ``x`` is not finite numbers of shape (..., 2 n) (the message names it).
        """
        x = check_stacked(x, self.n)
        vals = (self.A @ x.reshape(-1, 2 * self.n).T).T - self.b
        if vals.shape[-1] == 0:  # no row: every state satisfies them
            return np.full(x.shape[:-1], -np.inf)
        return np.asarray(np.max(vals, axis=-1), dtype=float).reshape(x.shape[:-1])

    def contains(self, x: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
        """Whether each stacked state (shape (..., 2 n)) satisfies every row."""
        return self.margin(x) <= tol

    def select(self, names: Sequence[str]) -> RobotConstraints:
        """The constraints of the joints ``names`` only, stacked in that order.

        Args:
            names: Joint names (exact), each once.

        Returns:
            New constraints on ``x = (q_names, q̇_names)``, shape (2 len(names),).

        Raises:
            DescriptionError: A name is not constrained here, or repeats (the message lists
                both sides).
        """
        idx = check_names(names, self.names, "select")
        joints = tuple(self.joints[i] for i in idx)
        d = self.description
        desc = replace(d, joints=tuple(d.joints[i] for i in idx),
                       skipped={**d.skipped, **{n: "not selected (select())" for n in self.names
                                                if n not in names}})
        return _stacked(joints, self.sides, self.period, desc)

    def reorder(self, names: Sequence[str]) -> RobotConstraints:
        """The same constraints with the joints stacked in the order ``names``.

        Raises:
            DescriptionError: ``names`` is not a permutation of :attr:`names`.
        """
        check_names(names, self.names, "reorder", complete=True)
        return self.select(names)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the schema of :mod:`viability.io.export`)."""
        d = self.description
        return {"schema": SCHEMA, "robot": d.name, "urdf": d.urdf, "limits_file": d.limits_file,
                "state_order": "q_1..q_n, qd_1..qd_n", "n": self.n, "names": list(self.names),
                "sides": self.sides, "period": self.period, "certified": self.certified,
                "A": self.dense().tolist(), "b": self.b.tolist(),
                "rows": [[r.start, r.stop] for r in self.rows],
                "joints": [j.to_dict() for j in self.joints], "skipped": dict(d.skipped),
                "ignored": {j.name: list(j.spec.ignored) for j in self.joints
                            if j.spec.ignored},
                **({} if d.torque is None else {"torque": d.torque.to_dict()})}


# ---------------------------------------------------------------------------------------------
# Sets, certificates and stacking.


def _joint_constraints(spec: JointSpec, sides: int, period: float | None,
                       integration: str = "acceleration") -> JointConstraints:
    """One joint's set and certificate; takes the values :func:`build_constraints` validated."""
    if not spec.bounded:  # the band's verdict holds for both schemes (same velocity update)
        if period is None:
            band = VelocityBand(spec.v_min, spec.v_max)
            return JointConstraints(spec, band, certify_band(band, spec.a_min, spec.a_max, None))
        band = sampled_band(spec.v_min, spec.v_max, spec.a_min, spec.a_max, period)
        return JointConstraints(spec, band, certify_band(band, spec.a_min, spec.a_max, period,
                                                         v_limits=(spec.v_min, spec.v_max)))
    lim = spec.limits()
    poly = (optimal_polygon(lim, sides) if period is None
            else sampled_unchecked(lim, sides, period, integration, REL_TOL))
    return JointConstraints(spec, poly, certify_unchecked(poly, lim, period, REL_TOL,
                                                          integration))


def build_constraints(description: RobotDescription, sides: int = 4,
                      period: float | None = 0.008, *,
                      integration: str = "acceleration") -> RobotConstraints:
    """Build, certify and stack every joint's viable set.

    Args:
        description: Merged limits (:func:`describe_robot`).
        sides: Edges per bound ``h`` (2 ≤ h ≤ ``MAX_SIDES``) of each polygon.
        period: Sampling period ``T`` [s] the sets are certified for; None for continuous
            time.
        integration: How the controller integrates (:mod:`viability.certify.scheme`):
            ``"acceleration"`` (constant acceleration over a period: MPC, acceleration-level
            QP-IK) or ``"velocity"`` (semi-implicit Euler ``q⁺ = q + T v⁺``: pink, mink).

    Returns:
        The stacked constraints; ``.certified`` tells whether every joint passed.
    """
    h = check_int("sides", sides, 2, MAX_SIDES)
    T = None if period is None else check_period(period)
    scheme = check_integration(integration)
    joints = tuple(_joint_constraints(s, h, T, scheme) for s in description.joints)
    return _stacked(joints, h, T, description)


def _stacked(joints: tuple[JointConstraints, ...], sides: int, period: float | None,
             description: RobotDescription) -> RobotConstraints:
    if not joints:  # every movable joint skipped: no row, the reasons are in the description
        b = np.zeros(0)
        b.setflags(write=False)
        return RobotConstraints(A=sp.csr_matrix((0, 0)), b=b, rows=(), joints=(), sides=sides,
                                period=period, description=description)
    st = stack([j.viable_set for j in joints], [j.name for j in joints])
    A = st.A  # a fresh matrix of our own: drop the zeros the per-joint rows hold
    A.eliminate_zeros()
    return RobotConstraints(A=A, b=st.b, rows=st.rows, joints=joints, sides=sides,
                            period=period, description=description)


def robot_constraints(urdf_path: str | Path | URDFModel,
                      limits_yaml: str | Path | Mapping[str, LimitOverride] | None = None,
                      sides: int = 4, period: float | None = 0.008,
                      default_acceleration: Defaults = None, *, integration: str = "acceleration",
                      **options: Any) -> RobotConstraints:
    """Certified viable constraints for every joint of a robot description, in one call.

    Args:
        urdf_path: URDF, xacro or MJCF file (or a parsed :class:`~viability.io.URDFModel`).
        limits_yaml: MoveIt ``joint_limits.yaml`` (or parsed overrides), or None.
        sides: Edges per bound ``h`` of each joint's polygon.
        period: Sampling period ``T`` [s] to certify for (default 8 ms, the paper's); None
            for continuous time.
        default_acceleration: ``±`` this [rad/s²] for joints without an acceleration limit
            (a number, or per-joint patterns: :func:`~viability.io.describe.parse_defaults`).
        integration: ``"acceleration"`` or ``"velocity"`` (see :func:`build_constraints`).
        **options: Keyword arguments of :func:`describe_robot` (``default_velocity``,
            ``joints``, ``exclude``, ``strict``, ``accel_from_torque``, ``xacro_args``,
            ``packages``, ``torque_options``, ``position_limits``).

    Returns:
        :class:`RobotConstraints`: ``A`` (sparse, (m, 2 n)), ``b`` (m,), per-joint sets and
        certificates.

    Raises:
        DescriptionError: See :func:`describe_robot`.
    """
    return build_constraints(describe_robot(urdf_path, limits_yaml, default_acceleration,
                                            **options), sides, period, integration=integration)
