"""The mechanisms that make PFEM and A-PFEM what they are, each against an oracle written here.

* the paper's bad-element rule at the tool (§2.2), against a geometric check of its own;
* A-PFEM's insertion threshold mu against the *initial* area of an element, bracketed;
* alpha-2's distortion index (eq. 1) from Qhull's Delaunay triangulation, computed anew;
* the state transfer by increments: exact where nothing changed, bounded by the elements';
  the volume ratio as a density, which keeps the mesh's mass ``sum A_e / Je_e`` to round-off.
"""

import os

import numpy as np
import pytest
from conftest import block_scene
from hypothesis import given, settings
from hypothesis import strategies as st

import pfemkit
from pfemkit.mesh.generate import structured_mesh
from pfemkit.particles import Particles
from pfemkit.strategies import CloudScale, StepMesh
from pfemkit.strategies.alpha_shape_2 import AlphaShape2, distortion_indices
from pfemkit.strategies.gauss_point import GaussPointInsertion
from pfemkit.tool import RigidTool
from pfemkit.transfer import JE, carried_state, element_to_particles, increments_to_particles, state_to_elements

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def _square_tool():
    return RigidTool(SQUARE, rake_angle=None, clearance_angle=None, edge_radius=0.0, depth_of_cut=None)


# -- the bad-element rule ------------------------------------------------------------------------


def _distance_to_square(p):
    """Signed distance to the unit square (negative inside), computed directly."""
    d = np.maximum(np.abs(p - 0.5) - 0.5, 0.0)
    outside = np.linalg.norm(d, axis=1)
    inside = np.minimum.reduce([p[:, 0], p[:, 1], 1 - p[:, 0], 1 - p[:, 1]])
    return np.where(outside > 0, outside, -inside)


def test_an_element_spanning_the_tool_corner_is_dropped_and_its_neighbours_kept():
    tool = _square_tool()
    points = np.array([[0.0, 0.2], [0.2, 0.0], [-0.05, -0.05], [-0.3, 0.1], [0.1, -0.3]])
    triangles = np.array([[0, 2, 1], [0, 3, 2], [1, 2, 4]])  # the corner's element, and one outside on each side
    np.testing.assert_array_equal(tool.overlapping_elements(points, triangles, 1e-9), [True, False, False])


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-0.3, 1.3), st.floats(-0.3, 1.3)).map(list) | st.sampled_from([[0.0, 0.3], [0.7, 0.0]]),
        min_size=3,
        max_size=3,
    )
)
def test_the_bad_element_rule_matches_its_definition(corners):
    """Two nodes within the tolerance of the outline (or inside) and the centroid inside: bad."""
    tool = _square_tool()
    pts = np.array(corners, dtype=float)
    tolerance = 0.02
    on = _distance_to_square(pts) <= tolerance
    centroid = pts.mean(axis=0)
    centroid_inside = bool(np.all((centroid > 0.0) & (centroid < 1.0)))
    expected = on.sum() >= 2 and centroid_inside
    assert bool(tool.overlapping_elements(pts, np.array([[0, 1, 2]]), tolerance)[0]) == expected


def test_a_cutting_run_drops_bad_elements_and_writes_none():
    scene = pfemkit.load_scene(
        os.path.join(os.path.dirname(__file__), "..", "examples", "cutting_pfem_alpha1.toml"),
        ["time.steps=30", "time.t_end=0.3", "output.vtk=false"],
    )
    result = pfemkit.simulate(scene)
    dropped = result.history["n_dropped_elements"]
    assert dropped.sum() > 0  # the rounded edge makes the paper's bad elements in a cut
    tool = scene.tool
    x, tri = result.particles.x, result.triangles
    on = np.abs(tool.closest(x).signed_distance) <= 0.1 * CloudScale.of(scene.domain.points).h_mean
    bad = (on[tri].sum(axis=1) >= 2) & tool.contains(x[tri].mean(axis=1))
    assert not bad.any()  # no element of the last mesh is one


# -- A-PFEM's insertion rule -----------------------------------------------------------------------


def _grown_mesh(start_ratio, end_ratios):
    """Unit-cell grid whose elements start at ``start_ratio`` and end at ``end_ratios`` x their initial area."""
    pts, tri = structured_mesh([(0, 0), (3, 0), (3, 3), (0, 3)], 3, 3)
    particles = Particles.at_rest(pts, tri)  # reference (initial) area 0.5 everywhere
    reference = 0.5
    m = len(tri)
    ends = np.resize(np.asarray(end_ratios, dtype=float), m)
    state = np.zeros((m, 6))
    mesh = StepMesh(
        pts,
        pts,
        tri,
        np.full(m, start_ratio * reference),
        ends * reference,
        state,
        np.zeros(0, int),
        CloudScale.of(pts),
    )
    return particles, mesh, ends


@pytest.mark.parametrize("start_ratio", [1.0, 1.02, 0.97])
def test_insertion_compares_with_the_initial_area_not_the_steps_start(start_ratio):
    particles, mesh, ends = _grown_mesh(start_ratio, [1.0299, 1.0301, 1.02, 1.05])
    refiner = GaussPointInsertion(mu=1.03, min_distance=0.0)
    grown = refiner.grown(particles, mesh)
    np.testing.assert_array_equal(np.sort(grown), np.flatnonzero(ends > 1.03))
    assert set(np.flatnonzero(ends == 1.0299)).isdisjoint(grown)


def test_the_cap_keeps_the_elements_that_grew_most():
    ratios = np.array([1.031, 1.2, 1.05, 1.1, 1.04, 1.3, 1.0, 1.035])
    particles, mesh, ends = _grown_mesh(1.0, ratios)
    refined = GaussPointInsertion(mu=1.03, min_distance=0.0, max_particles=len(particles) + 3).refine(particles, mesh)
    largest = np.argsort(-ends, kind="stable")[:3]
    expected = particles.x[mesh.triangles[largest]].mean(axis=1)
    got = refined.x[len(particles) :]
    assert len(got) == 3
    np.testing.assert_allclose(np.sort(got, axis=0), np.sort(expected, axis=0), atol=1e-14)


# -- alpha-2, eq. (1) --------------------------------------------------------------------------------


def _eq1_from_qhull(points):
    """``{sorted triangle: alpha_e}`` by eq. (1) over Qhull's Delaunay triangulation, written out here."""
    from scipy.spatial import Delaunay

    simplices = Delaunay(points).simplices
    p = points[simplices]
    edges = np.stack([np.linalg.norm(p[:, i] - p[:, (i + 1) % 3], axis=1) for i in range(3)], axis=1)
    h_e = edges.min(axis=1)
    around = {}
    for e, tri in enumerate(simplices):
        for node in tri:
            around.setdefault(int(node), []).append(h_e[e])
    h_n = {node: sum(v) / len(v) for node, v in around.items()}
    out = {}
    for e, tri in enumerate(simplices):
        a, b, c = sorted(edges[e], reverse=True)
        # Heron's formula in Kahan's stable order (slivers at the hull would lose digits otherwise)
        area = 0.25 * np.sqrt(max((a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c)), 0.0))
        r_e = a * b * c / (4.0 * area)
        h_ave = sum(h_n[int(n)] for n in tri) / 3.0
        out[tuple(sorted(int(n) for n in tri))] = r_e / h_ave
    return out


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(12, 60), spread=st.floats(0.05, 0.45))
def test_alpha2_distortion_index_is_equation_1(seed, n, spread):
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(n)))
    grid = np.array([[i, j] for i in range(side) for j in range(side)], dtype=float)
    points = grid + rng.uniform(-spread, spread, grid.shape)  # non-uniform: mean and median differ
    from pfemkit.strategies.delaunay import delaunay

    triangles = delaunay(points)
    oracle = _eq1_from_qhull(points)
    keys = [tuple(sorted(t)) for t in triangles.tolist()]
    if set(keys) != set(oracle):  # cocircular quadruples: the two triangulations may differ
        return
    ours = distortion_indices(points, triangles)
    expected = np.array([oracle[k] for k in keys])
    # the area of a sliver is ill-conditioned in its coordinates: relative error ~ eps alpha_e^2
    np.testing.assert_array_less(np.abs(ours - expected), 1e-12 * expected * np.maximum(1.0, expected**2))
    kept = AlphaShape2(alpha=1.0).detect(points, CloudScale.of(points)).triangles
    assert {tuple(sorted(t)) for t in kept.tolist()} == {k for k, v in oracle.items() if v <= 1.0}


# -- the state transfer ---------------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6), uniform=st.booleans())
def test_transfer_of_increments_is_exact_for_a_uniform_change_and_bounded_otherwise(seed, uniform):
    rng = np.random.default_rng(seed)
    pts, tri = structured_mesh([(0, 0), (1, 0), (1, 1), (0, 1)], 4, 3)
    pts = pts + rng.uniform(-0.03, 0.03, pts.shape)
    areas = np.abs(rng.uniform(0.5, 1.5, len(tri)))
    increments = np.full((len(tri), 2), 0.7) if uniform else rng.normal(size=(len(tri), 2))
    got = increments_to_particles(tri, areas, increments, len(pts))
    if uniform:
        np.testing.assert_allclose(got, 0.7, rtol=1e-14)
    for node in range(len(pts)):
        mine = np.flatnonzero((tri == node).any(axis=1))
        expected = (areas[mine, None] * increments[mine]).sum(axis=0) / areas[mine].sum()
        np.testing.assert_allclose(got[node], expected, rtol=1e-12, atol=1e-14)  # the area-weighted mean


def _mass(points, tri, nodal_je):
    """sum_e A_e / Je_e with Je_e the harmonic mean of the corners' (the density 1/Je averaged)."""
    a, b, c = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    area = 0.5 * np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    return float(sum(area[e] * np.mean([1.0 / nodal_je[k] for k in tri[e]]) for e in range(len(tri))))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_the_state_transfer_keeps_the_mass_of_the_mesh_to_round_off(seed):
    """A step's elements hold mass A_e / Je_e at its end; the particles' carried Je give that mass back on the mesh."""
    rng = np.random.default_rng(seed)
    pts, tri = structured_mesh([(0, 0), (1, 0), (1, 1), (0, 1)], 5, 4)
    nodal = np.tile([1.0, 1.0, 1.0, 0.0, 1.0, 0.0], (len(pts), 1))
    nodal[:, JE] = rng.uniform(0.95, 1.05, len(pts))
    nodal[:, 5] = rng.uniform(0.0, 0.3, len(pts))
    start = state_to_elements(tri, nodal)
    np.testing.assert_allclose(1.0 / start[:, JE], (1.0 / nodal[tri, JE]).mean(axis=1), rtol=1e-15)
    moved = pts + rng.uniform(-0.02, 0.02, pts.shape)  # the step's deformation: areas and Je change together
    a, b, c = moved[tri[:, 0]], moved[tri[:, 1]], moved[tri[:, 2]]
    end_area = 0.5 * np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    end = start.copy()
    end[:, JE] = start[:, JE] * rng.uniform(0.97, 1.03, len(tri))
    end[:, 5] += rng.uniform(0.0, 0.1, len(tri))
    carried = carried_state(tri, end_area, nodal, start, end)
    element_mass = float((end_area / end[:, JE]).sum())
    assert _mass(moved, tri, carried[:, JE]) == pytest.approx(element_mass, rel=1e-13)
    # the other columns are the increments' area-weighted mean, as before
    np.testing.assert_allclose(
        carried[:, 5] - nodal[:, 5], increments_to_particles(tri, end_area, end - start, len(pts))[:, 5], atol=1e-15
    )
    # Je carried as itself (arithmetic means both ways) would not keep it: 1/Je is convex, so where Je
    # varies the averaging takes mass away (Jensen's inequality)
    plain_start = nodal[tri, JE].mean(axis=1)
    plain_end = plain_start * end[:, JE] / start[:, JE]
    plain = nodal[:, JE] + increments_to_particles(tri, end_area, (plain_end - plain_start)[:, None], len(pts))[:, 0]
    lost = float((end_area / plain_end).sum()) - float((end_area / plain[tri].mean(axis=1)).sum())
    assert lost > 1e-6 * element_mass


def test_the_output_s_nodal_values_are_the_area_weighted_mean_of_the_elements_around():
    """What VTK and the nodal pressure show: each particle's mean of its elements' values, by area, written out."""
    rng = np.random.default_rng(11)
    pts, tri = structured_mesh([(0, 0), (2, 0), (2, 1), (0, 1)], 5, 3)
    areas = rng.uniform(0.2, 1.0, len(tri))
    values = rng.normal(size=(len(tri), 3))
    got = element_to_particles(tri, areas, values, len(pts) + 1)  # one particle in no element
    assert got.shape == (len(pts) + 1, 3)
    for node in range(len(pts)):
        around = [e for e in range(len(tri)) if node in tri[e]]
        expected = sum(areas[e] * values[e] for e in around) / sum(areas[e] for e in around)
        np.testing.assert_allclose(got[node], expected, rtol=1e-13)
    np.testing.assert_array_equal(got[-1], 0.0)


def test_a_step_without_plastic_flow_leaves_a_nonuniform_state_exactly_as_it_was(steel):
    """Transfer by increments: a particle's alpha changes only where the material flowed."""
    from pfemkit.loop.parts import Parts
    from pfemkit.loop.solve_step import solve_step

    scene = pfemkit.load_scene(block_scene(steel, steps=1, top=-1e-5))  # far below yield: elastic
    parts = Parts.of(scene)
    particles = parts.initial_particles()
    alpha = np.random.default_rng(3).uniform(0.0, 0.5, len(particles))
    state = particles.state.copy()
    state[:, 5] = alpha
    outcome = solve_step(parts, particles.updated(state=state), scene.domain.triangles, 0.0, 1.0)
    np.testing.assert_array_equal(outcome.particles.alpha, alpha)  # a transfer of totals would smooth it
    # while the elastic state did change, by the step's increments
    assert np.abs(outcome.particles.state[:, 1] - state[:, 1]).max() > 1e-9


def test_the_bad_element_rule_at_its_edges():
    tool = _square_tool()
    # a node exactly at the tolerance counts as on the outline (within it): <=, not <
    points = np.array([[-0.25, 0.5], [0.5, -0.25], [0.25, 0.25]])  # two at distance 0.25, centroid inside
    assert tool.overlapping_elements(points, np.array([[0, 1, 2]]), 0.25).tolist() == [True]
    assert tool.overlapping_elements(points, np.array([[0, 1, 2]]), 0.2499).tolist() == [False]
    empty = tool.overlapping_elements(points, np.zeros((0, 3), dtype=np.int64), 0.25)
    assert empty.shape == (0,) and empty.dtype == bool


def test_eq1_with_a_particle_no_triangle_uses():
    """A particle in no triangle (a duplicate the triangulation left out) changes no index."""
    from pfemkit.strategies.delaunay import delaunay

    rng = np.random.default_rng(7)
    points = rng.random((30, 2))
    triangles = delaunay(points)
    with_unused = np.vstack([points, points[:1]])  # the last particle: in no triangle
    oracle = _eq1_from_qhull(points)
    got = distortion_indices(with_unused, triangles)
    keys = [tuple(sorted(t)) for t in triangles.tolist()]
    expected = np.array([oracle[k] for k in keys])
    np.testing.assert_array_less(np.abs(got - expected), 1e-12 * expected * np.maximum(1.0, expected**2))


def test_eq1_where_a_particle_is_in_one_element_only():
    """A 2 x 1 rectangle cut by a diagonal: the corners off it belong to one element, whose shortest edge is their h."""
    points = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]])
    triangles = np.array([[0, 1, 2], [0, 2, 3]])
    # every particle's h is 1 (corners 1 and 3: their one element's shortest edge; 0 and 2: the mean of 1 and 1),
    # and both elements are right triangles of hypotenuse sqrt(5): r_e = sqrt(5) / 2
    np.testing.assert_allclose(distortion_indices(points, triangles), [5**0.5 / 2] * 2, rtol=1e-14)


def test_insertion_uses_each_elements_own_initial_area_and_is_strict():
    pts, tri = structured_mesh([(0, 0), (3, 0), (3, 3), (0, 3)], 3, 3)
    particles = Particles.at_rest(pts, tri)
    reference = np.linspace(0.3, 0.8, len(pts))  # every particle a different reference area
    particles = particles.updated(reference_area=reference)
    own = reference[tri].mean(axis=1)
    m = len(tri)
    ends = own * np.resize([1.02, 1.04, 1.03], m)
    ends[2::3] = own[2::3] * 1.03  # exactly mu: "larger than mu times", so not inserted
    mesh = StepMesh(pts, pts, tri, own, ends, np.zeros((m, 6)), np.zeros(0, int), CloudScale.of(pts))
    grown = GaussPointInsertion(mu=1.03, min_distance=0.0).grown(particles, mesh)
    np.testing.assert_array_equal(np.sort(grown), np.flatnonzero(ends / own > 1.03))
    assert set(range(2, m, 3)).isdisjoint(grown)


def test_a_particle_in_no_element_gets_no_increment():
    tri = np.array([[0, 1, 2]])
    got = increments_to_particles(tri, np.array([0.5]), np.array([[2.0, -1.0]]), 4)
    np.testing.assert_array_equal(got, [[2.0, -1.0], [2.0, -1.0], [2.0, -1.0], [0.0, 0.0]])


# -- the tool's geometry, against the unit square's closed forms ---------------------------------------


def test_closest_points_of_the_unit_square():
    tool = _square_tool()
    cases = [  # point, signed distance, closest point, outward normal
        ([0.5, 1.2], 0.2, [0.5, 1.0], [0.0, 1.0]),  # above the top face
        ([1.3, 1.4], 0.5, [1.0, 1.0], [0.6, 0.8]),  # beyond the corner: the normal points from it
        ([0.5, 0.9], -0.1, [0.5, 1.0], [0.0, 1.0]),  # inside, nearest the top face
        ([-0.2, 0.3], 0.2, [0.0, 0.3], [-1.0, 0.0]),
        ([0.25, 0.0], 0.0, [0.25, 0.0], [0.0, -1.0]),  # on the bottom face
    ]
    near = tool.closest(np.array([c[0] for c in cases]))
    np.testing.assert_allclose(near.signed_distance, [c[1] for c in cases], atol=1e-15)
    np.testing.assert_allclose(near.point, [c[2] for c in cases], atol=1e-15)
    np.testing.assert_allclose(near.normal, [c[3] for c in cases], atol=1e-15)
    np.testing.assert_array_equal(
        tool.contains(np.array([[0.5, 0.5], [0.5, 1.0], [1.0, 1.0], [2.0, 0.5]])), [True, False, False, False]
    )  # fmt: skip  (the outline itself is not inside)


def test_pushed_out_puts_particles_on_the_outline_plus_the_clearance():
    tool = _square_tool()
    points = np.array([[0.5, 0.9], [0.05, 0.5], [2.0, 2.0]])
    out = tool.pushed_out(points, clearance=0.01)
    np.testing.assert_allclose(out, [[0.5, 1.01], [-0.01, 0.5], [2.0, 2.0]], atol=1e-15)
    assert np.array_equal(tool.pushed_out(points[2:]), points[2:])  # outside: untouched


def test_a_tool_outline_is_checked_and_keeps_its_geometry():
    with pytest.raises(ValueError, match="^tool outline has a zero-length edge$"):
        RigidTool(
            [[0, 0], [1, 0], [1, 0], [0, 1]], rake_angle=None, clearance_angle=None, edge_radius=0, depth_of_cut=None
        )
    with pytest.raises(ValueError, match="^tool outline is not convex and counter-clockwise$"):
        RigidTool(
            [[0, 0], [1, 0], [0.2, 0.2], [0, 1]],
            rake_angle=None,
            clearance_angle=None,
            edge_radius=0,
            depth_of_cut=None,
        )
    # a vertex on a straight face (cross product 0) is convex enough
    RigidTool(
        [[0, 0], [0.5, 0], [1, 0], [0, 1]], rake_angle=None, clearance_angle=None, edge_radius=0, depth_of_cut=None
    )
    tool = RigidTool.from_geometry(
        rake_angle=10.0, clearance_angle=7.0, edge_radius=0.05, depth_of_cut=0.45, edge_x=5.55, top=0.9,
        height=2.7, flank_length=1.35,
    )  # fmt: skip
    assert (tool.rake_angle, tool.clearance_angle, tool.edge_radius, tool.depth_of_cut) == (10.0, 7.0, 0.05, 0.45)
    np.testing.assert_allclose(tool.lowest_point, [5.55, 0.45], atol=1e-15)
    # the rounded edge: its arc vertices lie on the circle of radius 0.05 tangent to both faces
    g, c = np.radians(10.0), np.radians(7.0)
    wedge = np.pi / 2 - g - c
    bisector = np.array([np.sin(g) + np.cos(c), np.cos(g) + np.sin(c)])
    bisector /= np.linalg.norm(bisector)
    centre = tool.lowest_point + np.array([0.0, 0.05])
    arc = np.abs(np.linalg.norm(tool.vertices - centre, axis=1) - 0.05) < 1e-12
    assert arc.sum() >= 9  # 8 segments and the lowest point
    tip = centre - 0.05 / np.sin(wedge / 2) * bisector
    rake_top = tool.vertices[np.argmax(tool.vertices[:, 1] - 1e-9 * tool.vertices[:, 0])]
    np.testing.assert_allclose(np.arctan2(rake_top[0] - tip[0], rake_top[1] - tip[1]), g, atol=1e-12)
