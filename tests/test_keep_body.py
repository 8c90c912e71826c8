"""The detectors' ``keep_body``: the body keeps its material where the alpha test would crack it."""

from types import SimpleNamespace

import numpy as np
import pytest

from pfemkit.loop.mesh_step import detected_mesh
from pfemkit.mesh.topology import boundary_edges, triangle_areas
from pfemkit.strategies import CloudScale
from pfemkit.strategies.alpha_shape_1 import AlphaShape1
from pfemkit.strategies.alpha_shape_2 import AlphaShape2
from pfemkit.strategies.base import BoundaryDetector, Shape
from pfemkit.strategies.keep_body import containing_elements, kept_in_body


def _grid(nx, ny, stretch_from=None, stretch=0.0):
    """A unit grid ``nx x ny`` and its mesh (two triangles a cell); columns from ``stretch_from`` shifted by ``stretch``."""
    x, y = np.meshgrid(np.arange(nx, dtype=float), np.arange(ny, dtype=float))
    pts = np.column_stack([x.ravel(), y.ravel()])
    if stretch_from is not None:
        pts[pts[:, 0] >= stretch_from, 0] += stretch
    cells = [
        (j * nx + i, j * nx + i + 1, (j + 1) * nx + i + 1, (j + 1) * nx + i)
        for j in range(ny - 1)
        for i in range(nx - 1)
    ]
    tris = np.array([t for a, b, c, d in cells for t in ((a, b, c), (a, c, d))])
    return pts, tris


def test_containing_elements_finds_the_holder_and_nothing_outside():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    tris = np.array([[0, 1, 2], [0, 2, 3]])
    found = containing_elements(pts, tris, [[0.9, 0.1], [0.1, 0.9], [1.5, 0.5], [-0.1, -0.1]])
    assert found.tolist() == [0, 1, -1, -1]


def test_a_stretched_band_cracks_alpha2_and_keep_body_closes_it():
    # columns from x = 3 moved 2 to the right: the cells between x = 2 and 5 are 3 x 1, alpha_e = sqrt(10) / 2 = 1.58
    pts, body = _grid(6, 4, stretch_from=3, stretch=2.0)
    scale = CloudScale.of(pts)
    body_area = triangle_areas(pts, body).sum()
    assert body_area == pytest.approx(2 * 3 + 3 * 3 + 2 * 3)

    paper = AlphaShape2(alpha=1.3).detect(pts, scale)
    assert triangle_areas(pts, paper.triangles).sum() == pytest.approx(body_area - 9.0)  # the band is dropped

    kept = AlphaShape2(alpha=1.3, keep_body=True).detect(pts, scale, body=(pts, body))
    assert triangle_areas(pts, kept.triangles).sum() == pytest.approx(body_area, rel=1e-12)
    assert len(boundary_edges(kept.triangles)) == len(boundary_edges(body))  # one outline, no crack
    # called without a body, keep_body is the paper's detection
    alone = AlphaShape2(alpha=1.3, keep_body=True).detect(pts, scale)
    assert np.array_equal(alone.triangles, paper.triangles)


def test_keep_body_adds_nothing_outside_the_body():
    # an L: the grid without its top-right block; the convex hull's elements across the notch are not the body's
    pts, tris = _grid(5, 5)
    out_of_l = (pts[:, 0] > 2) & (pts[:, 1] > 2)
    index = np.cumsum(~out_of_l) - 1
    in_l = ~np.any(out_of_l[tris], axis=1)
    l_pts, l_tris = pts[~out_of_l], index[tris[in_l]]
    scale = CloudScale.of(l_pts)
    everything = AlphaShape1(alpha=100.0).detect(l_pts, scale)  # the whole hull: the notch is bridged
    assert triangle_areas(l_pts, everything.triangles).sum() > triangle_areas(l_pts, l_tris).sum() + 1.0
    strict = AlphaShape1(alpha=0.5, keep_body=True)  # keeps no element of its own: what it gives is the body's
    shape = strict.detect(l_pts, scale, body=(l_pts, l_tris))
    assert triangle_areas(l_pts, shape.triangles).sum() == pytest.approx(triangle_areas(l_pts, l_tris).sum(), rel=1e-12)


def test_a_coarsened_cloud_is_tested_against_the_body_it_left():
    # the body's middle particle removed: the elements round the gap lie in the body, so they are kept
    pts, body = _grid(3, 3)
    cloud = np.delete(pts, 4, axis=0)
    every = np.array([[0, 1, 2], [0, 2, 3]])  # two triangles of the four corners of the square (indices in `cloud`)
    corners = cloud[[0, 2, 7, 5]]
    inside = kept_in_body(corners, every, pts, body)
    assert inside.all()
    assert not kept_in_body(corners + [5.0, 0.0], every, pts, body).any()


def test_slivers_flat_along_an_outline_are_never_kept():
    pts = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 1e-4]])
    body = (np.array([[-1.0, -1.0], [3.0, -1.0], [1.0, 2.0]]), np.array([[0, 1, 2]]))
    assert not kept_in_body(pts, np.array([[0, 1, 2]]), *body).any()


class _Recording(BoundaryDetector):
    def __init__(self, keep_body):
        self.keep_body = keep_body
        self.calls = []

    def detect(self, points, scale, **extra):
        self.calls.append(extra)
        return Shape(np.array([[0, 1, 2]]))


@pytest.mark.parametrize("keeps", [True, False])
def test_the_loop_gives_the_body_only_to_a_detector_that_keeps_it(keeps):
    detector = _Recording(keeps)
    parts = SimpleNamespace(
        boundary=detector, scale=None, remesh=SimpleNamespace(remesh=lambda x, shape: shape.triangles), scene=None
    )
    x = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    body = (x, np.array([[0, 1, 2]]))
    detected_mesh(parts, x, body)
    assert detector.calls == ([{"body": body}] if keeps else [{}])


def test_an_element_of_the_body_itself_is_recognised_in_a_renumbered_cloud():
    pts, body = _grid(4, 3)
    order = np.random.default_rng(3).permutation(len(pts))
    cloud = pts[order]  # the same particles, numbered differently
    back = np.argsort(order)
    same_nodes = back[body[:5]]
    moved = back[np.array([[0, 1, 4], [1, 2, 5]])]  # the other diagonals: in the body, not its elements
    assert kept_in_body(cloud, same_nodes, pts, body).all()
    assert bool(kept_in_body(cloud, moved, pts, body).all())  # still in the body, found by the point test
    shifted = cloud + [0.0, 10.0]
    assert not kept_in_body(shifted, same_nodes, pts, body).any()
