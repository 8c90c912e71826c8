"""Laplacian smoothing of interior particles, as a pfemkit ``Refiner``.

After each step, every particle that is inside the step's mesh (not on its
boundary, not free) moves toward the mean position of its mesh neighbours:
``x <- (1 - weight) x + weight mean(x_neighbours)``, ``iterations`` times.
Boundary particles, and with them the free surface, the tool contact and
every prescribed boundary, stay where they are. A sweep that would invert
or flatten an element of the step's mesh is retried with half the weight.

A relocated particle keeps its state (be, Je, alpha): the move is not a
remap, so it adds an advection error of the order of the move times the
state gradient. That is the usual price of smoothing in PFEM and why the
default weight is small.
"""

import numpy as np

from pfemkit.mesh.topology import signed_areas
from pfemkit.options import finite_number, positive_integer
from pfemkit.strategies import Refiner

__version__ = "0.1.0"


def _neighbours(triangles, n):
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    both = np.concatenate([edges, edges[:, ::-1]])
    return both[:, 0], both[:, 1], np.bincount(both[:, 0], minlength=n)


class LaplacianSmoothing(Refiner):
    """Move interior particles toward their neighbours' centroid (``laplacian-smoothing``).

    ``weight`` in (0, 1], default 0.2; ``iterations`` >= 1, default 1.
    """

    def __init__(self, *, weight=0.2, iterations=1):
        weight = finite_number("weight", weight, gt=0.0)
        if weight > 1.0:
            raise ValueError(f"weight must be in (0, 1], got {weight!r}")
        iterations = positive_integer("iterations", iterations)
        self.weight = float(weight)
        self.iterations = iterations

    def refine(self, particles, mesh):
        """A new cloud with the interior particles smoothed (no particle is inserted)."""
        n = len(particles)
        tri = mesh.triangles
        if len(tri) == 0:
            return particles
        movable = np.zeros(n, dtype=bool)
        movable[np.unique(tri)] = True
        movable[mesh.boundary_nodes] = False
        src, dst, degree = _neighbours(tri, n)
        x = particles.x.copy()
        floor = 0.1 * np.abs(signed_areas(particles.x, tri)).min()
        for _ in range(self.iterations):
            total = np.zeros_like(x)
            np.add.at(total, src, x[dst])
            mean = np.divide(total, np.maximum(degree, 1)[:, None])
            w = self.weight
            for _attempt in range(8):
                trial = x.copy()
                trial[movable] = (1.0 - w) * x[movable] + w * mean[movable]
                if signed_areas(trial, tri).min() > floor:
                    x = trial
                    break
                w *= 0.5
        return particles.updated(x=x)
