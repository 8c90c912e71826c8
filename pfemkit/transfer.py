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

The material state's volume ratio ``Je`` goes both ways as its inverse, the
density ratio ``rho / rho_0 = 1 / Je`` (:func:`state_to_elements`,
:func:`carried_state`). The mass of an element is ``A_e / Je_e``, and
``1 / Je`` is convex: averaging ``Je`` itself, at every step and on every
new element, takes mass away wherever ``Je`` varies (by Jensen's inequality),
and the solve then gives that mass's area up as the material unloads.
Carried as a density the round trip keeps the mesh's mass exactly:
``sum_e A_e mean_a(1/Je_a) = sum_a W_a / Je_a`` with ``W_a`` a third of the
particle's elements' area, and the increments are weighted by ``A_e``
(docs/pfem.md, "Mass").
"""

import numpy as np

JE = 4  # the column of the volume ratio in MaterialState.to_columns


def to_elements(triangles, nodal):
    """Centroid values ``(M, ...)`` of the particle values ``nodal (N, ...)``."""
    return nodal[triangles].mean(axis=1)


def state_to_elements(triangles, nodal_state):
    """Centroid material state ``(M, 6)`` of the particles' ``(N, 6)``: ``Je`` by its density ``1/Je``."""
    cols = to_elements(triangles, nodal_state)
    cols[:, JE] = 1.0 / to_elements(triangles, 1.0 / nodal_state[:, JE])
    return cols


def carried_state(triangles, areas, nodal_state, start_cols, end_cols):
    """The particles' state ``(N, 6)`` after their elements went from ``start_cols`` to ``end_cols``.

    ``areas`` are the elements' areas at the end of the step; ``start_cols``
    must be :func:`state_to_elements` of ``nodal_state``. Every column but
    ``Je`` takes :func:`increments_to_particles`; ``Je`` takes them as a density.
    """
    increments = end_cols - start_cols
    increments[:, JE] = 1.0 / end_cols[:, JE] - 1.0 / start_cols[:, JE]
    delta = increments_to_particles(triangles, areas, increments, len(nodal_state))
    carried = nodal_state + delta
    carried[:, JE] = 1.0 / (1.0 / nodal_state[:, JE] + delta[:, JE])
    return carried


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
