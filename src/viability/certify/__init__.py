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
* :mod:`viability.certify.tolerance` — the round-off allowance all of them share;
  :mod:`viability.certify.scheme` — the integration schemes (``"acceleration"``,
  ``"velocity"``).

Pure numpy (layer 3: imports only :mod:`viability.limits` and :mod:`viability.sets`).
"""

from viability.certify.band import BandCertificate, certify_band, sampled_band
from viability.certify.braking import braking_acceleration, safe_input
from viability.certify.certificate import (
    Certificate,
    Witness,
    certify_polygon,
    contained_in_maximal,
    greedy_peak,
    worst_margin,
)
from viability.certify.intervals import (
    admissible_interval,
    constraint_intervals,
    inside,
    maximal_interval,
    polygon_interval,
    position_interval,
    sampled_peak,
    upper_position_bound,
    velocity_interval,
)
from viability.certify.sampled import chain_polygon, sampled_polygon, sampling_cost
from viability.certify.scheme import INTEGRATIONS
from viability.certify.step import StepBounds
from viability.certify.tolerance import REL_TOL, Tolerance, tolerance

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
    "chain_polygon",
    "constraint_intervals",
    "contained_in_maximal",
    "greedy_peak",
    "inside",
    "maximal_interval",
    "polygon_interval",
    "position_interval",
    "safe_input",
    "sampled_band",
    "sampled_peak",
    "sampled_polygon",
    "sampling_cost",
    "tolerance",
    "upper_position_bound",
    "velocity_interval",
    "worst_margin",
]
