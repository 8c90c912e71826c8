"""A-PFEM with a size field at the cutting edge: the ``size-field`` refiner (beyond the paper).

The paper's insertion (:mod:`.gauss_point`) keeps the initial resolution:
an element is measured against the reference area of its particles, the
element size the cloud was built with. Here the measure is the smaller of
that and the area a size field asks for at the element's centroid,

    h(x) = edge_size + grading * d(x),      A_target(x) = h(x)^2 / 2,

(``edge_size`` in mm, or ``edge_fraction`` times the element's own size
``sqrt(2 A_ref)``, so that a spacing study refines the edge with the cloud),

with ``d`` the distance to the tool's cutting edge (to the edge's circle,
``|x - c| - r``, or to the tool's lowest point without a rounded edge):
elements at the edge are split until they are ``edge_size`` across (the
leg of the right triangle of that area, as ``h = sqrt(2 A_ref)`` in
:mod:`.gauss_point`), and the field grows to the cloud's own size
``grading`` millimetres per millimetre away from the edge. Everything else is the
paper's insertion: the Gauss point of an element larger than ``mu`` times
its measure, its state, the ``min_distance`` safeguard (now a fraction of
the field's size where that is smaller).

An inserted particle inherits the reference area of its parent's particles,
not the field's: material that leaves the edge keeps the resolution it got
there (nothing coarsens it yet) but is not refined further away from it.
"""

from __future__ import annotations

import numpy as np

from ..options import finite_number
from .gauss_point import GaussPointInsertion


class SizeFieldInsertion(GaussPointInsertion):
    """Gauss-point insertion against a size field fine at the cutting edge (``size-field``).

    Options: exactly one of ``edge_size`` (mm, > 0: the element size asked
    for at the edge) and ``edge_fraction`` (in (0, 1]: that size as a
    fraction of the element's own size); ``grading`` (> 0, default 0.5: how
    fast the size grows with the distance from the edge, mm per mm); and the
    options of ``gauss-point`` with their defaults.
    """

    def __init__(
        self, *, edge_size=None, edge_fraction=None, grading=0.5, mu=1.03, min_distance=0.4, max_particles=None,
        at_tool=False, tool_min_distance=0.25,
    ):  # fmt: skip
        super().__init__(
            mu=mu, min_distance=min_distance, max_particles=max_particles, at_tool=at_tool,
            tool_min_distance=tool_min_distance,
        )  # fmt: skip
        if (edge_size is None) == (edge_fraction is None):
            raise ValueError("give exactly one of edge_size (mm) and edge_fraction (of the element size)")
        self.edge_size = None if edge_size is None else finite_number("edge_size", edge_size, gt=0.0)
        self.edge_fraction = None if edge_fraction is None else finite_number("edge_fraction", edge_fraction, gt=0.0)
        if self.edge_fraction is not None and self.edge_fraction > 1.0:
            raise ValueError(f"edge_fraction must be in (0, 1], got {edge_fraction!r}")
        self.grading = finite_number("grading", grading, gt=0.0)

    def edge_distance(self, points, tool):
        """Distance of ``points (n, 2)`` from the cutting edge: to its circle, or to the tool's lowest point."""
        points = np.asarray(points, dtype=float)
        if tool.edge_arc is not None:
            centre, radius = tool.edge_arc[0], tool.edge_arc[1]
            return np.maximum(np.linalg.norm(points - centre, axis=1) - radius, 0.0)
        return np.linalg.norm(points - tool.lowest_point, axis=1)

    def element_reference(self, particles, mesh, elements=slice(None)):
        """The smaller of the particles' reference area and the field's ``h^2 / 2`` at the element's centroid."""
        own = super().element_reference(particles, mesh, elements)
        if mesh.tool is None:  # no edge, no field: the paper's insertion
            return own
        centroids = particles.x[mesh.triangles[elements]].mean(axis=1)
        edge = self.edge_size if self.edge_size is not None else self.edge_fraction * np.sqrt(2.0 * own)
        size = edge + self.grading * self.edge_distance(centroids, mesh.tool)
        return np.minimum(own, 0.5 * size**2)
