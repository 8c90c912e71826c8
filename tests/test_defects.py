"""Mesh-defect measures on constructed meshes."""

import numpy as np
import pytest
import triangle

from pfemkit.mesh.generate import structured_mesh
from pfemkit.studies.defects import boundary_loops, loop_area, poor_element_share, roughness, spurious_holes


def _polygon_mesh(poly):
    """Constrained Delaunay of a polygon's own vertices: its boundary is exactly the polygon."""
    n = len(poly)
    seg = np.column_stack([np.arange(n), np.roll(np.arange(n), -1)])
    out = triangle.triangulate({"vertices": poly, "segments": seg}, "pQ")
    return out["vertices"], out["triangles"]


def test_a_hole_is_found_with_its_area():
    pts, tri = structured_mesh([(0, 0), (6, 0), (6, 4), (0, 4)], 6, 4)
    assert len(boundary_loops(tri)) == 1 and loop_area(pts, boundary_loops(tri)[0]) == pytest.approx(24.0)
    assert spurious_holes(pts, tri).count == 0
    centroids = pts[tri].mean(axis=1)
    cut = (centroids[:, 0] > 2) & (centroids[:, 0] < 4) & (centroids[:, 1] > 1) & (centroids[:, 1] < 2)
    holes = spurious_holes(pts, tri[~cut])
    assert holes.count == 1 and holes.total_area == pytest.approx(2.0)
    assert spurious_holes(pts, tri[~cut], min_area=2.5).count == 0


def test_roughness_zero_on_straight_edges_h_over_r_on_a_circle_and_4a_over_h_on_a_sawtooth():
    pts, tri = structured_mesh([(0, 0), (6, 0), (6, 4), (0, 4)], 12, 8)
    corner_mask = np.zeros(len(pts), dtype=bool)
    for c in ([0, 0], [6, 0], [6, 4], [0, 4]):
        corner_mask |= np.all(np.isclose(pts, c), axis=1)
    assert corner_mask.sum() == 4 and roughness(pts, tri, exclude=corner_mask) == pytest.approx(0.0, abs=1e-12)

    n, radius = 64, 1.0
    theta = 2 * np.pi * np.arange(n) / n
    circle = radius * np.column_stack([np.cos(theta), np.sin(theta)])
    h = 2 * radius * np.sin(np.pi / n)
    p, t = _polygon_mesh(circle)
    assert roughness(p, t) == pytest.approx(h / radius, rel=0.01)

    a = 0.1 * h
    saw = circle * (1 + a * (-1.0) ** np.arange(n))[:, None]
    p, t = _polygon_mesh(saw)
    assert roughness(p, t) == pytest.approx(np.hypot(4 * a, h * h / radius) / h, rel=0.05)


def test_poor_element_share():
    pts, tri = structured_mesh([(0, 0), (4, 0), (4, 4), (0, 4)], 4, 4)
    assert poor_element_share(pts, tri) == 0.0  # 45-45-90
    flat = pts * [1.0, 0.3]  # smallest angle atan(0.3) = 16.7 degrees
    assert poor_element_share(flat, tri) == 1.0
    assert poor_element_share(flat, tri, threshold=16.0) == 0.0
