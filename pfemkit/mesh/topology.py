"""Topology and signed measures of triangle meshes and polygons: the one place for them.

Every area in pfemkit comes from :func:`signed_areas` (triangles) or
:func:`polygon_area` (closed loops); both are complex-safe (the complex-step
tangent differentiates through them).
"""

from __future__ import annotations

import numpy as np


def signed_areas(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Signed areas ``(M,)`` of ``triangles`` over ``points``; positive when counter-clockwise."""
    p = points[triangles]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def triangle_areas(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Unsigned areas ``(M,)`` of the triangles."""
    return np.abs(signed_areas(points, triangles))


def polygon_area(vertices) -> float:
    """Shoelace signed area of a closed polygon ``(V, 2)``; positive for counter-clockwise order."""
    x, y = np.asarray(vertices, dtype=float).T
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def orient_ccw(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """``triangles`` with every element counter-clockwise (a new array)."""
    t = triangles.copy()
    flip = signed_areas(points, triangles) < 0
    t[flip, 1], t[flip, 2] = triangles[flip, 2], triangles[flip, 1]
    return t


def edge_keys(edges: np.ndarray) -> np.ndarray:
    """One int64 per undirected edge of ``edges (k, 2)``: equal for ``a b`` and ``b a``, ordered as the sorted rows."""
    edges = np.asarray(edges)
    n = np.int64(edges.max()) + 1 if edges.size else np.int64(1)
    return np.minimum(edges[:, 0], edges[:, 1]).astype(np.int64) * n + np.maximum(edges[:, 0], edges[:, 1])


def boundary_edges(triangles: np.ndarray) -> np.ndarray:
    """Boundary edges ``(m, 2)`` oriented with the material on their left.

    For counter-clockwise triangles, each edge ``a -> b`` used by only one
    element has the interior on its left and outward normal ``(dy, -dx)``.
    """
    e = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    if len(e) == 0:
        return e.reshape(0, 2)
    # one integer per undirected edge: a 1-D unique, several times faster than np.unique(axis=0)'s rows
    _, inverse, counts = np.unique(edge_keys(e), return_inverse=True, return_counts=True)
    return e[counts[inverse] == 1]


def boundary_nodes(triangles: np.ndarray) -> np.ndarray:
    """Sorted indices of the particles on the mesh's boundary."""
    return np.unique(boundary_edges(triangles))


def boundary_loops(triangles: np.ndarray) -> list[np.ndarray]:
    """Closed boundary loops as arrays of particle indices (the first not repeated).

    The outer boundary runs counter-clockwise, holes clockwise.
    """
    edges = boundary_edges(triangles)
    outgoing: dict[int, list[int]] = {}
    for k, (a, _) in enumerate(edges.tolist()):
        outgoing.setdefault(a, []).append(k)
    used = np.zeros(len(edges), dtype=bool)
    loops = []
    for start in range(len(edges)):
        if used[start]:
            continue
        loop, k = [], start
        while not used[k]:
            used[k] = True
            a, b = edges[k]
            loop.append(a)
            nxt = [j for j in outgoing.get(b, []) if not used[j]]
            if not nxt:
                break
            k = nxt[0]  # at a vertex shared by two loops either continuation closes a loop
        loops.append(np.asarray(loop, dtype=np.int64))
    return loops


def loop_area(points: np.ndarray, loop: np.ndarray) -> float:
    """Signed area of a boundary loop (positive counter-clockwise)."""
    return polygon_area(points[loop])
