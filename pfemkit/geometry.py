"""Plane polygon helpers used to check and discretise the scene's domain."""

import numpy as np


def _cross(o, a, b):
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _segments_cross(p1, p2, q1, q2):
    """Whether closed segments p1p2 and q1q2 share a point (collinear overlap included)."""
    d1, d2 = _cross(q1, q2, p1), _cross(q1, q2, p2)
    d3, d4 = _cross(p1, p2, q1), _cross(p1, p2, q2)
    if ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0)) and d1 * d2 != 0 and d3 * d4 != 0:
        return True

    def on_segment(a, b, c):
        return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])

    return (
        (d1 == 0 and on_segment(q1, q2, p1))
        or (d2 == 0 and on_segment(q1, q2, p2))
        or (d3 == 0 and on_segment(p1, p2, q1))
        or (d4 == 0 and on_segment(p1, p2, q2))
    )


def first_self_intersection(vertices):
    """Indices ``(i, j)`` of two non-adjacent edges that touch, or ``None``.

    Edge ``i`` joins vertex ``i`` to ``i + 1``. O(n^2), fine for scene polygons.
    """
    v = [tuple(map(float, p)) for p in vertices]
    n = len(v)
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue
            if _segments_cross(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]):
                return i, j
    return None


def distance_to_segment(points, a, b):
    """Distance of each of ``points`` ``(n, 2)`` to the segment ``ab``."""
    points = np.asarray(points, dtype=float)
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    d = b - a
    length2 = float(d @ d)
    if length2 == 0.0:
        return np.linalg.norm(points - a, axis=1)
    t = np.clip((points - a) @ d / length2, 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * d), axis=1)


def subdivide_polygon(vertices, spacing):
    """Insert points on every edge so that no boundary segment exceeds ``spacing``."""
    v = np.asarray(vertices, dtype=float)
    out = []
    for i in range(len(v)):
        a, b = v[i], v[(i + 1) % len(v)]
        pieces = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing - 1e-9)))
        for k in range(pieces):
            out.append(a + (b - a) * k / pieces)
    return np.array(out)
