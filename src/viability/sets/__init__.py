"""Viable sets in the phase plane ``(q, q̇)``: maximal (Eq. 7), linear (Eq. 8), optimal polygon.

Also the velocity band of a continuous joint (:class:`VelocityBand`) and the robot-level
stacking of per-joint sets (:func:`stack`).

Pure numpy/scipy: no QP solver, no plotting.
"""

from viability._deprecation import moved_names
from viability.sets.band import VelocityBand
from viability.sets.chain import BrakingChain, optimal_chain
from viability.sets.geometry import ConvexPolygon
from viability.sets.linear import linear_set
from viability.sets.maximal import MaximalSet
from viability.sets.polygon import MAX_SIDES, ViablePolygon, optimal_polygon, quarter_area_ratio
from viability.sets.robot import HalfPlaneSet, StackedConstraints, robot_polygons, stack

__all__ = [
    "MAX_SIDES",
    "BrakingChain",
    "ConvexPolygon",
    "HalfPlaneSet",
    "MaximalSet",
    "StackedConstraints",
    "VelocityBand",
    "ViablePolygon",
    "linear_set",
    "optimal_chain",
    "optimal_polygon",
    "quarter_area_ratio",
    "robot_polygons",
    "stack",
]

#: Helpers that left the package's API: still importable from here for one release, with a
#: DeprecationWarning naming their module.
__getattr__ = moved_names(__name__, {
    "box_halfplanes": "viability.sets.linear",
    "halfplane_margin": "viability.sets.robot",
    "optimal_chains": "viability.sets.chain",
    "polygon_arrays": "viability.sets.polygon",
    "shoelace_area": "viability.sets.geometry",
    "unit_shape": "viability.sets.chain",
})
