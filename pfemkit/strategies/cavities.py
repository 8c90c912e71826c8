"""Enclosed cavities of an alpha shape: dropped triangles that kept ones surround.

An alpha shape drops every Delaunay triangle that fails its test, inside
the body as well as outside. A dropped sliver in the shear zone becomes a
hole in the mesh: the material there vanishes and its two sides become free
surfaces (the spurious holes of the paper's Fig. 5b). The dropped triangles
split into connected groups (two are connected when they share an edge).
A group that reaches the convex hull is outside the body. A group that does
not is a cavity, closed on every side by kept triangles. An opt-in
extension of the paper's detection (``fill_cavities`` of the alpha shapes)
keeps the triangles of every cavity whose area is below a limit, so that
small cavities are not holes, while a large one (a gap the chip has
enclosed) stays open.
"""

import numpy as np

from ..mesh.topology import edge_keys, triangle_areas


def enclosed_cavities(points, triangles, keep, *, max_area):
    """Mask of the dropped triangles (``~keep``) that form cavities of area ``<= max_area``.

    ``triangles (M, 3)`` is a Delaunay triangulation of the convex hull of
    ``points``; ``keep (M,)`` marks the triangles of the shape.
    """
    m = len(triangles)
    filled = np.zeros(m, dtype=bool)
    if max_area <= 0.0 or keep.all() or m == 0:
        return filled
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    edges = np.sort(triangles[:, [[0, 1], [1, 2], [2, 0]]], axis=2).reshape(-1, 2)
    owner = np.repeat(np.arange(m), 3)
    _, edge_id, uses = np.unique(edge_keys(edges), return_inverse=True, return_counts=True)
    by_edge = owner[np.argsort(edge_id, kind="stable")]
    start = np.concatenate([[0], np.cumsum(uses)[:-1]])
    first, last = by_edge[start], by_edge[start + uses - 1]  # the two triangles of an edge (one on the hull)
    dropped = ~keep
    outside = m  # one extra node: everything beyond the convex hull
    shared = (uses == 2) & dropped[first] & dropped[last]
    on_hull = (uses == 1) & dropped[first]
    rows = np.concatenate([first[shared], first[on_hull]])
    cols = np.concatenate([last[shared], np.full(np.count_nonzero(on_hull), outside)])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(m + 1, m + 1))
    _, label = connected_components(graph, directed=False)
    group = label[:m]
    cavity = dropped & (group != label[outside])
    if not cavity.any():
        return filled
    area = np.bincount(group[cavity], weights=triangle_areas(points, triangles)[cavity], minlength=label.max() + 1)
    small = area <= max_area
    filled[cavity] = small[group[cavity]]
    return filled
