"""The delaunay remesher: it reproduces a Delaunay shape, and survives triangle's hull-hole crash."""

import os
import subprocess
import sys

import numpy as np
import pytest

from pfemkit.strategies import CloudScale
from pfemkit.strategies.alpha_shape_2 import AlphaShape2
from pfemkit.strategies.delaunay import DelaunayRemesher

DATA = os.path.join(os.path.dirname(__file__), "data", "remesh_hull_holes.npz")


def test_remesh_reproduces_a_shape_with_a_hole_and_ignores_free_particles(caplog):
    rng = np.random.default_rng(5)
    x, y = np.meshgrid(np.arange(30.0), np.arange(20.0))
    pts = np.column_stack([x.ravel(), y.ravel()]) + rng.uniform(-0.15, 0.15, (600, 2))
    hole = (pts[:, 0] > 9.5) & (pts[:, 0] < 19.5) & (pts[:, 1] > 6.5) & (pts[:, 1] < 12.5)
    pts = np.vstack([pts[~hole], [[14.5, 9.5], [40.0, 40.0]]])  # a free particle in the hole, one far away
    shape = AlphaShape2(alpha=1.3).detect(pts, CloudScale.of(pts))
    assert len(pts) - 2 not in shape.triangles and len(pts) - 1 not in shape.triangles
    with caplog.at_level("DEBUG", logger="pfemkit.strategies.delaunay"):
        mesh = DelaunayRemesher().remesh(pts, shape)
    assert not caplog.records  # triangle meshed it: the fallback to the shape's own triangles was not taken
    assert {tuple(sorted(t)) for t in mesh.tolist()} == {tuple(sorted(t)) for t in shape.triangles.tolist()}
    p = pts[mesh]
    signed = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (
        p[:, 2, 0] - p[:, 0, 0]
    )
    assert np.all(signed > 0)  # counter-clockwise


def test_hole_seeds_outside_the_hull_no_longer_reach_triangle():
    """A real step's input that made triangle 20230923 segfault: seeds outside the hull are dropped."""
    code = f"""
import numpy as np, triangle
from pfemkit.strategies.delaunay import _inside_hull
z = np.load({DATA!r})
holes = z["holes"][_inside_hull(z["vertices"], z["holes"])]
out = triangle.triangulate({{"vertices": z["vertices"], "segments": z["segments"], "holes": holes}}, "pQ")
print(len(out["triangles"]), len(out["vertices"]))
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr  # a crash gives -11
    n_tri, n_vert = map(int, done.stdout.split())
    assert n_vert == 695 and n_tri > 1200


def test_when_triangle_fails_the_shapes_own_triangles_are_used_with_a_warning(monkeypatch, caplog):
    import triangle

    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    shape = AlphaShape2(alpha=1.3).detect(pts, CloudScale.of(pts))

    def broken(*args, **kwargs):
        raise RuntimeError("no memory")

    monkeypatch.setattr(triangle, "triangulate", broken)
    with caplog.at_level("WARNING", logger="pfemkit.strategies.delaunay"):
        mesh = DelaunayRemesher().remesh(pts, shape)
    assert np.array_equal(mesh, shape.triangles) and mesh is not shape.triangles
    assert [r.getMessage() for r in caplog.records] == [
        "constrained Delaunay failed (no memory); using the detected triangles"
    ]
    empty = AlphaShape2(alpha=1.3).detect(pts[:2], CloudScale.of(pts[:2]))
    assert DelaunayRemesher().remesh(pts[:2], empty).shape == (0, 3)


def test_the_remesh_covers_the_shape_on_a_grid_of_cocircular_particles():
    """``covers_the_shape``: on a regular grid (every square's four corners on one circle, so the diagonals
    are triangle's to choose) with a notch cut out, the mesh has the shape's area to round-off."""
    from pfemkit.mesh.topology import triangle_areas
    from pfemkit.strategies.alpha_shape_1 import AlphaShape1

    x, y = np.meshgrid(np.arange(25.0), np.arange(12.0))
    pts = np.column_stack([x.ravel(), y.ravel()])
    pts = pts[~((pts[:, 0] > 8.5) & (pts[:, 0] < 13.5) & (pts[:, 1] > 6.5))]  # a notch from the top
    shape = AlphaShape1(alpha=1.3).detect(pts, CloudScale.of(pts))
    mesh = DelaunayRemesher().remesh(pts, shape)
    assert DelaunayRemesher.covers_the_shape
    area = triangle_areas(pts, shape.triangles).sum()
    # the notch takes the 6 x 5 squares that lost a corner; at its two bottom corners the half-squares
    # whose three corners remain stay (circumradius 0.71 < 1.3)
    assert area == pytest.approx(24.0 * 11.0 - 6.0 * 5.0 + 2 * 0.5, rel=1e-12)
    assert triangle_areas(pts, mesh).sum() == pytest.approx(area, rel=1e-13)
