"""Steps 5 and 6 of the loop: move the particles and carry the Gauss-point state to them.

The state is carried by increments (:func:`pfemkit.transfer.carried_state`):
a particle keeps what it had and receives the area-weighted mean of its
elements' changes over the step, so a remesh never smears a state that did
not change; the volume ratio goes as a density, which keeps the mass. Free
particles (outside every element) keep their velocity and are put back out
of the tool if they would enter it.
"""

from __future__ import annotations

import numpy as np

from ..particles import Particles
from ..transfer import carried_state, element_to_particles
from .parts import Parts


def moved_particles(
    parts: Parts,
    particles: Particles,
    active: np.ndarray,
    tri: np.ndarray,
    bases,
    element_cols: np.ndarray,
    ev,
    z: np.ndarray,
    x1_local: np.ndarray,
    dt: float,
) -> Particles:
    """The cloud at the end of a solved step (``ev``, ``z``) on the local mesh ``tri`` of the ``active`` particles."""
    n = len(particles)
    areas = bases.areas * ev.j
    state1 = particles.state.copy()
    state1[active] = carried_state(tri, areas, particles.state[active], element_cols, ev.state.to_columns())
    if ev.nodal_Je is not None:
        state1[active, 4] = ev.nodal_Je  # volume measured on the particles themselves: no transfer
    pressure1 = particles.pressure.copy()
    if ev.nodal_pressure is not None:
        pressure1[active] = ev.nodal_pressure
    elif parts.formulation.has_pressure:
        pressure1[active] = z[x1_local.size :]  # the pressure unknowns follow the displacements
    else:
        mean = np.trace(ev.stress, axis1=1, axis2=2)[:, None] / 3.0
        pressure1[active] = element_to_particles(tri, areas, mean, len(active))[:, 0]
    x1 = particles.x + particles.v * dt  # free particles keep their velocity
    x1[active] = x1_local
    if parts.tool is not None and len(active) < n:
        free = np.setdiff1d(np.arange(n), active)
        x1[free] = parts.tool.pushed_out(x1[free], clearance=0.01 * parts.scale.h_mean)
    return particles.updated(x=x1, state=state1, pressure=pressure1)
