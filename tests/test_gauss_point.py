"""The A-PFEM gauss-point refiner on constructed meshes."""

import numpy as np
import pytest

from pfemkit.mesh.generate import structured_mesh
from pfemkit.particles import Particles
from pfemkit.strategies import CloudScale, StepMesh
from pfemkit.strategies.gauss_point import GaussPointInsertion


def _areas(x, tri):
    p = x[tri]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def _step(stretch):
    """A 4 x 4 grid of unit cells whose particles then move by ``x -> stretch x``."""
    pts, tri = structured_mesh([(0, 0), (4, 0), (4, 4), (0, 4)], 4, 4)
    before = Particles.at_rest(pts, tri)
    x1 = pts * [stretch, 1.0]
    after = before.updated(x=x1, v=np.tile([0.3, -0.1], (len(pts), 1)), pressure=np.arange(len(pts), dtype=float))
    state = np.column_stack([np.arange(len(tri), dtype=float)] * 6)  # distinct per element
    mesh = StepMesh(pts, x1, tri, _areas(pts, tri), _areas(x1, tri), state, np.zeros(0, int), CloudScale.of(pts))
    return after, mesh


def test_no_insertion_below_mu():
    after, mesh = _step(1.02)
    assert GaussPointInsertion(mu=1.03).refine(after, mesh) is after


def test_every_grown_element_gets_its_gauss_point_with_its_state():
    after, mesh = _step(1.05)
    new = GaussPointInsertion(mu=1.03).refine(after, mesh)
    n, m = len(after), len(mesh.triangles)
    assert len(new) == n + m  # the right triangles' centroids are 0.47 h from a corner: all admitted
    assert np.array_equal(new.ids[:n], after.ids) and np.array_equal(new.ids[n:], np.arange(n, n + m))
    order = np.lexsort(new.x[n:].T[::-1])
    expected = after.x[mesh.triangles].mean(axis=1)
    np.testing.assert_allclose(new.x[n:][order], expected[np.lexsort(expected.T[::-1])], atol=1e-14)
    # internal variables are the Gauss point's; kinematics and pressure are interpolated
    element = new.state[n:, 0].astype(int)
    np.testing.assert_allclose(new.x[n:], after.x[mesh.triangles[element]].mean(axis=1), atol=1e-14)
    np.testing.assert_allclose(new.state[n:], mesh.element_state[element])
    np.testing.assert_allclose(new.pressure[n:], after.pressure[mesh.triangles[element]].mean(axis=1))
    np.testing.assert_allclose(new.v[n:], np.tile([0.3, -0.1], (m, 1)))
    np.testing.assert_allclose(new.reference_area[n:], 0.5)  # inherited, so refinement does not cascade


def test_minimum_distance_and_cap():
    after, mesh = _step(1.05)
    tri0 = mesh.triangles[0]
    crowded = after.appended(
        X0=after.X0[tri0].mean(axis=0, keepdims=True),
        x=after.x[tri0].mean(axis=0, keepdims=True) + 0.05,  # an existing particle near element 0's centroid
        v=np.zeros((1, 2)),
        state=after.state[:1],
        pressure=np.zeros(1),
        reference_area=np.full(1, 0.5),
    )
    new = GaussPointInsertion(mu=1.03).refine(crowded, mesh)
    assert len(new) == len(crowded) + len(mesh.triangles) - 1
    capped = GaussPointInsertion(mu=1.03, max_particles=len(after) + 5).refine(after, mesh)
    assert len(capped) == len(after) + 5


def _wedge_step():
    """One triangle that a downward wedge (tip at the origin) pokes into; its nodes are all outside."""
    from pfemkit.tool import RigidTool

    tool = RigidTool(
        [[0.0, 0.0], [1.0, 1.0], [-1.0, 1.0]], rake_angle=0, clearance_angle=0, edge_radius=0, depth_of_cut=0
    )
    pts = np.array([[-0.5, 0.3], [0.5, 0.3], [0.0, -0.5]])
    tri = np.array([[2, 1, 0]])
    before = Particles.at_rest(pts, tri)
    velocity = pts @ np.array([[0.2, -0.1], [0.4, 0.3]]) + [1.0, 2.0]  # linear: P1 interpolation is exact
    after = before.updated(v=velocity, pressure=pts[:, 0] + 3.0 * pts[:, 1])
    areas = _areas(pts, tri)
    state = np.arange(6, dtype=float)[None, :] + 10.0
    mesh = StepMesh(pts, pts, tri, areas, areas, state, np.arange(3), CloudScale.of(pts), tool=tool)
    return after, mesh


def test_tool_vertex_inside_an_element_gets_a_particle_on_the_outline():
    after, mesh = _wedge_step()
    assert mesh.tool.intruded_elements(after.x, mesh.triangles).tolist() == [True]
    assert GaussPointInsertion(mu=1.03).refine(after, mesh) is after  # not grown, at_tool off: nothing
    new = GaussPointInsertion(mu=1.03, at_tool=True).refine(after, mesh)
    assert len(new) == 4
    # the Gauss point (0, 1/30) projects on the face y = x at (1/60, 1/60); the particle sits 0.01 h
    # outside it along the face normal (1, -1)/sqrt(2), with h = sqrt(2 * 0.4) from the element's area
    h = np.sqrt(0.8)
    expected = np.array([1.0, 1.0]) / 60.0 + 0.01 * h * np.array([1.0, -1.0]) / np.sqrt(2.0)
    np.testing.assert_allclose(new.x[3], expected, atol=1e-14)
    assert not mesh.tool.contains(new.x[3:])[0]
    np.testing.assert_allclose(new.state[3], mesh.element_state[0])
    np.testing.assert_allclose(new.v[3], expected @ np.array([[0.2, -0.1], [0.4, 0.3]]) + [1.0, 2.0], atol=1e-14)
    np.testing.assert_allclose(new.pressure[3], expected[0] + 3.0 * expected[1], atol=1e-14)
    np.testing.assert_allclose(new.reference_area[3], 0.4)
    # the nearest node is 0.57 h away: a clearance above that blocks the insertion
    assert GaussPointInsertion(mu=1.03, at_tool=True, tool_min_distance=0.6).refine(after, mesh) is after


def test_tool_insertion_needs_a_tool_vertex_inside():
    after, mesh = _wedge_step()
    lowered = after.updated(x=after.x + [0.0, 0.6])  # the tip is now below the triangle
    view = StepMesh(
        lowered.x,
        lowered.x,
        mesh.triangles,
        mesh.areas_start,
        mesh.areas_end,
        mesh.element_state,
        mesh.boundary_nodes,
        mesh.scale,
        tool=mesh.tool,
    )
    assert mesh.tool.intruded_elements(lowered.x, mesh.triangles).tolist() == [False]
    assert GaussPointInsertion(mu=1.03, at_tool=True).refine(lowered, view) is lowered
    no_tool = StepMesh(
        *[
            getattr(mesh, f)
            for f in (
                "points_start",
                "points_end",
                "triangles",
                "areas_start",
                "areas_end",
                "element_state",
                "boundary_nodes",
                "scale",
            )
        ]
    )
    assert GaussPointInsertion(mu=1.03, at_tool=True).refine(after, no_tool) is after


@pytest.mark.parametrize(
    "bad",
    [
        {"mu": 1.0},
        {"min_distance": -0.1},
        {"max_particles": 0},
        {"mu": float("nan")},
        {"at_tool": "yes"},
        {"tool_min_distance": 2.0},
    ],
)
def test_options_are_validated(bad):
    with pytest.raises(ValueError):
        GaussPointInsertion(**bad)


def test_none_returns_the_same_cloud():
    from pfemkit.strategies.no_refinement import NoRefinement

    after, mesh = _step(1.05)
    assert NoRefinement().refine(after, mesh) is after
