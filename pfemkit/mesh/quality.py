"""Element quality and topology measures of a triangle mesh."""

from dataclasses import dataclass

import numpy as np

from .topology import boundary_loops, loop_area

HOLE_MIN_AREA = 0.05
"""A hole loop counts as a spurious hole above this area, in units of the cloud spacing squared."""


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


def barycentric(corners, points):
    """P1 (barycentric) coordinates ``(m, 3)`` of ``points (m, 2)`` in triangles ``corners (m, 3, 2)``.

    ``nan`` for a degenerate (zero-area) triangle; outside a triangle some are negative.
    """
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    d = points - corners[:, 0]
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        l1 = np.where(det != 0, (d[:, 0] * e2[:, 1] - d[:, 1] * e2[:, 0]) / det, np.nan)
        l2 = np.where(det != 0, (e1[:, 0] * d[:, 1] - e1[:, 1] * d[:, 0]) / det, np.nan)
    return np.column_stack([1.0 - l1 - l2, l1, l2])


@dataclass(frozen=True)
class Holes:
    """Spurious holes of a mesh: their count and areas."""

    count: int
    areas: tuple

    @property
    def total_area(self):
        """Summed hole area."""
        return float(sum(self.areas))


def spurious_holes(points, triangles, *, min_area=0.0):
    """Hole loops (clockwise) of the mesh with an area above ``min_area``."""
    areas = [-loop_area(points, lp) for lp in boundary_loops(triangles)]
    holes = tuple(a for a in areas if a > min_area)
    return Holes(len(holes), holes)
