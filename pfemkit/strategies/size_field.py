"""A-PFEM with a size field at the cutting edge: the ``size-field`` refiner (beyond the paper).

The paper's insertion (:mod:`.gauss_point`) keeps the initial resolution:
an element is measured against the reference area of its particles, the
element size the cloud was built with. Here the measure is the smaller of
that and the area a size field asks for at the element's centroid,

    h(x) = edge_size + grading * d(x),      A_target(x) = h(x)^2 / 2,

(``edge_size`` in mm, or ``edge_fraction`` times the element's own size
``sqrt(2 A_ref)``, so that a spacing study refines the edge with the cloud),

with ``d`` the distance to the tool's cutting edge (to the edge's circle,
``|x - c| - r``, or to the tool's lowest point without a rounded edge), or
with ``rake_length > 0`` the smaller of that and the distance to the rake
face from the edge up to ``rake_length`` mm along it (the secondary shear
zone, where the chip slides along the tool):
elements at the edge are split until they are ``edge_size`` across (the
leg of the right triangle of that area, as ``h = sqrt(2 A_ref)`` in
:mod:`.gauss_point`), and the field grows to the cloud's own size
``grading`` millimetres per millimetre away from the edge. Everything else is the
paper's insertion: the Gauss point of an element larger than ``mu`` times
its measure, its state, the ``min_distance`` safeguard (now a fraction of
the field's size where that is smaller).

An inserted particle inherits the reference area of its parent's particles,
not the field's, so material that leaves the edge is not refined further
away from it; and it is removed again (:meth:`SizeFieldInsertion.coarsen`,
at the start of the next step) where it is no longer needed: an inserted
particle inside the body whose mean distance to its mesh neighbours is
below ``coarsen_below`` times the local size (the field's, or the cloud's
where that is smaller) goes, never two neighbours in one step, never a
particle of the initial cloud, and on the boundary only where the outline
is straight (the triangle it spans with its two outline neighbours below
``FLAT`` of the size squared). The remesh then covers its place with the
elements round it, so the area stays what it was (to that triangle); the
state stays at the particles that remain (the removed particle's is not
spread over them, which would smear it). The hysteresis between insertion
(an element larger than ``mu`` times its measure) and removal (neighbours
closer than ``coarsen_below`` of the size, default 0.5) keeps a particle
from being inserted and removed in turn.

*A cloud that keeps its size* (options ``bulk = false`` and
``coarsen_beyond = true``, docs/convergence.md). By default the paper's
insertion also acts where the field asks for nothing finer than the cloud
(the bulk), and a particle inserted at an element's centroid keeps about
0.8 of the size as its mean neighbour distance, so once it has left the
edge it is never removed: the cloud grows with the cut, and the cutting
force with it. With ``bulk = false`` an element is measured only where the
field is finer than the cloud, and with ``coarsen_beyond = true`` every
inserted particle farther from the edge than the field's reach (where it
asks for the cloud's own size) plus one size is removed, whatever its
spacing, under the same rules of neighbours and outline; nothing is inserted
there, so nothing is inserted and removed in turn. The loop lets no removal
open the body (:func:`pfemkit.loop.refine_step.coarsen`).
"""

from __future__ import annotations

import numpy as np

from ..errors import PfemkitError
from ..mesh.topology import edge_keys
from ..options import boolean, finite_number
from .gauss_point import GaussPointInsertion

FLAT = 1e-3  # a boundary particle may go where the outline bends by less than this share of size^2 of area


class SizeFieldInsertion(GaussPointInsertion):
    """Gauss-point insertion against a size field fine at the cutting edge (``size-field``).

    Options: exactly one of ``edge_size`` (mm, > 0: the element size asked
    for at the edge) and ``edge_fraction`` (in (0, 1]: that size as a
    fraction of the element's own size); ``grading`` (> 0, default 0.5: how
    fast the size grows with the distance from the edge, mm per mm); and the
    options of ``gauss-point`` with their defaults; ``coarsen_below`` (in
    [0, 1), default 0.5; 0 never removes a particle); ``bulk`` (default
    true: the paper's insertion also where the field asks for nothing finer
    than the cloud; false: nothing is inserted there, ``at_tool`` points
    included); ``coarsen_beyond`` (default false: also remove every inserted
    particle beyond the field's reach); ``rake_length`` (mm, >= 0, default 0:
    the field is fine along the rake face up to this distance from the edge
    too; it needs a tool with a rake face, not a polygon).
    """

    def __init__(
        self, *, edge_size=None, edge_fraction=None, grading=0.5, mu=1.03, min_distance=0.4, max_particles=None,
        at_tool=False, tool_min_distance=0.25, coarsen_below=0.5, bulk=True, coarsen_beyond=False, rake_length=0.0,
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
        self.coarsen_below = finite_number("coarsen_below", coarsen_below, ge=0.0)
        if self.coarsen_below >= 1.0:
            raise ValueError(f"coarsen_below must be in [0, 1) (0: never coarsen), got {coarsen_below!r}")
        self.bulk = boolean("bulk", bulk)
        self.coarsen_beyond = boolean("coarsen_beyond", coarsen_beyond)
        self.rake_length = finite_number("rake_length", rake_length, ge=0.0)

    def edge_distance(self, points, tool):
        """Distance ``d`` of ``points (n, 2)`` from the cutting edge (its circle, or the tool's lowest point),
        and with ``rake_length`` from the rake face's first ``rake_length`` mm too."""
        points = np.asarray(points, dtype=float)
        if tool.edge_arc is not None:
            centre, radius = tool.edge_arc[0], tool.edge_arc[1]
            distance = np.maximum(np.linalg.norm(points - centre, axis=1) - radius, 0.0)
        else:
            distance = np.linalg.norm(points - tool.lowest_point, axis=1)
        if self.rake_length > 0.0:
            try:
                self.check_tool(tool)
            except ValueError as exc:
                raise PfemkitError(f"size-field: {exc}") from None
            _, base, up = tool.rake_face
            along = np.clip((points - base) @ up, 0.0, self.rake_length)
            distance = np.minimum(distance, np.linalg.norm(points - (base + along[:, None] * up), axis=1))
        return distance

    def check_tool(self, tool):
        """Refuse, with a ``ValueError``, a ``rake_length`` without a rake face (a polygon tool; the scene calls this)."""
        if self.rake_length > 0.0 and tool is not None and tool.rake_angle is None:
            raise ValueError(
                f"rake_length = {self.rake_length:g} needs a tool with a rake face "
                "(rake_angle, clearance_angle, edge_radius); a polygon tool has none"
            )

    def _at_edge(self, own_size):
        """The size the field asks for at the edge: ``edge_size``, or ``edge_fraction`` of ``own_size``."""
        return self.edge_size if self.edge_size is not None else self.edge_fraction * own_size

    def size_at(self, points, own_size, tool):
        """The local size: the field's ``h(x)`` where it is smaller than ``own_size``, else ``own_size``."""
        if tool is None:
            return own_size
        return np.minimum(own_size, self._at_edge(own_size) + self.grading * self.edge_distance(points, tool))

    def reach(self, own_size):
        """The distance from the edge beyond which the field asks for ``own_size``: there it refines nothing."""
        return np.maximum(own_size - self._at_edge(own_size), 0.0) / self.grading

    def coarsen(self, particles, mesh):
        """The cloud without the inserted interior particles that are closer to their neighbours than needed."""
        n, n0 = len(particles), mesh.n_initial
        if (self.coarsen_below == 0.0 and not self.coarsen_beyond) or n <= n0 or len(mesh.triangles) == 0:
            return particles
        every = np.sort(mesh.triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
        edges = every[np.unique(edge_keys(every), return_index=True)[1]]  # the sorted unique rows
        length = np.linalg.norm(mesh.points[edges[:, 0]] - mesh.points[edges[:, 1]], axis=1)
        degree = np.bincount(edges.ravel(), minlength=n)
        spacing = np.bincount(edges.ravel(), weights=np.repeat(length, 2), minlength=n) / np.maximum(degree, 1)
        own = np.sqrt(2.0 * particles.reference_area)
        size = self.size_at(mesh.points, own, mesh.tool)
        crowded = spacing < self.coarsen_below * size
        removable = self._removable_on_boundary(mesh, size)
        if self.coarsen_beyond and mesh.tool is not None:
            beyond = self.edge_distance(mesh.points, mesh.tool) > self.reach(own) + own
            crowded |= beyond
            # on a rough outline too: the loop gives the area of such a removal back (pfemkit.loop.refine_step)
            removable |= beyond
        candidate = np.zeros(n, dtype=bool)
        candidate[n0:] = (degree[n0:] > 0) & crowded[n0:]
        candidate &= removable
        if not candidate.any():
            return particles
        from scipy.sparse import csr_matrix

        graph = csr_matrix((np.ones(2 * len(edges)), (edges.ravel(), edges[:, ::-1].ravel())), shape=(n, n))
        remove = np.zeros(n, dtype=bool)
        blocked = np.zeros(n, dtype=bool)
        for k in np.flatnonzero(candidate)[np.argsort(spacing[candidate], kind="stable")]:  # the most crowded first
            if not blocked[k]:
                remove[k] = True
                blocked[graph.indices[graph.indptr[k] : graph.indptr[k + 1]]] = True
        return particles.without(remove)

    def _removable_on_boundary(self, mesh, size):
        """Every interior particle, and the boundary particles where the outline is straight to ``FLAT`` of ``size^2``.

        Removing a boundary particle ``p`` between its outline neighbours
        ``a`` and ``b`` takes the triangle ``a p b`` off the body; where it is
        flat (the machined surface, the chip's faces) that is negligible.
        """
        from ..mesh.topology import boundary_edges

        ok = np.ones(len(size), dtype=bool)
        edges = boundary_edges(mesh.triangles)
        ok[edges.ravel()] = False
        into = np.full(len(size), -1)
        out = np.full(len(size), -1)
        count = np.bincount(edges.ravel(), minlength=len(size))
        into[edges[:, 1]] = edges[:, 0]
        out[edges[:, 0]] = edges[:, 1]
        simple = np.flatnonzero((count == 2) & (into >= 0) & (out >= 0))
        a, p, b = mesh.points[into[simple]], mesh.points[simple], mesh.points[out[simple]]
        bump = 0.5 * np.abs((p[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1]) - (p[:, 1] - a[:, 1]) * (b[:, 0] - a[:, 0]))
        ok[simple[bump <= FLAT * size[simple] ** 2]] = True
        return ok

    def element_reference(self, particles, mesh, elements=slice(None)):
        """The smaller of the particles' reference area and the field's ``h^2 / 2`` at the element's centroid."""
        own = super().element_reference(particles, mesh, elements)
        centroids = particles.x[mesh.triangles[elements]].mean(axis=1)
        own_size = np.sqrt(2.0 * own)
        size = self.size_at(centroids, own_size, mesh.tool)
        if not self.bulk:  # measured only where the field asks for less than the cloud: the bulk is never refined
            return np.where(size < own_size, 0.5 * size**2, np.inf)
        return 0.5 * size**2
