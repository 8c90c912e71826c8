"""The body keeps its material: what the detectors' ``keep_body`` adds back (an extension of the paper).

An alpha shape judges each Delaunay element of the cloud on its own shape,
with no memory of where the body was. Where the flow stretches the cloud
(the primary shear zone, the chip's face on the rake, the junction of a
fine and a coarse cloud) Delaunay elements of the body get a shape the
criterion refuses, and the next mesh has a crack or a notch where there is
material: alpha-2's spurious holes (the paper's Fig. 5b) and the area it
loses at the chip root. :func:`with_body` gives those elements back.
The *body* is the previous step's mesh at the particles' current positions;
a Delaunay element of the cloud that the detection left out is kept when
it lies in that body (its centroid and its three edge midpoints do) and is
not a sliver flat along an outline (area above :data:`FLAT_SLIVER` of its
longest edge squared). The detection still decides everything outside the
body: a surface that meets another (the chip curling onto the workpiece)
joins only where the alpha test accepts the elements between them.
"""

from __future__ import annotations

import numpy as np

from ..mesh.quality import barycentric
from ..mesh.topology import triangle_areas

FLAT_SLIVER = 1e-3  # area / longest edge^2 below which a left-out element is never kept (height < 0.002 x length)
NEAREST = 16  # elements, by centroid, searched for the one holding a point


class _Locator:
    """Finds the element of a mesh holding a point (:func:`containing_elements`), built once for many queries."""

    def __init__(self, points, triangles):
        from scipy.spatial import cKDTree

        self.corners = np.asarray(points, dtype=float)[triangles]
        self.k = min(NEAREST, len(triangles))
        self.tree = cKDTree(self.corners.mean(axis=1))

    def __call__(self, queries):
        queries = np.asarray(queries, dtype=float).reshape(-1, 2)
        found = np.full(len(queries), -1, dtype=np.int64)
        if len(queries) == 0:
            return found
        near = np.asarray(self.tree.query(queries, k=self.k)[1]).reshape(len(queries), self.k)
        w = barycentric(self.corners[near.ravel()], np.repeat(queries, self.k, axis=0)).reshape(len(queries), self.k, 3)
        with np.errstate(invalid="ignore"):  # a degenerate element has nan weights and holds nothing
            inside = np.all(w >= -1e-12, axis=2)
        hit = inside.any(axis=1)
        found[hit] = near[hit, np.argmax(inside[hit], axis=1)]
        return found


def containing_elements(points, triangles, queries):
    """Index of an element of the mesh ``(points, triangles)`` holding each query; ``-1`` outside it.

    The candidates are the :data:`NEAREST` elements whose centroids are
    nearest the query (a point of a long sliver can be missed, and then
    counts as outside: the body is never grown by a wrong answer).
    """
    if len(triangles) == 0:
        return np.full(len(np.asarray(queries).reshape(-1, 2)), -1, dtype=np.int64)
    return _Locator(points, triangles)(queries)


def kept_in_body(points, candidates, body_points, body_triangles):
    """Which of the triangles ``candidates (M, 3)`` of ``points`` lie in the body: a boolean ``(M,)``.

    ``body_points``, ``body_triangles``: the previous step's mesh at the
    current positions (its nodes need not be ``points``: a coarsened cloud
    is tested against the body it was taken from).
    """
    points = np.asarray(points, dtype=float)
    candidates = np.asarray(candidates, dtype=np.int64).reshape(-1, 3)
    inside = np.zeros(len(candidates), dtype=bool)
    if len(candidates) == 0 or len(body_triangles) == 0:
        return inside
    corners = points[candidates]
    longest = np.linalg.norm(corners[:, [1, 2, 0]] - corners, axis=2).max(axis=1)
    inside = triangle_areas(points, candidates) > FLAT_SLIVER * longest**2
    same = _body_elements(points, candidates, body_points, body_triangles) & inside
    inside &= ~same  # an element of the body itself needs no test (most of them: a remesh changes few)
    locate = _Locator(body_points, body_triangles)
    probes = [corners.mean(axis=1)] + [0.5 * (corners[:, k] + corners[:, (k + 1) % 3]) for k in range(3)]
    for probe in probes:
        inside[inside] = locate(probe[inside]) >= 0
    return inside | same


def _body_elements(points, candidates, body_points, body_triangles):
    """Which ``candidates`` are elements of the body: the same three nodes (at the same positions)."""
    from scipy.spatial import cKDTree

    distance, node = cKDTree(body_points).query(points)
    node = np.where(distance == 0.0, node, -1)
    mapped = node[candidates]
    whole = np.all(mapped >= 0, axis=1)
    n = len(body_points)
    same = np.zeros(len(candidates), dtype=bool)
    same[whole] = np.isin(_keys(mapped[whole], n), _keys(body_triangles, n))
    return same


def _keys(triangles, n):
    """One integer per triangle of ``n`` nodes, the same for its three nodes in any order."""
    t = np.sort(np.asarray(triangles, dtype=np.int64).reshape(-1, 3), axis=1)
    return (t[:, 0] * n + t[:, 1]) * n + t[:, 2]


def with_body(points, triangles, keep, body):
    """``keep`` (a detection's choice among the Delaunay ``triangles``) with the left-out ones in ``body`` added.

    ``body`` is the previous step's mesh ``(points, triangles)``, or ``None``
    (a detection called without one): ``keep`` as it is.
    """
    if body is None:
        return keep
    left_out = np.flatnonzero(~keep)
    keep = keep.copy()
    keep[left_out[kept_in_body(points, triangles[left_out], *body)]] = True
    return keep
