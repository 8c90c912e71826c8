"""A-PFEM particle insertion (paper §2.2): the ``gauss-point`` refiner.

After the solve, an element whose area exceeds ``mu`` times its initial
area receives a new particle at its Gauss point (the centroid of the P1
triangle's one-point rule). The new particle takes the internal variables
of that Gauss point at the end of the step (b̄e, Je, α: exactly what the
solve computed there, no averaging); its kinematic fields (position,
velocity, initial position ``X0``) and its pressure are interpolated from
the element's three particles, which at the centroid is their mean.

*Initial area of an element.* The mesh is rebuilt every step, so an element
exists for one step only and has no area history of its own. pfemkit
takes as its initial area the element size the particle cloud was built
for at that place: every particle carries a reference area, the mean area
of its elements in the initial mesh, and an element's initial area is the
mean reference area of its three particles. An inserted particle inherits
the mean reference area of its parent element's particles, so refinement
restores the initial resolution and does not cascade (the three elements
that replace a split element are about a third of the reference). The
per-step area change would be the other reading; it depends on the step
size and misses elements that grow slowly over many steps.

*At the tool* (option ``at_tool``, an extension of the paper). Where the
tool's rounded edge is smaller than the particle spacing, the material
wraps it in elements whose three nodes lie outside the tool while the edge
pokes into the element. The next mesh drops such an element as one of the
paper's bad elements (two nodes on the tool, centroid inside), and with it
the material it held outside the tool: that is where PFEM and A-PFEM lose
most of their volume in cutting (docs/comparison.md). With ``at_tool`` an
element a tool vertex lies inside of receives a particle on the tool
outline, at the outline point nearest its Gauss point (``0.01 h`` off the
outline), so the next mesh separates chip and machined surface at the
edge itself. The particle takes the element's Gauss-point state, like a
Gauss-point insertion; its kinematic fields and pressure are the P1
interpolation at that point (barycentric weights clipped to the element).

Safeguards (each a constructor option):

* ``min_distance``: no insertion closer than ``min_distance * h`` to an
  existing or newly inserted particle, with ``h = sqrt(2 A_ref)`` the local
  element size (the leg of the right triangle of the reference area). The
  default 0.4 lets a right isosceles element that grew by 3 % take its
  Gauss point, which lies 0.47 h from its nearest corner;
* ``tool_min_distance``: the same for the particles at the tool (default
  0.25: the material at the edge is compressed, its particles closer than
  in the initial cloud);
* ``max_particles``: an optional cap on the total particle count;
* the largest elements are served first, then the elements at the tool.
"""

import numpy as np

from ..mesh.quality import barycentric
from ..options import boolean, finite_number, positive_integer
from .base import Refiner


def _fraction(name, value):
    value = finite_number(name, value, ge=0.0)
    if value >= 2.0:
        raise ValueError(f"{name} must be in [0, 2), got {value!r}")
    return value


class GaussPointInsertion(Refiner):
    """Insert the Gauss point of every element grown beyond ``mu`` × its initial area (``gauss-point``).

    Options: ``mu`` (> 1, default 1.03 as in the paper), ``min_distance``
    (fraction of the local element size, default 0.4), ``max_particles``
    (default: no cap), ``at_tool`` (default false: also insert on the tool
    outline inside elements the tool pokes into) and ``tool_min_distance``
    (default 0.25).
    """

    def __init__(self, *, mu=1.03, min_distance=0.4, max_particles=None, at_tool=False, tool_min_distance=0.25):
        self.mu = finite_number("mu", mu, gt=1.0)
        self.min_distance = _fraction("min_distance", min_distance)
        self.max_particles = None if max_particles is None else positive_integer("max_particles", max_particles)
        boolean("at_tool", at_tool)
        self.at_tool = at_tool
        self.tool_min_distance = _fraction("tool_min_distance", tool_min_distance)

    def element_reference(self, particles, mesh, elements=slice(None)):
        """The area each of the mesh's ``elements`` is measured against: the mean reference area of its particles."""
        return particles.reference_area[mesh.triangles[elements]].mean(axis=1)

    def grown(self, particles, mesh):
        """Indices of the mesh's elements larger than ``mu`` × their initial area, largest ratio first."""
        ratio = mesh.areas_end / self.element_reference(particles, mesh)
        candidates = np.flatnonzero(ratio > self.mu)
        return candidates[np.lexsort((candidates, -ratio[candidates]))]  # ties in element order

    def _gauss_points(self, particles, mesh):
        """``(elements, positions, weights)`` of the grown elements' Gauss points."""
        elements = self.grown(particles, mesh)
        positions = particles.x[mesh.triangles[elements]].mean(axis=1)
        return elements, positions, np.full((len(elements), 3), 1.0 / 3.0)

    def _tool_points(self, particles, mesh):
        """``(elements, positions, weights)`` on the tool outline inside the elements it pokes into."""
        if not self.at_tool or mesh.tool is None or len(mesh.triangles) == 0:
            return np.zeros(0, dtype=np.int64), np.zeros((0, 2)), np.zeros((0, 3))
        elements = np.flatnonzero(mesh.tool.intruded_elements(particles.x, mesh.triangles))
        corners = particles.x[mesh.triangles[elements]]
        near = mesh.tool.closest(corners.mean(axis=1))
        size = np.sqrt(2.0 * particles.reference_area[mesh.triangles[elements]].mean(axis=1))
        positions = near.point + 0.01 * size[:, None] * near.normal
        return elements, positions, _clipped_weights(corners, positions)

    def refine(self, particles, mesh):
        """The cloud with the grown elements' Gauss points (and the tool points) appended."""
        from scipy.spatial import cKDTree

        room = None if self.max_particles is None else self.max_particles - len(particles)
        grown, at_grown, w_grown = self._gauss_points(particles, mesh)
        tooled, at_tool, w_tool = self._tool_points(particles, mesh)
        elements = np.concatenate([grown, tooled])
        if len(elements) == 0 or (room is not None and room <= 0):
            return particles
        positions = np.concatenate([at_grown, at_tool])
        weights = np.concatenate([w_grown, w_tool])
        tri = mesh.triangles[elements]
        reference = particles.reference_area[tri].mean(axis=1)  # what an inserted particle inherits
        fraction = np.concatenate(
            [np.full(len(grown), self.min_distance), np.full(len(tooled), self.tool_min_distance)]
        )
        clearance = fraction * np.sqrt(2.0 * self.element_reference(particles, mesh, elements))
        nearest, _ = cKDTree(particles.x).query(positions)
        accepted = []
        for k in np.flatnonzero(nearest >= clearance):
            if room is not None and len(accepted) >= room:
                break
            if accepted:
                gaps = np.linalg.norm(positions[accepted] - positions[k], axis=1)
                if gaps.min() < clearance[k]:
                    continue
            accepted.append(k)
        if not accepted:
            return particles
        take = np.asarray(accepted)
        parents, w = tri[take], weights[take]

        def interpolated(field):
            return np.einsum("mk,mk...->m...", w, field[parents])

        return particles.appended(
            X0=interpolated(particles.X0),
            x=positions[take],
            v=interpolated(particles.v),
            state=mesh.element_state[elements[take]],
            pressure=interpolated(particles.pressure),
            reference_area=reference[take],
        )


def _clipped_weights(corners, points):
    """P1 weights of ``points`` in ``corners``, clipped to the triangle; equal weights if it is degenerate."""
    w = np.clip(barycentric(corners, points), 0.0, None)
    total = w.sum(axis=1, keepdims=True)
    ok = np.isfinite(total[:, 0]) & (total[:, 0] > 0)
    return np.where(ok[:, None], w / np.where(ok[:, None], total, 1.0), 1.0 / 3.0)
