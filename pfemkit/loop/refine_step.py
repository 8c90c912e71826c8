"""Step 7 of the loop: the refiner adapts the cloud (A-PFEM inserts particles where elements grew)."""

from __future__ import annotations

import logging
import time as clock
from dataclasses import dataclass

import numpy as np

from ..errors import PfemkitError
from ..mesh.topology import boundary_edges, boundary_nodes, triangle_areas
from ..particles import Particles
from ..strategies.base import CloudMesh, StepMesh
from .mesh_step import RemeshResult, detected_mesh, detected_shape
from .parts import Parts
from .solve_step import StepOutcome

log = logging.getLogger(__name__)

# a removal on or next to the body's outline may change the meshed area by at most this share of the
# particle's size squared (the size-field refiner's own bound for a removal on a straight outline)
OPEN_TOLERANCE = 1e-3
# a removal near the outline is measured on the particles within this many times the longer of its longest
# mesh edge and the first cloud's smallest spacing (an alpha-1 element spans at most 2 alpha h_min)
PATCH_RADIUS = 3.0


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
    if after.temperature is not None:
        refined = _with_temperature(refined, after, mesh.triangles)
    return refined, Refinement(len(refined) - n, relocated, clock.perf_counter() - start)


def _with_temperature(refined: Particles, after: Particles, triangles: np.ndarray) -> Particles:
    """``refined`` with its new particles' temperature interpolated on the step's mesh (refiners know no heat)."""
    from ..mesh.interpolation import p1_interpolate

    n = len(after)
    temperature = np.empty(len(refined))
    temperature[:n] = after.temperature
    if len(refined) > n:
        temperature[n:] = p1_interpolate(after.x, triangles, after.temperature, refined.x[n:], outside="nearest")
    return refined.updated(temperature=temperature)


def coarsen(parts: Parts, particles: Particles, triangles: np.ndarray) -> tuple[Particles, int]:
    """The cloud after the refiner's coarsening at the start of a step, and how many particles it removed.

    ``triangles`` is the previous step's mesh; the contract is checked (the
    initial cloud is kept, the rest is a subsequence in order).
    """
    if parts.refine is None or len(particles) <= len(parts.scene.domain.points):
        return particles, 0
    view = CloudMesh(
        points=particles.x,
        triangles=triangles,
        boundary_nodes=boundary_nodes(triangles),
        scale=parts.scale,
        n_initial=len(parts.scene.domain.points),
        tool=parts.tool,
    )
    kept = parts.refine.coarsen(particles, view)
    if kept is particles:
        return particles, 0
    n0 = view.n_initial
    ids = kept.ids if isinstance(kept, Particles) else None
    # the cloud's ids increase down its rows, so a subsequence in order is a subset with increasing ids
    ordered = (
        ids is not None
        and len(ids) >= n0
        and np.array_equal(ids[:n0], particles.ids[:n0])
        and bool(np.all(np.isin(ids, particles.ids)))
        and bool(np.all(np.diff(ids) > 0))
    )
    if not ordered:
        label = parts.scene.strategies["refine"].label
        raise PfemkitError(f"refiner {label} broke its contract: coarsening keeps the initial cloud and the order")
    kept = _kept_closed(parts, particles, kept, triangles)
    return kept, len(particles) - len(kept)


def _kept_closed(parts: Parts, particles: Particles, kept: Particles, triangles: np.ndarray) -> Particles:
    """``kept`` with back the removals on or next to the outline that would change the body's area.

    A particle taken out next to the boundary can leave the boundary
    detection a gap it no longer bridges (an alpha shape drops the elements
    across it); one taken off the outline takes away the triangle it made
    with its outline neighbours, or fills it where the outline has a dent.
    Each such removal is tried against the scene's own detection and remesh,
    all of them at once and, if that changes the area, one by one, each on
    the particles within :data:`PATCH_RADIUS` of it (a detection and remesh
    change only the elements near a removal); the outcome is checked once
    on the whole cloud, and tried again there one by one if a patch missed
    a change. One is taken as it is if the meshed area changes by at most
    :data:`OPEN_TOLERANCE` of the particle's size squared
    (``2 x reference_area``). Otherwise a particle on the outline goes with
    its area given back by its two outline neighbours
    (:func:`_area_given_back`), and any other is refused. Removals inside
    the body, away from its outline, are taken as they are: the remesh
    covers their place.
    """
    if parts.boundary is None or len(kept) == len(particles) or len(triangles) == 0:
        return kept
    removed = ~np.isin(particles.ids, kept.ids)
    outline = boundary_edges(triangles)  # oriented: the material on the left
    on_outline = np.zeros(len(particles), dtype=bool)
    on_outline[outline.ravel()] = True
    edges = triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    near = on_outline.copy()
    near[edges[on_outline[edges[:, 0]], 1]] = True
    near[edges[on_outline[edges[:, 1]], 0]] = True
    risky = np.flatnonzero(removed & near)
    if len(risky) == 0:
        return kept
    allowed = OPEN_TOLERANCE * 2.0 * particles.reference_area
    keep = ~removed
    keep[risky] = True
    body = (particles.x, triangles)
    base = _meshed_area(parts, particles.x[keep], body)
    trial = keep.copy()
    trial[risky] = False
    if abs(_meshed_area(parts, particles.x[trial], body) - base) <= allowed[risky].sum():
        return kept
    neighbours = {b: a for a, b in outline.tolist()}, dict(outline.tolist())
    # each removal is tried on the particles round it: the detection and remesh of a removal change
    # only the elements near it, and one patch costs what a few hundred particles do, not the cloud
    lengths = np.hypot(*(particles.x[edges[:, 1]] - particles.x[edges[:, 0]]).T)
    longest = np.zeros(len(particles))
    np.maximum.at(longest, edges.ravel(), np.repeat(lengths, 2))
    radius = PATCH_RADIUS * np.maximum(longest, parts.scale.h_min)
    x, keep_local, counts = _one_by_one(parts, particles.x, keep, risky, allowed, neighbours, body, radius)
    if abs(_meshed_area(parts, x[keep_local], body) - base) > allowed[risky].sum():
        log.debug(
            "coarsening at the outline: the patches missed an area change; trying the removals on the whole cloud"
        )
        x, keep_local, counts = _one_by_one(parts, particles.x, keep, risky, allowed, neighbours, body, None)
    log.debug(
        "coarsening at the outline: %d of %d removals refused (they would change the area), %d with their area given back",
        counts[0], len(risky), counts[1],
    )  # fmt: skip
    kept = particles if x is particles.x else particles.updated(x=x)
    return kept.without(~keep_local)


def _one_by_one(parts, x, keep, risky, allowed, neighbours, body, radius):
    """``(x, keep, (refused, given back))`` after trying the ``risky`` removals in turn.

    ``radius[r]``: the patch round ``r`` its removal is measured on (``None``:
    the whole cloud, the exact reference the patches are checked against).
    """
    preceding, following = neighbours
    keep = keep.copy()
    everywhere = np.ones(len(x), dtype=bool)
    refused = given_back = 0
    base = None
    for r in risky:
        around = everywhere if radius is None else ((x - x[r]) ** 2).sum(axis=1) <= radius[r] ** 2
        if radius is not None or base is None:
            base = _meshed_area(parts, x[keep & around], body)
        trial = keep.copy()
        trial[r] = False
        area = _meshed_area(parts, x[trial & around], body)
        if abs(area - base) <= allowed[r]:
            keep, base = trial, area
            continue
        outline = (preceding.get(r), r, following.get(r))
        moved = _area_given_back(parts, x, trial & around, outline, base, area, allowed[r], body)
        if moved is None:
            refused += 1
        else:
            (x, base), keep = moved, trial
            given_back += 1
    return x, keep, (refused, given_back)


def _area_given_back(parts, x, keep, outline, base, area, allowed, body=None):
    """``(x, area)`` with the removed outline particle's two outline neighbours moved to restore ``base``.

    ``outline`` is ``(a, r, b)``: the removed particle ``r`` and its outline
    neighbours. A removal on the outline takes the triangle ``a r b`` off
    the body (or, in a dent, adds it). Moving ``a`` and ``b`` along the
    outward normal of the chord ``a b`` by ``delta`` (inward where
    ``delta < 0``) gives it back; ``delta`` is estimated from the chord,
    then corrected once by the secant on the measured area. ``None`` when
    the particle is not on the outline between two kept particles whose
    motion is free (not a Dirichlet boundary's), when the meshed area
    changed by more than that triangle (the remesh dropped or added elements
    elsewhere: moving ``a`` and ``b`` would trade a notch for two bumps),
    when the move would be more than half the particles' size or reach into
    the tool, or when the area is not restored to ``allowed``.
    """
    a, r, b = outline
    if a is None or b is None or not (keep[a] and keep[b]) or a == b or np.isin([a, b], parts.anchors).any():
        return None  # not between two kept outline particles, or next to one whose motion is prescribed
    chord = x[b] - x[a]
    length = float(np.hypot(*chord))
    if length == 0.0:
        return None
    normal = np.array([chord[1], -chord[0]]) / length
    lost = base - area  # negative where the removal fills a dent of the outline
    # the outline runs with the material on its left: a bump r turns left, so a r b is counter-clockwise
    cut_off = 0.5 * ((x[r, 0] - x[a, 0]) * (x[b, 1] - x[a, 1]) - (x[r, 1] - x[a, 1]) * (x[b, 0] - x[a, 0]))
    if abs(lost - cut_off) > allowed:
        return None
    reach = 0.5 * parts.scale.h_mean

    delta = lost / (2.0 * length)
    for _ in range(2):
        if not 0.0 < abs(delta) <= reach:
            return None
        y = x.copy()
        y[[a, b]] += delta * normal
        if parts.tool is not None and np.any(parts.tool.contains(y[[a, b]])):
            return None
        got = _meshed_area(parts, y[keep], body)
        if abs(got - base) <= allowed:
            return y, got
        gained = got - area
        if gained * lost <= 0.0:
            return None
        delta *= lost / gained
    return None


def _meshed_area(parts: Parts, x: np.ndarray, body=None) -> float:
    """The area of the scene's boundary detection and remesh of the points ``x`` (``body``: the mesh they leave).

    A remesher that :attr:`~pfemkit.strategies.base.Remesher.covers_the_shape`
    is not called: the shape's own triangles have the mesh's area.
    """
    if getattr(parts.remesh, "covers_the_shape", False) is True:
        triangles = detected_shape(parts, x, body).triangles
    else:
        triangles, _ = detected_mesh(parts, x, body)
    return float(triangle_areas(x, triangles).sum()) if len(triangles) else 0.0
