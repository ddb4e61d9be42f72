"""Certification layer: exact discrete-time viability certificates, admissible inputs.

* :func:`certify_polygon` — exact certificate (discrete time with period ``T`` and either
  integration scheme, or continuous time with ``period=None``) for any convex polygon, with
  per-vertex margins and a witness.
* :func:`admissible_interval` — the per-step box ``[u_lo, u_hi]`` for polygons, velocity bands
  and the discrete-time maximal set; :class:`StepBounds` — the same for a whole robot on the
  stacked state, vectorised.
* :func:`inside` — the one predicate of "inside a certified set".
* :func:`braking_acceleration` — the fallback input that stops the joint;
  :func:`safe_input` — the admissible input closest to any wish (the one-step recipe).
* :func:`sampled_polygon` — the largest braking-chain polygon certified for a period ``T``.
* :func:`certify_band`, :func:`sampled_band` — a continuous joint's velocity band.
* :func:`joint_tolerance` — the round-off allowance all of them share (its module
  :mod:`viability.certify.tolerance` has the nesting table and the proof);
  :mod:`viability.certify.scheme` — the integration schemes (``"acceleration"``,
  ``"velocity"``).

The per-requirement intervals (:mod:`viability.certify.intervals`), the discrete-time maximal
set (:mod:`viability.certify.maximal`) and the one-step kernels they share
(:mod:`viability.certify.kernels`) live in their modules. Every function that promises the
guarantee checks its sets against the call's period, scheme and tolerance in one place
(:mod:`viability.certify.trust`), and evaluates a state far outside the limits at a stand-in
(:mod:`viability.certify.far`).

Pure numpy (layer 3: imports only :mod:`viability.limits` and :mod:`viability.sets`).
"""

import typing as _typing

from viability._deprecation import moved_names
from viability.certify.band import BandCertificate, certify_band, sampled_band
from viability.certify.braking import braking_acceleration, safe_input
from viability.certify.certificate import Certificate, certify_polygon
from viability.certify.intervals import admissible_interval, inside
from viability.certify.sampled import sampled_polygon, sampling_cost
from viability.certify.scheme import INTEGRATIONS
from viability.certify.step import StepBounds
from viability.certify.tolerance import REL_TOL, Tolerance, joint_tolerance
from viability.certify.witness import Witness

if _typing.TYPE_CHECKING:
    # ``viability.certify.tolerance`` is the module; for one release calling it still runs the
    # function it used to be (with a DeprecationWarning), and type checkers keep that call's
    # signature (``from viability.certify import tolerance; tolerance(limits, T)``).
    from viability.certify.tolerance import tolerance as tolerance

__all__ = [
    "INTEGRATIONS",
    "REL_TOL",
    "BandCertificate",
    "Certificate",
    "StepBounds",
    "Tolerance",
    "Witness",
    "admissible_interval",
    "braking_acceleration",
    "certify_band",
    "certify_polygon",
    "inside",
    "joint_tolerance",
    "safe_input",
    "sampled_band",
    "sampled_polygon",
    "sampling_cost",
]

#: Names that left the package's API: still importable from here for one release, with a
#: DeprecationWarning naming their module.
__getattr__ = moved_names(__name__, {
    "chain_polygon": "viability.certify.sampled",
    "constraint_intervals": "viability.certify.intervals",
    "contained_in_maximal": "viability.certify.maximal",
    "greedy_peak": "viability.certify.maximal",
    "maximal_interval": "viability.certify.maximal",
    "polygon_interval": "viability.certify.intervals",
    "position_interval": "viability.certify.intervals",
    "sampled_peak": "viability.certify.maximal",
    "upper_position_bound": "viability.certify.kernels",
    "velocity_interval": "viability.certify.intervals",
    "worst_margin": "viability.certify.certificate",
})
