"""``edge_contact = "arc"``: the rounded edge measured as its circle, against closed forms and finite differences."""

import math

import numpy as np
import pytest
from conftest import central_differences

import pfemkit
from pfemkit.strategies import CloudScale
from pfemkit.strategies.node_to_surface import NodeToSurface
from pfemkit.tool import RigidTool


def _tool(edge_contact="arc"):
    return RigidTool.from_geometry(
        rake_angle=10.0, clearance_angle=7.0, edge_radius=0.05, depth_of_cut=0.45, edge_x=5.55, top=0.9,
        height=2.7, flank_length=1.0, arc_segments=8, edge_contact=edge_contact,
    )  # fmt: skip


def _centre(tool):
    """The arc's centre from the geometry alone: 0.05 above the lowest point, which is the arc's bottom."""
    return tool.lowest_point + np.array([0.0, 0.05])


def _ring(tool, radius, degrees):
    angles = np.radians(degrees)
    return _centre(tool) + radius * np.column_stack([np.cos(angles), np.sin(angles)]), angles


def test_the_rounded_edge_is_measured_as_its_circle():
    tool = _tool()
    # the arc spans 170 .. 277 degrees seen from its centre (rake 10, clearance 7)
    for radius in (0.06, 0.046):
        pts, angles = _ring(tool, radius, [175.0, 200.0, 230.0, 270.0, 275.0])
        near, curvature = tool.contact_closest(pts)
        np.testing.assert_allclose(near.signed_distance, radius - 0.05, atol=1e-14)
        np.testing.assert_allclose(near.normal, np.column_stack([np.cos(angles), np.sin(angles)]), atol=1e-12)
        np.testing.assert_allclose(curvature, 1.0 / radius, rtol=1e-12)
    # a chord's midpoint is inside the circle by the sagitta r (1 - cos(half the chord's angle))
    v, first = tool.vertices, tool.edge_arc[2]
    c = _centre(tool)
    half = 0.5 * math.acos(np.dot(v[first] - c, v[first + 1] - c) / 0.05**2)
    mid = 0.5 * (v[first] + v[first + 1])
    assert tool.contact_closest(mid[None])[0].signed_distance[0] == pytest.approx(
        -0.05 * (1 - math.cos(half)), abs=1e-15
    )
    assert _tool("chords").contact_closest(mid[None])[0].signed_distance[0] == pytest.approx(0.0, abs=1e-15)


def test_the_arc_normal_is_continuous_where_the_chords_jump():
    tool = _tool()
    pts, _ = _ring(tool, 0.048, np.linspace(160.0, 290.0, 2001))  # beyond both ends of the arc, 0.002 inside
    step = math.radians(130.0 / 2000)
    arc = tool.contact_closest(pts)[0].normal
    chords = _tool("chords").contact_closest(pts)[0].normal
    assert np.max(np.linalg.norm(np.diff(arc, axis=0), axis=1)) < 1.01 * step
    assert np.max(np.linalg.norm(np.diff(chords, axis=0), axis=1)) > 0.1  # several degrees at once


def test_contact_tangent_on_the_arc_matches_finite_differences():
    tool = _tool()
    x_n, _ = _ring(tool, 0.052, [185.0, 220.0, 262.0, 272.0])
    x, _ = _ring(tool, 0.049, [185.5, 220.5, 262.5, 272.5])
    model = NodeToSurface(penalty=10.0)
    step = model.begin_step(tool, x_n, np.arange(4), motion=1.0, scale=CloudScale(0.1, 0.1), modulus=1000.0)
    f, (rows, cols, vals) = step.forces(x)
    jac = np.zeros((8, 8))
    np.add.at(jac, (rows, cols), vals)
    fd = central_differences(lambda y: step.forces(y)[0], x, 1e-8)
    assert np.abs(jac - fd).max() < 1e-6 * np.abs(fd).max()
    # without the normal's turning, -k n n alone, the tangent is off by f_N / rho: the check can tell
    normals = tool.contact_closest(x)[0].normal
    flat = np.zeros((8, 8))
    for i, n in enumerate(normals):
        flat[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = -step.k * np.outer(n, n)
    assert np.abs(flat - fd).max() > 1e-3 * np.abs(fd).max()


def test_pushed_out_points_land_on_the_circle():
    tool = _tool()
    inside, _ = _ring(tool, 0.047, [175.0, 220.0, 260.0, 275.0])
    out = tool.pushed_out(inside)
    np.testing.assert_allclose(np.linalg.norm(out - _centre(tool), axis=1), 0.05, rtol=1e-13)
    assert np.all(tool.contact_closest(out)[0].signed_distance >= -1e-15)


def test_the_slivers_between_chords_and_arc_are_inside_only_for_the_arc():
    """Points between an edge chord and the circle: pushed onto the circle with the arc, left alone with the chords."""
    arc, chords = _tool(), _tool("chords")
    centre, radius, first, last = arc.edge_arc
    a, b = arc.vertices[first : last + 1][:-1], arc.vertices[first : last + 1][1:]
    mid = 0.5 * (a + b) - centre
    chord_depth = np.linalg.norm(mid, axis=1)  # the chords' distance from the centre, below the radius
    sliver = centre + mid / chord_depth[:, None] * (0.5 * (chord_depth + radius))[:, None]
    beyond = centre + mid / chord_depth[:, None] * 1.01 * radius
    deep = np.array([[arc.lowest_point[0] + 0.3, arc.lowest_point[1] + 0.3]])  # in the tool's body, off the circle
    assert not arc.contains(sliver).any() and arc.contains(deep).all()
    assert np.linalg.norm(deep - centre, axis=1)[0] > radius
    points = np.vstack([sliver, beyond, deep])
    out = arc.pushed_out(points)
    np.testing.assert_allclose(np.linalg.norm(out[: len(sliver)] - centre, axis=1), radius, rtol=1e-13)
    np.testing.assert_array_equal(out[len(sliver) : -1], beyond)
    assert arc.contact_closest(out[-1:])[0].signed_distance[0] > -1e-15 and not arc.contains(out[-1:]).any()
    flat = chords.pushed_out(points)
    np.testing.assert_array_equal(flat[:-1], points[:-1])  # outside the chords: contact does not see them
    assert not chords.contains(flat[-1:]).any()


def test_the_scene_key_is_validated():
    base = {
        "name": "t",
        "material": {"model": "j2", "E": 210000.0, "nu": 0.3, "yield_stress": 450.0},
        "domain": {"rectangle": {"origin": [0, 0], "size": [2.0, 0.6]}, "spacing": 0.1},
        "tool": {
            "rake_angle": 10.0,
            "clearance_angle": 7.0,
            "edge_radius": 0.05,
            "depth_of_cut": 0.3,
            "edge_x": 2.05,
            "edge_contact": "arc",
        },  # fmt: skip
        "strategies": {"boundary": "alpha-1", "remesh": "delaunay", "contact": "node-to-surface"},
        "boundary": [{"name": "base", "select": {"y": 0.0}, "velocity": [1.0, 0.0]}],
        "time": {"steps": 1, "t_end": 0.01},
    }
    assert pfemkit.load_scene(base).tool.edge_contact == "arc"
    base["tool"]["edge_contact"] = "smooth"
    with pytest.raises(pfemkit.errors.SceneError, match="tool.edge_contact.*'smooth'.*'chords', 'arc'"):
        pfemkit.load_scene(base)


@pytest.mark.parametrize("friction", [0.0, 0.3])
def test_the_contact_on_some_candidates_gives_their_forces_as_the_whole_step_does(friction):
    """``restricted``: the exact correction's small system evaluates the contact at its working particles alone.

    Each node-to-surface force depends on its own particle's position only, so the forces and
    tangent entries at the kept particles must be the whole step's, to the last bit, wherever
    the other particles are.
    """
    tool = _tool()
    rng = np.random.default_rng(5)
    x_n = _centre(tool) + rng.normal(scale=0.06, size=(40, 2))
    model = NodeToSurface(friction=friction)
    step = model.begin_step(tool, x_n, np.arange(40), motion=0.05, scale=CloudScale(0.02, 0.02), modulus=200.0)
    x = x_n + rng.normal(scale=0.01, size=x_n.shape)
    f_all, (r_all, c_all, v_all) = step.forces(x)
    assert np.count_nonzero(f_all) > 10  # many candidates press
    kept = step.candidates[::3]
    f_some, (r_some, c_some, v_some) = step.restricted(kept).forces(x)
    dofs = np.column_stack([2 * kept, 2 * kept + 1]).ravel()
    np.testing.assert_array_equal(f_some[dofs], f_all[dofs])
    others = np.setdiff1d(np.arange(2 * len(x)), dofs)
    assert not np.any(f_some[others])
    dense = lambda r, c, v: np.add.at(J := np.zeros((80, 80)), (r, c), v) or J  # noqa: E731
    np.testing.assert_array_equal(
        dense(r_some, c_some, v_some)[np.ix_(dofs, dofs)], dense(r_all, c_all, v_all)[np.ix_(dofs, dofs)]
    )
