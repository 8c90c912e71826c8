"""Delaunay triangulations with ``triangle``, and the ``delaunay`` remesher.

:func:`delaunay` triangulates the convex hull of a cloud (what the alpha
shapes start from). :class:`DelaunayRemesher` meshes a detected shape as a
constrained Delaunay triangulation of all particles, with the shape's
boundary edges as segments and every region outside them removed; it adds
no node.
"""

import logging

import numpy as np

from ..mesh.topology import triangle_areas
from .base import Remesher

log = logging.getLogger(__name__)


def delaunay(points):
    """Delaunay triangles ``(M, 3)`` (counter-clockwise) of ``points (N, 2)``.

    Duplicate particles are left out of every triangle.
    """
    import triangle

    if len(points) < 3:
        return np.zeros((0, 3), dtype=np.int64)
    out = triangle.triangulate({"vertices": np.asarray(points, dtype=float)}, "Q")
    tris = np.asarray(out.get("triangles", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    return tris


def circumradii(points, triangles):
    """Circumradius ``abc / 4A`` of every triangle (``inf`` for degenerate ones)."""
    p = points[triangles]
    a = np.linalg.norm(p[:, 1] - p[:, 2], axis=1)
    b = np.linalg.norm(p[:, 2] - p[:, 0], axis=1)
    c = np.linalg.norm(p[:, 0] - p[:, 1], axis=1)
    area = triangle_areas(points, triangles)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = a * b * c / (4.0 * area)
    return np.where(area > 0, r, np.inf)


def shortest_edges(points, triangles):
    """Shortest edge length of every triangle."""
    p = points[triangles]
    lengths = np.linalg.norm(p - np.roll(p, -1, axis=1), axis=2)
    return lengths.min(axis=1)


def _inside_hull(vertices, queries):
    """Whether each query point lies strictly inside the convex hull of ``vertices``."""
    from scipy.spatial import ConvexHull

    eq = ConvexHull(vertices).equations  # rows (nx, ny, c): inside when n . x + c < 0
    size = float(np.ptp(vertices, axis=0).max())
    return np.all(queries @ eq[:, :2].T + eq[:, 2] < -1e-9 * size, axis=1)


class DelaunayRemesher(Remesher):
    """Constrained Delaunay mesh of the shape, by ``triangle`` (registered as ``delaunay``).

    The shape's boundary edges are the segments; a hole seed just outside
    each of them removes every triangle outside the shape. Inside, the mesh
    is the Delaunay triangulation of the particles, so for a shape that is
    itself a set of Delaunay triangles it reproduces the shape up to the
    choice of diagonals among cocircular particles. If ``triangle`` had to
    add a node (a particle lying exactly on a segment of another part of the
    boundary), the shape's own triangles are used instead, with a warning.
    """

    covers_the_shape = True  # the Delaunay triangles inside the shape's boundary, or the shape's own

    def __init__(self):
        pass

    def remesh(self, points, shape):
        """Mesh ``shape`` on ``points``; see the class docstring."""
        import triangle

        if len(shape.triangles) == 0:
            return shape.triangles.copy()
        edges = shape.boundary_edges
        a, b = points[edges[:, 0]], points[edges[:, 1]]
        d = b - a
        # triangles are counter-clockwise, so the outside of a boundary edge is on its right
        outward = np.column_stack([d[:, 1], -d[:, 0]])
        holes = 0.5 * (a + b) + 1e-3 * outward
        used = np.unique(shape.triangles)
        # only the shape's particles take part: free particles must not split segments
        local = np.full(len(points), -1, dtype=np.int64)
        local[used] = np.arange(len(used))
        vertices = np.asarray(points[used], dtype=float)
        # triangle removes everything outside the convex hull by itself, and a hole seed
        # outside the hull makes it crash (segfault, triangle 20230923): keep the inner ones
        holes = holes[_inside_hull(vertices, holes)]
        pslg = {"vertices": vertices, "segments": local[edges]}
        if len(holes):
            pslg["holes"] = holes
        try:
            out = triangle.triangulate(pslg, "pQ")
        except Exception as exc:  # triangle reports failure in several ways
            log.warning("constrained Delaunay failed (%s); using the detected triangles", exc)
            return shape.triangles.copy()
        tris = np.asarray(out.get("triangles", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
        if len(out["vertices"]) != len(used) or len(tris) == 0:
            log.warning("constrained Delaunay changed the node set; using the detected triangles")
            return shape.triangles.copy()
        return used[tris]
