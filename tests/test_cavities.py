"""Enclosed cavities of an alpha shape (``fill_cavities``): constructed cases and a flood-fill oracle."""

from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import Delaunay
from test_mechanisms import _eq1_from_qhull

from pfemkit.mesh.quality import spurious_holes
from pfemkit.mesh.topology import triangle_areas
from pfemkit.strategies import CloudScale
from pfemkit.strategies.alpha_shape_1 import AlphaShape1
from pfemkit.strategies.alpha_shape_2 import AlphaShape2
from pfemkit.strategies.cavities import enclosed_cavities
from pfemkit.strategies.delaunay import delaunay


@pytest.fixture(scope="module")
def grid():
    """A 7 x 7 particle grid of unit spacing (72 right triangles of area 1/2)."""
    x, y = np.meshgrid(np.arange(7.0), np.arange(7.0))
    pts = np.column_stack([x.ravel(), y.ravel()])
    tris = delaunay(pts)
    return pts, tris, pts[tris].mean(axis=1)


def _triples(tris):
    return {tuple(sorted(t)) for t in np.asarray(tris).tolist()}


def _in_cell(centroids, i, j):
    return (np.floor(centroids[:, 0]) == i) & (np.floor(centroids[:, 1]) == j)


def test_an_interior_cavity_is_filled_up_to_its_area(grid):
    pts, tris, c = grid
    keep = ~_in_cell(c, 2, 3)  # both triangles of one interior cell: a cavity of area 1
    assert np.array_equal(enclosed_cavities(pts, tris, keep, max_area=1.0), ~keep)
    assert not enclosed_cavities(pts, tris, keep, max_area=0.99).any()
    assert not enclosed_cavities(pts, tris, keep, max_area=0.0).any()  # off


def test_only_the_small_one_of_two_cavities_is_filled(grid):
    pts, tris, c = grid
    small = _in_cell(c, 1, 1)  # area 1
    large = _in_cell(c, 3, 3) | _in_cell(c, 4, 3) | _in_cell(c, 3, 4) | _in_cell(c, 4, 4)  # area 4
    filled = enclosed_cavities(pts, tris, ~(small | large), max_area=2.0)
    assert np.array_equal(filled, small)


def test_a_gap_that_reaches_the_hull_is_not_a_cavity(grid):
    pts, tris, c = grid
    # a channel of dropped cells from the middle to the left side of the grid
    channel = _in_cell(c, 0, 3) | _in_cell(c, 1, 3) | _in_cell(c, 2, 3)
    assert not enclosed_cavities(pts, tris, ~channel, max_area=100.0).any()
    # one triangle with an edge on the hull
    edge = np.flatnonzero(_in_cell(c, 0, 0))[:1]
    keep = np.ones(len(tris), dtype=bool)
    keep[edge] = False
    assert not enclosed_cavities(pts, tris, keep, max_area=100.0).any()


def _oracle_cavities(pts, simplices, neighbors, keep, max_area):
    """Flood fill over Qhull's neighbour table: dropped groups that no hull edge reaches."""
    dropped = ~keep
    label = np.full(len(simplices), -1)
    filled = np.zeros(len(simplices), dtype=bool)
    areas = triangle_areas(pts, simplices)
    for seed in np.flatnonzero(dropped):
        if label[seed] >= 0:
            continue
        group, queue, open_to_hull = [], deque([seed]), False
        label[seed] = seed
        while queue:
            t = queue.popleft()
            group.append(t)
            for nb in neighbors[t]:
                if nb < 0:
                    open_to_hull = True
                elif dropped[nb] and label[nb] < 0:
                    label[nb] = seed
                    queue.append(nb)
        if not open_to_hull and areas[group].sum() <= max_area:
            filled[group] = True
    return filled


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(8, 150), alpha=st.floats(0.5, 1.5), limit=st.floats(0.0, 3.0))
def test_alpha2_fills_exactly_the_cavities_a_flood_fill_finds(seed, n, alpha, limit):
    pts = np.random.default_rng(seed).random((n, 2))
    scale = CloudScale.of(pts)
    qhull = Delaunay(pts)
    # eq. (1) computed in the test, from Qhull, not by the code under test
    index = _eq1_from_qhull(pts)
    keep = np.array([index[tuple(sorted(t))] <= alpha for t in qhull.simplices.tolist()])
    oracle = keep | _oracle_cavities(pts, qhull.simplices, qhull.neighbors, keep, limit * scale.h_mean**2)
    expected = {tuple(sorted(s)) for s in qhull.simplices[oracle].tolist()}
    shape = AlphaShape2(alpha=alpha, fill_cavities=limit).detect(pts, scale)
    assert _triples(shape.triangles) == expected


def test_filling_removes_the_holes_of_a_jittered_cloud():
    """Alpha-2 tight enough to open holes inside a jittered grid; filling closes every one."""
    rng = np.random.default_rng(3)
    x, y = np.meshgrid(np.arange(20.0), np.arange(12.0))
    pts = np.column_stack([x.ravel(), y.ravel()]) + rng.uniform(-0.3, 0.3, (240, 2))
    scale = CloudScale.of(pts)
    plain = AlphaShape2(alpha=0.9).detect(pts, scale)
    filled = AlphaShape2(alpha=0.9, fill_cavities=50.0).detect(pts, scale)
    assert spurious_holes(pts, plain.triangles).count > 0
    assert spurious_holes(pts, filled.triangles).count == 0
    assert _triples(plain.triangles) < _triples(filled.triangles)
    # alpha-1 the same way: a radius limit (0.75) below the jittered grid's larger circumradii
    alpha1 = 0.75 / scale.h_min
    plain1 = AlphaShape1(alpha=alpha1).detect(pts, scale)
    filled1 = AlphaShape1(alpha=alpha1, fill_cavities=50.0).detect(pts, scale)
    assert spurious_holes(pts, plain1.triangles).count > 0
    assert spurious_holes(pts, filled1.triangles).count == 0


@pytest.mark.parametrize("value", [-1.0, float("nan"), "big", True])
def test_fill_cavities_must_be_a_non_negative_number(value):
    with pytest.raises(ValueError, match="fill_cavities"):
        AlphaShape2(fill_cavities=value)
