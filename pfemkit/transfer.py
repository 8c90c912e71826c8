"""Moving internal variables between particles and element centroids.

Particles to elements: the centroid value is the mean of the three particle
values (P1 interpolation at the centroid).

Elements to particles: *by increments*. Each particle receives the
area-weighted mean of the change its elements underwent in the step,
``v_a += sum_e A_e (w_e - w_e^old) / sum_e A_e``, where ``w_e^old`` is the
centroid value interpolated at the start of the step. Transferring the
total value instead would average the field over the patch at every step,
and repeated averaging diffuses a plastic zone away; with increments a
particle's value only changes where the material actually evolved, and a
uniform field is transferred exactly.
"""

import numpy as np


def to_elements(triangles, nodal):
    """Centroid values ``(M, ...)`` of the particle values ``nodal (N, ...)``."""
    return nodal[triangles].mean(axis=1)


def increments_to_particles(triangles, areas, increments, n_particles):
    """Area-weighted mean of element ``increments (M, k)`` at each particle.

    Particles that belong to no element get a zero increment.
    """
    k = increments.shape[1]
    total = np.zeros((n_particles, k))
    weight = np.zeros(n_particles)
    for corner in range(3):
        np.add.at(total, triangles[:, corner], areas[:, None] * increments)
        np.add.at(weight, triangles[:, corner], areas)
    touched = weight > 0
    total[touched] /= weight[touched, None]
    return total


def element_to_particles(triangles, areas, values, n_particles):
    """Area-weighted mean of element ``values (M, k)`` at each particle (for output)."""
    return increments_to_particles(triangles, areas, values, n_particles)
