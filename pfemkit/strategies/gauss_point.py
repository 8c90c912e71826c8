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

Safeguards (each a constructor option):

* ``min_distance``: no insertion closer than ``min_distance * h`` to an
  existing or newly inserted particle, with ``h = sqrt(2 A_ref)`` the local
  spacing (the leg of the right triangle of the reference area). The
  default 0.4 lets a right isosceles element that grew by 3 % take its
  Gauss point, which lies 0.47 h from its nearest corner;
* ``max_particles``: an optional cap on the total particle count;
* the largest elements are served first.
"""

import numpy as np

from .base import Refiner
from .options import finite_number, positive_integer


class GaussPointInsertion(Refiner):
    """Insert the Gauss point of every element grown beyond ``mu`` × its initial area (``gauss-point``).

    Options: ``mu`` (> 1, default 1.03 as in the paper), ``min_distance``
    (fraction of the local spacing, default 0.4), ``max_particles``
    (default: no cap).
    """

    def __init__(self, *, mu=1.03, min_distance=0.4, max_particles=None):
        self.mu = finite_number("mu", mu, gt=1.0)
        self.min_distance = finite_number("min_distance", min_distance, ge=0.0)
        if self.min_distance >= 2.0:
            raise ValueError(f"min_distance must be in [0, 2), got {min_distance!r}")
        self.max_particles = None if max_particles is None else positive_integer("max_particles", max_particles)

    def grown(self, particles, mesh):
        """Indices of the mesh's elements larger than ``mu`` × their initial area, largest ratio first."""
        reference = particles.reference_area[mesh.triangles].mean(axis=1)
        ratio = mesh.areas_end / reference
        candidates = np.flatnonzero(ratio > self.mu)
        return candidates[np.argsort(-ratio[candidates], kind="stable")]

    def refine(self, particles, mesh):
        """The cloud with the grown elements' Gauss points appended."""
        from scipy.spatial import cKDTree

        room = None if self.max_particles is None else self.max_particles - len(particles)
        candidates = self.grown(particles, mesh)
        if len(candidates) == 0 or (room is not None and room <= 0):
            return particles
        tri = mesh.triangles[candidates]
        centroids = particles.x[tri].mean(axis=1)
        reference = particles.reference_area[tri].mean(axis=1)
        clearance = self.min_distance * np.sqrt(2.0 * reference)
        nearest, _ = cKDTree(particles.x).query(centroids)
        accepted = []
        for k in np.flatnonzero(nearest >= clearance):
            if room is not None and len(accepted) >= room:
                break
            if accepted:
                gaps = np.linalg.norm(centroids[accepted] - centroids[k], axis=1)
                if gaps.min() < clearance[k]:
                    continue
            accepted.append(k)
        if not accepted:
            return particles
        take = np.asarray(accepted)
        parents = tri[take]
        return particles.appended(
            X0=particles.X0[parents].mean(axis=1),
            x=centroids[take],
            v=particles.v[parents].mean(axis=1),
            state=mesh.element_state[candidates[take]],
            pressure=particles.pressure[parents].mean(axis=1),
            reference_area=reference[take],
        )
