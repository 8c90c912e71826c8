"""Steps 1-3 of the loop: detect the boundary, remesh, drop the paper's bad elements."""

from __future__ import annotations

import logging
import time as clock
from dataclasses import dataclass, field

import numpy as np

from ..errors import PfemkitError, StepFailed
from ..mesh.topology import triangle_areas
from ..particles import Particles
from ..timing import probe_points
from .parts import Parts

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RemeshResult:
    """The mesh of one step: triangles over the cloud, and what building it removed."""

    triangles: np.ndarray
    n_dropped: int = 0  # bad elements at the tool (paper §2.2)
    n_detached: int = 0  # elements of pieces with no prescribed particle
    times: dict = field(default_factory=dict)
    area_meshed: float = float("nan")  # of the remesh, before the bad and detached elements are taken out
    area_dropped: float = 0.0  # of the bad elements at the tool
    area_detached: float = 0.0  # of the detached pieces' elements
    area_dropped_in_tool: float = 0.0  # the part of the bad elements inside the tool (no material)
    points: np.ndarray | None = None  # the particles' positions when the rule moved some onto the tool
    n_moved: int = 0  # free nodes of bad elements moved onto the tool (``bad_elements = "move"``)
    area_moved: float = 0.0  # the area those moves gave back to the kept mesh
    n_hanging: int = 0  # elements hanging by one edge dropped where no substep converged (loop/rescue.py)
    area_hanging: float = 0.0  # their area


def build_mesh(parts: Parts, particles: Particles, body=None) -> RemeshResult:
    """The step's mesh over ``particles``: detect, remesh, drop bad elements and detached pieces.

    Without a boundary detector the initial mesh is kept (a plain
    updated-Lagrangian run). ``body``: the previous step's mesh at the
    particles' positions, ``(points, triangles)``, for a detector that keeps it.
    """
    if parts.boundary is None:
        return RemeshResult(parts.scene.domain.triangles)
    x = particles.x
    probe_points(x)
    t0 = clock.perf_counter()
    triangles, t1 = detected_mesh(parts, x, body)
    n_dropped, area_dropped, in_tool = 0, 0.0, 0.0
    area_meshed = float(triangle_areas(x, triangles).sum()) if len(triangles) else 0.0
    moved_x, n_moved = None, 0
    if parts.tool is not None and len(triangles):
        bad = parts.tool.overlapping_elements(x, triangles, parts.on_tool_tolerance)
        n_dropped = int(bad.sum())
        area_dropped = float(triangle_areas(x, triangles[bad]).sum()) if n_dropped else 0.0
        in_tool = float(parts.tool.area_inside(x, triangles[bad]).sum()) if n_dropped else 0.0
        if n_dropped and parts.tool.bad_elements == "move":
            moved_x, n_moved = _move_onto_tool(parts, x, triangles, bad)
        triangles = triangles[~bad]
    kept, n_detached = anchored(parts, triangles, len(particles))
    area_kept = float(triangle_areas(x, kept).sum())
    area_detached = area_meshed - area_dropped - area_kept if n_detached else 0.0
    area_moved = float(triangle_areas(moved_x, kept).sum()) - area_kept if n_moved else 0.0
    t2 = clock.perf_counter()
    if len(kept) == 0:
        raise StepFailed("the boundary detection left no element")
    times = {"detect": t1 - t0, "remesh": t2 - t1}
    return RemeshResult(
        kept, n_dropped, n_detached, times, area_meshed, area_dropped, area_detached, in_tool,
        moved_x if n_moved else None, n_moved, area_moved,
    )  # fmt: skip


def detected_shape(parts: Parts, x: np.ndarray, body=None):
    """The scene's boundary detection of the points ``x`` (``body``: the previous mesh, for ``keep_body``)."""
    if getattr(parts.boundary, "keep_body", False) is True:
        return parts.boundary.detect(x, parts.scale, body=body)
    return parts.boundary.detect(x, parts.scale)


def detected_mesh(parts: Parts, x: np.ndarray, body=None) -> tuple[np.ndarray, float]:
    """The scene's boundary detection and remesh of the points ``x``: ``(triangles, clock at the detection's end)``.

    ``body`` (the previous step's mesh, ``(points, triangles)``) goes to a
    detector with ``keep_body`` (:class:`~pfemkit.strategies.base.BoundaryDetector`).
    """
    shape = detected_shape(parts, x, body)
    detected = clock.perf_counter()
    triangles = np.asarray(parts.remesh.remesh(x, shape), dtype=np.int64).reshape(-1, 3)
    if len(triangles) and (triangles.min() < 0 or triangles.max() >= len(x)):
        label = parts.scene.strategies["remesh"].label
        raise PfemkitError(f"remesher {label} returned node indices outside the particle cloud")
    return triangles, detected


def _move_onto_tool(parts: Parts, x: np.ndarray, triangles: np.ndarray, bad: np.ndarray) -> tuple[np.ndarray, int]:
    """The positions with the bad elements' free nodes on the tool (:mod:`pfemkit.mesh.keep_material`)."""
    from ..mesh.keep_material import moved_onto_tool

    nodes = np.unique(triangles[bad])
    distance = np.full(len(x), np.inf)
    distance[nodes] = parts.tool.closest(x[nodes]).signed_distance
    on_tool = distance <= parts.on_tool_tolerance
    fixed = np.zeros(len(x), dtype=bool)
    fixed[parts.anchors[parts.anchors < len(x)]] = True
    # just off the outline (0.01 h), as the refiner's tool points: not on a chord's corner, where the normal jumps
    clearance = 0.1 * parts.on_tool_tolerance
    moved_x, moved = moved_onto_tool(parts.tool, x, triangles, bad, on_tool, fixed, clearance, distance)
    return moved_x, len(moved)


def anchored(parts: Parts, triangles: np.ndarray, n: int) -> tuple[np.ndarray, int]:
    """The mesh's connected pieces that hold a prescribed particle, and the number of elements left out.

    A piece the detection cut loose from every Dirichlet boundary (a chip
    fragment) has rigid-body modes and would make the tangent singular.
    Its particles become free for the step instead: kept, counted, not solved.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if len(triangles) == 0 or not parts.anchors.size:
        return triangles, 0
    rows = triangles[:, [0, 1, 2]].ravel()
    cols = triangles[:, [1, 2, 0]].ravel()
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    held = np.zeros(label.max() + 1, dtype=bool)
    anchors = parts.anchors[parts.anchors < n]
    used = np.zeros(n, dtype=bool)
    used[triangles] = True
    held[label[anchors[used[anchors]]]] = True
    keep = held[label[triangles[:, 0]]]
    n_detached = int((~keep).sum())
    if n_detached:
        log.warning("%d elements detached from every prescribed boundary; their particles are free", n_detached)
    return triangles[keep], n_detached
