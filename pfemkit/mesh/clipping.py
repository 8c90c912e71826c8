"""The part of each triangle that lies inside a convex polygon (Sutherland-Hodgman clipping)."""

import numpy as np

from .topology import polygon_area


def area_inside_convex(
    points: np.ndarray, triangles: np.ndarray, anchors: np.ndarray, normals: np.ndarray
) -> np.ndarray:
    """The area of each triangle inside the convex polygon whose faces pass through ``anchors`` with outward ``normals``.

    Clipping by the half-plane of each face in turn leaves the intersection,
    since the polygon is convex. ``(M,)``.
    """
    out = np.zeros(len(triangles))
    for i, tri in enumerate(np.asarray(triangles, dtype=np.int64)):
        poly = [np.asarray(points[j], dtype=float) for j in tri]
        for a, n in zip(anchors, normals):
            clipped = []
            for k, p in enumerate(poly):
                q = poly[(k + 1) % len(poly)]
                sp, sq = float((p - a) @ n), float((q - a) @ n)  # < 0: inside this face's half-plane
                if sp <= 0.0:
                    clipped.append(p)
                if (sp < 0.0) != (sq < 0.0) and sp != sq:
                    clipped.append(p + (q - p) * (sp / (sp - sq)))
            poly = clipped
            if len(poly) < 3:
                break
        if len(poly) >= 3:
            out[i] = abs(polygon_area(np.array(poly)))
    return out
