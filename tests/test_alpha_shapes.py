"""Alpha shapes 1 and 2 against independent computations (scipy's Qhull Delaunay)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import Delaunay
from scipy.spatial.distance import pdist

from pfemkit.strategies import CloudScale
from pfemkit.strategies.alpha_shape_1 import AlphaShape1
from pfemkit.strategies.alpha_shape_2 import AlphaShape2


def _circumradius(p):
    """Circumradius from the circumcentre (solved), not from the abc/4A formula used in pfemkit."""
    a, b, c = p
    m = 2.0 * np.array([b - a, c - a])
    rhs = np.array([b @ b - a @ a, c @ c - a @ a])
    centre = np.linalg.solve(m, rhs)
    return float(np.linalg.norm(centre - a))


def _triples(tris):
    return {tuple(sorted(t)) for t in np.asarray(tris).tolist()}


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(5, 120),
    alpha=st.floats(0.6, 4.0),
    stretch=st.floats(0.2, 5.0),
)
def test_alpha1_keeps_exactly_the_delaunay_triangles_within_alpha_hmin(seed, n, alpha, stretch):
    pts = np.random.default_rng(seed).random((n, 2)) * [1.0, stretch]
    scale = CloudScale.of(pts)
    h_min = pdist(pts).min()
    assert np.isclose(scale.h_min, h_min, rtol=1e-12)
    oracle = {tuple(sorted(s)) for s in Delaunay(pts).simplices.tolist() if _circumradius(pts[s]) <= alpha * h_min}
    shape = AlphaShape1(alpha=alpha).detect(pts, scale)
    assert _triples(shape.triangles) == oracle


def test_alpha1_uses_the_first_steps_hmin():
    pts = _jittered_grid(10, 10, 0.05)
    scale = CloudScale.of(pts)
    squeezed = pts.copy()
    squeezed[1] = squeezed[0] + 1e-6  # two particles come close later in the run
    shape = AlphaShape1(alpha=1.5).detect(squeezed, scale)
    assert len(shape.triangles) > 100  # with h_min recomputed (1e-6) no triangle would survive


def _jittered_grid(nx, ny, jitter, seed=0):
    x, y = np.meshgrid(np.arange(nx, dtype=float), np.arange(ny, dtype=float))
    pts = np.column_stack([x.ravel(), y.ravel()])
    return pts + np.random.default_rng(seed).uniform(-jitter, jitter, pts.shape)


def test_alpha2_finds_the_boundary_of_a_hole():
    pts = _jittered_grid(30, 20, 0.15)
    hole = (9.5, 6.5, 19.5, 12.5)  # x0, y0, x1, y1: removes a 10 x 6 block of particles
    inside = (pts[:, 0] > hole[0]) & (pts[:, 0] < hole[2]) & (pts[:, 1] > hole[1]) & (pts[:, 1] < hole[3])
    pts = pts[~inside]
    shape = AlphaShape2(alpha=1.3).detect(pts, CloudScale.of(pts))
    centroids = pts[shape.triangles].mean(axis=1)
    in_hole = (
        (centroids[:, 0] > hole[0] + 0.5)
        & (centroids[:, 0] < hole[2] - 0.5)
        & (centroids[:, 1] > hole[1] + 0.5)
        & (centroids[:, 1] < hole[3] - 0.5)
    )
    assert not in_hole.any()
    # every particle on the rim of the hole is a boundary particle
    rim = (
        (pts[:, 0] > hole[0] - 1.0)
        & (pts[:, 0] < hole[2] + 1.0)
        & (pts[:, 1] > hole[1] - 1.0)
        & (pts[:, 1] < hole[3] + 1.0)
    )
    assert rim.sum() == 2 * (11 + 7)  # the ring of particles around the 10 x 6 gap
    # the four corner particles of the ring touch the gap only diagonally and may stay inside
    near_x = (pts[:, 0] < hole[0]) | (pts[:, 0] > hole[2])
    near_y = (pts[:, 1] < hole[1]) | (pts[:, 1] > hole[3])
    rim &= ~(near_x & near_y)
    assert rim.sum() == 2 * (10 + 6)
    assert set(np.flatnonzero(rim)) <= set(shape.boundary_nodes.tolist())
    # and the hole's boundary is a closed loop through them: two loop neighbours each
    edges = shape.boundary_edges
    on_rim = rim[edges[:, 0]] & rim[edges[:, 1]]
    degree = np.bincount(edges[on_rim].ravel(), minlength=len(pts))
    assert np.all(degree[rim] == 2)


def test_alpha2_drops_no_interior_element_of_a_convex_uniform_cloud():
    pts = _jittered_grid(25, 15, 0.1, seed=7)
    shape = AlphaShape2(alpha=1.3).detect(pts, CloudScale.of(pts))
    delaunay = Delaunay(pts).simplices
    # particles of the outer ring of the grid (the hull and its slivers)
    i, j = np.divmod(np.arange(len(pts)), 25)
    outer = set(np.flatnonzero((i == 0) | (i == 14) | (j == 0) | (j == 24)).tolist())
    interior = [tuple(sorted(s)) for s in delaunay.tolist() if not (set(s) & outer)]
    kept = _triples(shape.triangles)
    assert set(interior) <= kept
    assert len(np.unique(shape.triangles)) == len(pts)  # no free particle
    p = pts[shape.triangles]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum()
    assert abs(area - 24.0 * 14.0) < 0.01 * 24.0 * 14.0  # the nominal rectangle, up to the jitter


def test_boundary_edges_are_the_edges_of_one_element_in_their_order_and_orientation():
    """Against a count of each undirected edge, on a mesh with holes and particle indices that skip."""
    from collections import Counter

    import triangle

    from pfemkit.mesh.topology import boundary_edges

    rng = np.random.default_rng(3)
    points = rng.random((400, 2))
    tri = triangle.triangulate({"vertices": points})["triangles"]
    tri = tri[rng.random(len(tri)) > 0.15]  # holes, and particles that belong to no element
    tri = np.where(tri % 7 == 0, tri + 10_000, tri)  # indices far apart, as after insertions
    count = Counter(frozenset(e) for t in tri.tolist() for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])))
    every = [e for k in ((0, 1), (1, 2), (2, 0)) for e in tri[:, list(k)].tolist()]
    expected = [e for e in every if count[frozenset(e)] == 1]
    assert boundary_edges(tri).tolist() == expected
    assert boundary_edges(np.zeros((0, 3), dtype=np.int64)).shape == (0, 2)
