"""Jerk-limited joints: the third-order stack (state ``(q, q̇, q̈)``, input the jerk).

One concept per module, ground first (each imports only the ones above it):

* :mod:`~viability.jerk.profile` — exact braking profiles: the minimal peak and dip
  :func:`peak_gain`, :func:`dip_gain` (Theorem 1), the time-optimal stop :func:`rest_profile`;
* :mod:`~viability.jerk.maximal` — the maximal viable set :class:`JerkMaximalSet`;
* :mod:`~viability.jerk.polytope` — :class:`JerkPolytope` ``A x ≤ b``, :func:`stack_polytopes`;
* :mod:`~viability.jerk.tolerance` — the round-off allowance :func:`jerk_tolerance` (the
  second-order discipline of :mod:`viability.certify.tolerance`, one order up);
* :mod:`~viability.jerk.intervals` — the exact admissible jerk interval :func:`jerk_interval`
  and the membership test :func:`inside_polytope`;
* :mod:`~viability.jerk.certificate` — the exact vertex certificate :func:`certify_polytope`;
* :mod:`~viability.jerk.construction` — certified polytopes :func:`sampled_polytope`,
  :func:`polytope_for_facets`;
* :mod:`~viability.jerk.step` — the runtime of a robot, :class:`JerkStepBounds`, and the
  braking law :func:`braking_jerk`.

The limits are :class:`~viability.limits.JerkLimits` (re-exported here); the jerk-input MPC is
:class:`viability.mpc.JerkMPC`. Layer 4: imports :mod:`viability.limits`,
:mod:`viability.sets` and :mod:`viability.certify` only. Pure numpy/scipy.

Examples:
    >>> import numpy as np
    >>> from viability.jerk import (JerkLimits, JerkStepBounds, certify_polytope,
    ...                             jerk_interval, peak_gain, sampled_polytope)
    >>> lim = JerkLimits.symmetric(q=1.0, v=1.0, a=5.0, j=500.0)
    >>> round(float(peak_gain(lim, 0.8, 0.0)), 5)  # smallest rise of q from (q̇, q̈) = (0.8, 0)
    0.06798
    >>> P = sampled_polytope(lim, sides=2, rings=1, period=0.01)  # certified for T = 10 ms
    >>> certify_polytope(P).viable, P.A.shape[1]
    (True, 3)
    >>> lo, hi = jerk_interval(P, [0.5, 0.2, 0.0])  # the exact admissible jerks of a state
    >>> bool(lo <= hi)
    True
    >>> bounds = JerkStepBounds([P, P], period=0.01)  # two joints, vectorised
    >>> x = np.array([[0.5, 0.2, 0.0], [0.0, 0.0, 0.0]])
    >>> bounds.inside(x).tolist(), bool(np.all(bounds.braking(x) <= lim.j_max))
    ([True, True], True)
"""

from viability.jerk.certificate import JerkCertificate, JerkWitness, certify_polytope
from viability.jerk.construction import (
    FAMILY,
    MIN_FACETS,
    polytope_for_facets,
    sampled_polytope,
)
from viability.jerk.intervals import inside_polytope, jerk_interval
from viability.jerk.maximal import JerkMaximalSet
from viability.jerk.polytope import JerkPolytope, stack_polytopes
from viability.jerk.profile import (
    dip_gain,
    peak_gain,
    profile_segments,
    rest_profile,
    va_boundary,
)
from viability.jerk.step import JerkStepBounds, braking_jerk
from viability.jerk.tolerance import JerkTolerance, jerk_tolerance
from viability.limits import JerkLimits

__all__ = [
    "FAMILY",
    "MIN_FACETS",
    "JerkCertificate",
    "JerkLimits",
    "JerkMaximalSet",
    "JerkPolytope",
    "JerkStepBounds",
    "JerkTolerance",
    "JerkWitness",
    "braking_jerk",
    "certify_polytope",
    "dip_gain",
    "inside_polytope",
    "jerk_interval",
    "jerk_tolerance",
    "peak_gain",
    "polytope_for_facets",
    "profile_segments",
    "rest_profile",
    "sampled_polytope",
    "stack_polytopes",
    "va_boundary",
]
