r"""Acceleration limits from effort limits and inertias (pinocchio; the ``torque`` extra).

Most URDFs carry ``effort`` and ``<inertial>`` but no acceleration limit (the paper's
Section 4 names this the usual gap; its reference [28], Del Prete, RA-L 2018, derives joint
acceleration bounds from torque limits). With the dynamics
:math:`\tau = M(q)\,\ddot q + b(q, \dot q)`, ``b`` = Coriolis + gravity, we look for a box
:math:`|\ddot q_j| \le a_j` such that **every** acceleration of the box is realisable at every
configuration of the joint box and every velocity within its limits:

.. math::

    \sum_j |M_{ij}(q)|\, a_j + |b_i(q, \dot q)| \le \tau_i
    \quad \forall q \in Q,\ \forall |\dot q| \le V,\ \forall i.

**How the worst case is found.**

* Velocity: exactly bounded per configuration. ``b(q, q̇) = g(q) + q̇ᵀ S_i(q) q̇`` with
  ``S_i`` symmetric (built from ``pinocchio.computeCoriolisMatrix`` at the unit velocities,
  checked against ``pinocchio.rnea``), so :math:`|b_i| \le |g_i(q)| + \sum_{jl} |S_{i,jl}(q)|
  V_j V_l` for *every* ``q̇`` in the velocity box — a rigorous bound, no sampling in ``q̇``.
* Configuration: **sampled, not guaranteed.** ``M(q)`` (``pinocchio.crba``) and the bound on
  ``|b|`` are evaluated at ``samples`` scrambled-Sobol points of the joint box (continuous
  joints over ``[-π, π]``) plus its ``2^n`` corners when ``n <= 10``; the per-entry maxima
  ``M̄`` and ``b̄`` are then multiplied by ``1 + margin`` (default 10 %). A configuration
  between samples is covered only if the envelope there exceeds the sampled one by less than
  the margin: there is no Lipschitz certificate. Two figures say how safe that is:
  :attr:`TorqueBound.convergence` (relative growth of the envelope from the first half of
  the samples to all of them) and :attr:`TorqueBound.check_ratio` (the worst
  :math:`(\sum_j |M_{ij}| a_j + |b_i|) / \tau_i` over ``check`` fresh random configurations,
  ≤ 1 means no violation was found).
* Choice of the box: any ``a`` with ``M̄ a <= r``, ``r_i = τ_i - b̄_i - Σ_{j fixed} M̄_ij a_j``
  (accelerations given by the YAML are kept), satisfies the condition at the samples. Of
  those we take the proportionally fair one, ``argmax Σ_j log a_j`` (a convex problem in
  ``log a``, solved by SLSQP; Pareto-optimal and independent of each joint's units), started
  from, and never worse than, the uniform fraction ``t · r_j / M̄_jj`` with
  ``t = min_i r_i / Σ_j M̄_ij r_j / M̄_jj``.
* Not modelled: motor rotor inertia reflected through the gears (armature), friction and
  actuator dynamics — a URDF has none of them, so distal joints with tiny link inertia get
  very large bounds; cap them with a YAML ``max_acceleration`` (kept as given).

Joints that are not constrained (unselected, skipped, mimic) are locked at pinocchio's
neutral configuration, and the root link is fixed (a floating base is not modelled).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.errors import DescriptionError
from viability.io.pinocchio import _pinocchio, build_model
from viability.io.urdf import URDFModel

__all__ = ["TorqueBound", "torque_accelerations"]


@dataclass(frozen=True, eq=False)
class TorqueBound:
    """Acceleration limits derived from effort limits, with the envelopes used.

    Attributes:
        names: Joint names, in the order given.
        a_max: Symmetric acceleration limit per joint [rad/s²] or [m/s²], shape (n,).
        M_bar: Envelope of ``|M_ij(q)|`` times ``1 + margin``, shape (n, n) [kg m²].
        b_bar: Envelope of ``|b_i(q, q̇)|`` times ``1 + margin``, shape (n,) [N m].
        effort: Effort limits ``τ``, shape (n,) [N m] or [N].
        samples: Configurations evaluated (Sobol points and corners).
        margin: Relative margin applied to the envelopes.
        convergence: Largest relative growth of an envelope entry from half the samples to
            all of them (small: the sampling has settled).
        check_ratio: Worst ``(Σ_j |M_ij| a_j + |b_i|) / τ_i`` over fresh random
            configurations and the velocity bound (≤ 1: no violation found).
        guarantee: One sentence stating what is and is not guaranteed.
    """

    names: tuple[str, ...]
    a_max: NDArray[np.float64]
    M_bar: NDArray[np.float64]
    b_bar: NDArray[np.float64]
    effort: NDArray[np.float64]
    samples: int
    margin: float
    convergence: float
    check_ratio: float
    guarantee: str = field(default="")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {"names": list(self.names), "a_max": self.a_max.tolist(),
                "effort": self.effort.tolist(), "b_bar": self.b_bar.tolist(),
                "M_bar_diag": np.diag(self.M_bar).tolist(), "samples": self.samples,
                "margin": self.margin, "convergence": self.convergence,
                "check_ratio": self.check_ratio, "guarantee": self.guarantee}


class _Dynamics:
    """The reduced model of the constrained joints and its per-configuration bounds."""

    def __init__(self, model: URDFModel, names: Sequence[str]) -> None:
        self.pin = _pinocchio(f"{model.source}: accelerations from torque limits")
        full = build_model(model)
        known = [str(n) for n in list(full.names)[1:]]
        missing = [n for n in names if n not in known]
        if missing:
            raise DescriptionError(f"{model.source}: pinocchio has no joint "
                                   f"{', '.join(map(repr, missing))}; its joints are "
                                   f"{', '.join(known)}")
        lock = [full.getJointId(n) for n in known if n not in names]
        self.model = (self.pin.buildReducedModel(full, lock, self.pin.neutral(full)) if lock
                      else full)
        self.data = self.model.createData()
        joints = [self.model.joints[self.model.getJointId(n)] for n in names]
        self.idx_v = np.array([j.idx_v for j in joints])
        self.idx_q = np.array([j.idx_q for j in joints])
        self.nq2 = np.array([j.nq == 2 for j in joints])

    def q_of(self, theta: NDArray[np.float64]) -> NDArray[np.float64]:
        """Pinocchio's q for joint angles ``theta`` (n,): cos/sin for continuous joints."""
        q = np.zeros(self.model.nq)
        q[self.idx_q] = np.where(self.nq2, np.cos(theta), theta)
        q[self.idx_q[self.nq2] + 1] = np.sin(theta[self.nq2])
        return q

    def bounds(self, theta: NDArray[np.float64],
               vmax: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``|M(q)|`` (n, n) and the bound on ``|b_i|`` over the velocity box (n,)."""
        pin, m, d = self.pin, self.model, self.data
        q, iv = self.q_of(theta), self.idx_v
        M = np.array(pin.crba(m, d, q))
        M = np.triu(M) + np.triu(M, 1).T
        g = np.array(pin.computeGeneralizedGravity(m, d, q))
        V = np.zeros(m.nv)
        V[iv] = vmax
        eye = np.eye(m.nv)
        Q = np.stack([np.array(pin.computeCoriolisMatrix(m, d, q, eye[k])) for k in range(m.nv)])
        S = 0.5 * (Q + Q.transpose(0, 2, 1))  # S[l, i, j]: coefficient of v_l v_j in b_i
        vel = np.einsum("lij,l,j->i", np.abs(S), V, V)
        return np.abs(M[np.ix_(iv, iv)]), (np.abs(g) + vel)[iv]


def _configurations(box: NDArray[np.float64], samples: int, seed: int) -> NDArray[np.float64]:
    from scipy.stats import qmc

    n = box.shape[0]
    pts: NDArray[np.float64] = np.asarray(qmc.Sobol(d=n, scramble=True, seed=seed)
                                          .random(samples), dtype=float)
    if n <= 10:
        corners = (np.arange(2 ** n)[:, None] >> np.arange(n)) & 1
        pts = np.vstack([pts, corners.astype(float)])
    return box[:, 0] + pts * (box[:, 1] - box[:, 0])


def _choose(M_bar: NDArray[np.float64], b_bar: NDArray[np.float64], tau: NDArray[np.float64],
            fixed: NDArray[np.float64], names: Sequence[str]) -> NDArray[np.float64]:
    free = np.isnan(fixed)
    r = tau - b_bar - M_bar[:, ~free] @ fixed[~free]
    bad = [f"{names[int(i)]!r} (effort {tau[i]:g}, needed {tau[i] - r[i]:.4g})" for i in
           np.flatnonzero(r <= 0)]
    if bad:
        raise DescriptionError(f"effort limits cannot hold gravity and velocity terms over the "
                               f"joint box at full speed for {', '.join(bad)}: no acceleration "
                               f"is realisable everywhere; lower the velocity or position "
                               f"limits, or give these accelerations in a joint_limits.yaml")
    # Only the free joints are divided: a fixed joint's diagonal may be 0 (no warning for it).
    solo = np.divide(r, np.diag(M_bar), out=np.zeros_like(r), where=free)
    t = float(np.min(r / (M_bar @ solo))) if np.any(free) else 1.0
    uniform = np.where(free, t * solo, 0.0)
    a = _fair(M_bar[:, free], r, uniform[free]) if np.any(free) else uniform[free]
    out: NDArray[np.float64] = fixed.copy()
    out[free] = a
    return out


def _fair(M: NDArray[np.float64], r: NDArray[np.float64],
          start: NDArray[np.float64]) -> NDArray[np.float64]:
    """``argmax Σ log a_j`` subject to ``M a <= r``, from the feasible ``start``.

    The log objective is convex in ``x = log a`` and so is ``M exp(x) <= r``; the result is
    scaled back onto the feasible side if the solver overshoots by rounding, and ``start``
    is kept if it does not improve on it.
    """
    from scipy.optimize import minimize

    res = minimize(lambda x: -float(np.sum(x)), np.log(start), jac=lambda x: -np.ones_like(x),
                   method="SLSQP", options={"ftol": 1e-12, "maxiter": 500},
                   constraints=[{"type": "ineq", "fun": lambda x: r - M @ np.exp(x),
                                 "jac": lambda x: -M * np.exp(x)[None, :]}])
    a = np.exp(np.asarray(res.x, dtype=float))
    a *= min(1.0, float(np.min(r / (M @ a))))
    better = bool(np.sum(np.log(a)) > np.sum(np.log(start)))
    return a if better else start


def torque_accelerations(model: URDFModel, names: Sequence[str],
                         positions: Sequence[tuple[float | None, float | None]],
                         velocities: Sequence[float], efforts: Sequence[float | None],
                         fixed: Mapping[str, float] | None = None, samples: int = 16384,
                         margin: float = 0.1, seed: int = 0, check: int = 512) -> TorqueBound:
    """Acceleration limits such that every acceleration of the box is realisable.

    See the module docstring for the method and what is guaranteed.

    Args:
        model: The parsed URDF or xacro (its text is given to pinocchio).
        names: Constrained joints, shape (n,).
        positions: ``(q_min, q_max)`` per joint [rad] or [m]; ``(None, None)`` for an
            unbounded joint (sampled over ``[-π, π]``).
        velocities: Symmetric velocity bound ``V_j`` per joint [rad/s].
        efforts: Effort limit ``τ_j`` per joint [N m] or [N].
        fixed: Joint name -> acceleration bound already given (kept, and accounted for).
        samples: Sobol configurations (a power of 2 is best), ≥ 2.
        margin: Relative margin on the envelopes, ≥ 0.
        seed: Seed of the scrambled Sobol sequence and of the check sample.
        check: Fresh random configurations for :attr:`TorqueBound.check_ratio`.

    Returns:
        The limits and the envelopes they come from.

    Raises:
        DescriptionError: pinocchio missing, a joint without an effort limit (all listed),
            a joint pinocchio does not know, or efforts too small for any acceleration.
    """
    _check_inputs(model, names, efforts, samples, margin)
    dyn = _Dynamics(model, names)
    box = np.array([(-np.pi, np.pi) if lo is None or hi is None else (lo, hi)
                    for lo, hi in positions], dtype=float)
    vmax = np.asarray(velocities, dtype=float)
    tau = np.array(efforts, dtype=float)
    pts = _configurations(box, samples, seed)
    M_env, b_env, growth = _envelopes(dyn, pts, vmax, samples)
    M_bar, b_bar = (1 + margin) * M_env, (1 + margin) * b_env
    fix = np.array([(fixed or {}).get(n, np.nan) for n in names], dtype=float)
    _check_massless(model, names, M_bar, fix)
    a = _choose(M_bar, b_bar, tau, fix, names)
    ratio = _check_ratio(dyn, box, vmax, a, tau, check, seed)
    text = (f"sampled, not guaranteed: every acceleration of the box is realisable at the "
            f"{len(pts)} sampled configurations with {margin:.0%} torque to spare and at "
            f"every velocity of the box (exact bound); between samples only while the "
            f"envelope grows by less than {margin:.0%}")
    for arr in (a, M_bar, b_bar, tau):
        arr.setflags(write=False)
    return TorqueBound(names=tuple(names), a_max=a, M_bar=M_bar, b_bar=b_bar, effort=tau,
                       samples=len(pts), margin=float(margin), convergence=growth,
                       check_ratio=ratio, guarantee=text)


def _check_inputs(model: URDFModel, names: Sequence[str], efforts: Sequence[float | None],
                  samples: int, margin: float) -> None:
    """Raise for a joint without an effort limit (all listed), or bad samples / margin."""
    no_effort = [n for n, e in zip(names, efforts, strict=True) if e is None]
    if no_effort:
        raise DescriptionError(f"{model.source}: accelerations from torque limits need an "
                               f"effort limit on every constrained joint; none for "
                               f"{', '.join(map(repr, no_effort))} (give max_effort in a "
                               f"joint_limits.yaml, or exclude them)")
    if samples < 2 or margin < 0:
        raise DescriptionError(f"samples must be >= 2 and margin >= 0, got {samples!r} and "
                               f"{margin!r}")


def _envelopes(dyn: _Dynamics, pts: NDArray[np.float64], vmax: NDArray[np.float64],
               samples: int) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """The envelopes ``M_env``, ``b_env`` over ``pts``, and their growth over the second half."""
    evals = [dyn.bounds(p, vmax) for p in pts]
    Ms, bs = np.stack([e[0] for e in evals]), np.stack([e[1] for e in evals])
    half = max(1, samples // 2)
    M_env, b_env = Ms.max(axis=0), bs.max(axis=0)
    growth = max(float(np.max((M_env - Ms[:half].max(axis=0)) / np.maximum(M_env, 1e-300))),
                 float(np.max((b_env - bs[:half].max(axis=0)) / np.maximum(b_env, 1e-300))))
    return M_env, b_env, growth


def _check_massless(model: URDFModel, names: Sequence[str], M_bar: NDArray[np.float64],
                    fix: NDArray[np.float64]) -> None:
    """Raise for joints that move no inertia and have no acceleration bound already."""
    massless = [n for n, m, f in zip(names, np.diag(M_bar), fix, strict=True)
                if not m > 0 and np.isnan(f)]
    if massless:
        raise DescriptionError(f"{model.source}: {', '.join(map(repr, massless))} move no "
                               f"inertia (no <inertial> on the links they carry), so torque "
                               f"limits bound no acceleration; give max_acceleration in a "
                               f"joint_limits.yaml or a default instead")


def _check_ratio(dyn: _Dynamics, box: NDArray[np.float64], vmax: NDArray[np.float64],
                 a: NDArray[np.float64], tau: NDArray[np.float64], check: int,
                 seed: int) -> float:
    """The worst torque ratio at ``check`` fresh random configurations (NaN for none)."""
    rng = np.random.default_rng(seed)
    fresh = box[:, 0] + rng.random((check, len(a))) * (box[:, 1] - box[:, 0])
    return max(float(np.max((Mq @ a + bq) / tau)) for Mq, bq in
               (dyn.bounds(p, vmax) for p in fresh)) if check > 0 else float("nan")
