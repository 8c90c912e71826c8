"""Initial particle clouds and meshes for the scene's domain.

Every function returns ``(points (N, 2), triangles (M, 3))`` with the
triangles counter-clockwise. The points are the particles; the triangles are
the first mesh (PFEM rebuilds it from the particles at every step).
"""

import logging

import numpy as np

from ..geometry import subdivide_polygon
from .topology import orient_ccw, polygon_area

log = logging.getLogger(__name__)


def polygon_mesh(vertices, spacing, min_angle=30.0):
    """Quality Delaunay mesh of a simple polygon with target edge length ``spacing``.

    The boundary is first split into segments no longer than ``spacing``; the
    area bound is that of an equilateral triangle of side ``spacing``.
    """
    import triangle

    v = np.asarray(vertices, dtype=float)
    if polygon_area(v) < 0:
        v = v[::-1]
    boundary = subdivide_polygon(v, spacing)
    n = len(boundary)
    segments = np.column_stack([np.arange(n), (np.arange(n) + 1) % n])
    # meshed in units of the spacing, rounded, so that the cloud does not depend on the unit
    # system: triangle's refinement of a symmetric outline breaks ties on the last bits
    origin = boundary.min(axis=0)
    scaled = np.round((boundary - origin) / spacing, 9)
    max_area = np.sqrt(3.0) / 4.0
    out = triangle.triangulate({"vertices": scaled, "segments": segments}, f"pq{min_angle:g}a{max_area:.17g}Q")
    points, tris = origin + out["vertices"] * spacing, out["triangles"].astype(np.int64)
    log.info("meshed polygon: %d particles, %d elements", len(points), len(tris))
    return points, orient_ccw(points, tris)


def structured_mesh(corners, nx, ny):
    """Bilinear map of an ``nx`` by ``ny`` grid onto a quadrilateral, each cell split in two.

    ``corners`` are the quadrilateral's vertices counter-clockwise, starting at
    the one mapped from the grid origin. Every cell is split along the same
    diagonal, the pattern of the published Cook's membrane results
    (alternating diagonals form "union-jack" patches on which plain P1 locks
    much less, which would hide the locking the benchmark is meant to show).
    """
    c = np.asarray(corners, dtype=float)
    if polygon_area(c) < 0:
        c = c[[0, 3, 2, 1]]
    s, t = np.meshgrid(np.linspace(0, 1, nx + 1), np.linspace(0, 1, ny + 1), indexing="ij")
    s, t = s.ravel(), t.ravel()
    w = np.column_stack([(1 - s) * (1 - t), s * (1 - t), s * t, (1 - s) * t])
    points = w @ c
    node = np.arange((nx + 1) * (ny + 1), dtype=np.int64).reshape(nx + 1, ny + 1)
    a, b, cc, d = node[:-1, :-1].ravel(), node[1:, :-1].ravel(), node[1:, 1:].ravel(), node[:-1, 1:].ravel()
    # cell by cell (i, then j), its two triangles one after the other
    tris = np.stack([np.column_stack([a, b, cc]), np.column_stack([a, cc, d])], axis=1).reshape(-1, 3)
    return points, orient_ccw(points, tris)


def read_mesh(path):
    """``meshio.read(path)``, quietly; a ``ValueError`` where meshio would print and exit."""
    import contextlib
    import io

    import meshio

    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            return meshio.read(path)
    except SystemExit:  # meshio's answer to a file it cannot parse
        raise ValueError(f"meshio cannot read {path}") from None


def file_mesh(path):
    """Triangles of any mesh file meshio reads; unused points are dropped."""
    mesh = read_mesh(path)
    blocks = [cb.data for cb in mesh.cells if cb.type == "triangle"]
    if not blocks:
        raise ValueError(f"{path} has no triangle cells")
    tris = np.concatenate(blocks).astype(np.int64)
    used, inverse = np.unique(tris, return_inverse=True)
    points = np.asarray(mesh.points, dtype=float)[used, :2]
    tris = inverse.reshape(tris.shape)
    return points, orient_ccw(points, tris)
