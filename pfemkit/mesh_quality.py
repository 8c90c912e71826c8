"""Element quality measures of a triangle mesh."""

import numpy as np


def triangle_areas(points, triangles):
    """Unsigned areas ``(M,)`` of the triangles."""
    p = points[triangles]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    return 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def interior_angles(points, triangles):
    """Interior angles ``(M, 3)`` in degrees; angle ``k`` sits at corner ``k``."""
    p = points[triangles]
    angles = np.empty((len(triangles), 3))
    for k in range(3):
        a = p[:, (k + 1) % 3] - p[:, k]
        b = p[:, (k + 2) % 3] - p[:, k]
        cos = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        angles[:, k] = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return angles


def min_angle(points, triangles):
    """Smallest interior angle of the mesh in degrees (``nan`` for an empty mesh)."""
    if len(triangles) == 0:
        return float("nan")
    return float(interior_angles(points, triangles).min())
