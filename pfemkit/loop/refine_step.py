"""Step 7 of the loop: the refiner adapts the cloud (A-PFEM inserts particles where elements grew)."""

from __future__ import annotations

import time as clock
from dataclasses import dataclass

import numpy as np

from ..errors import PfemkitError
from ..mesh.topology import boundary_nodes
from ..particles import Particles
from ..strategies.base import StepMesh
from .mesh_step import RemeshResult
from .parts import Parts
from .solve_step import StepOutcome


@dataclass(frozen=True)
class Refinement:
    """What the refiner did in one step."""

    n_inserted: int = 0
    n_relocated: int = 0
    seconds: float = 0.0


def refine(
    parts: Parts, before: Particles, after: Particles, mesh: RemeshResult, outcome: StepOutcome
) -> tuple[Particles, Refinement]:
    """The refined cloud and what changed; the refiner's contract is checked (it keeps every particle, in order)."""
    if parts.refine is None:
        return after, Refinement()
    start = clock.perf_counter()
    view = StepMesh(
        points_start=before.x,
        points_end=after.x,
        triangles=mesh.triangles,
        areas_start=outcome.areas_start,
        areas_end=outcome.areas,
        element_state=outcome.element_state,
        boundary_nodes=boundary_nodes(mesh.triangles),
        scale=parts.scale,
        tool=parts.tool,
    )
    refined = parts.refine.refine(after, view)
    label = parts.scene.strategies["refine"].label
    n = len(after)
    if not isinstance(refined, Particles) or len(refined) < n or not np.array_equal(refined.ids[:n], after.ids):
        raise PfemkitError(f"refiner {label} broke its contract: it must keep every particle, in order")
    if not np.all(np.isfinite(refined.x)):
        raise PfemkitError(f"refiner {label} returned non-finite particle positions")
    relocated = int(np.count_nonzero(np.any(refined.x[:n] != after.x, axis=1)))
    return refined, Refinement(len(refined) - n, relocated, clock.perf_counter() - start)
