"""The ``size-field`` refiner: Gauss-point insertion against a size field fine at the cutting edge."""

import numpy as np
import pytest

from pfemkit.mesh.topology import boundary_nodes, triangle_areas
from pfemkit.particles import Particles
from pfemkit.plugins import build, spec
from pfemkit.strategies.base import CloudScale, StepMesh
from pfemkit.strategies.delaunay import delaunay
from pfemkit.strategies.size_field import SizeFieldInsertion
from pfemkit.tool import RigidTool

SPACING = 0.05
TOOL = RigidTool.from_geometry(
    rake_angle=10, clearance_angle=7, edge_radius=0.05, depth_of_cut=0.1, edge_x=1.06, top=0.5, height=0.6,
    flank_length=0.3,
)  # fmt: skip


def grid():
    g, h = np.linspace(0.0, 1.0, 21), np.linspace(0.0, 0.5, 11)
    x = np.array([[a, b] for b in h for a in g])
    return Particles.at_rest(x, delaunay(x))


def static_view(particles, tool=TOOL):
    tri = delaunay(particles.x)
    area = triangle_areas(particles.x, tri)
    state = particles.state[tri].mean(axis=1)
    return StepMesh(
        particles.x, particles.x, tri, area, area, state, boundary_nodes(tri), CloudScale.of(particles.x), tool
    )


def test_the_measure_is_the_field_where_it_is_finer_than_the_cloud():
    p = grid()
    view = static_view(p)
    refiner = SizeFieldInsertion(edge_size=0.0125, grading=0.5)
    got = refiner.element_reference(p, view)
    # by hand: the distance of each centroid from the edge's circle, the field, the cloud's own area
    centre, radius = TOOL.edge_arc[0], TOOL.edge_arc[1]
    c = p.x[view.triangles].mean(axis=1)
    d = np.maximum(np.hypot(c[:, 0] - centre[0], c[:, 1] - centre[1]) - radius, 0.0)
    own = SPACING**2 / 2  # every element of the grid is a right triangle with legs of the spacing
    np.testing.assert_allclose(got, np.minimum(own, 0.5 * (0.0125 + 0.5 * d) ** 2), rtol=1e-12)
    assert (got < own * (1 - 1e-9)).sum() > 0 and np.isclose(got, own, rtol=1e-12).sum() > len(got) / 2
    # relative to the cloud: edge_fraction 0.25 of a 0.05 element is the same 0.0125
    relative = SizeFieldInsertion(edge_fraction=0.25, grading=0.5).element_reference(p, view)
    np.testing.assert_allclose(relative, got, rtol=1e-12)
    # no tool, no edge: the paper's measure
    np.testing.assert_allclose(refiner.element_reference(p, static_view(p, tool=None)), own, rtol=1e-12)


def test_repeated_insertion_meets_the_field_and_leaves_the_bulk_alone():
    p = grid()
    refiner = SizeFieldInsertion(edge_size=0.0125, grading=0.5)
    for _ in range(8):
        p = refiner.refine(p, static_view(p))
    view = static_view(p)
    ratio = view.areas_end / refiner.element_reference(p, view)
    assert ratio.max() <= refiner.mu  # every element within mu of the field
    inserted = p.x[21 * 11 :]
    assert len(inserted) > 5
    # only where the field asks for less than the cloud's 0.05: within (0.05 - 0.0125) / 0.5 of the edge,
    # plus the reach of an element's centroid
    centre, radius = TOOL.edge_arc[0], TOOL.edge_arc[1]
    d = np.hypot(*(inserted - centre).T) - radius
    assert d.max() < 0.075 + SPACING


def test_options_are_checked():
    with pytest.raises(ValueError, match="exactly one of edge_size"):
        SizeFieldInsertion()
    with pytest.raises(ValueError, match="exactly one of edge_size"):
        SizeFieldInsertion(edge_size=0.01, edge_fraction=0.5)
    with pytest.raises(ValueError, match="edge_fraction must be in"):
        SizeFieldInsertion(edge_fraction=1.5)
    with pytest.raises(ValueError, match="grading"):
        SizeFieldInsertion(edge_size=0.01, grading=0.0)
    assert isinstance(
        build(spec("refine", {"kind": "size-field", "edge_size": 0.01}, "strategies.refine")), SizeFieldInsertion
    )


@pytest.mark.parametrize(
    "options, message",
    [
        ({"edge_size": 0.0}, "edge_size must be > 0, got 0.0"),
        ({"edge_fraction": 0.0}, "edge_fraction must be > 0, got 0.0"),
        ({"edge_fraction": 1.0 + 1e-12}, f"edge_fraction must be in (0, 1], got {1.0 + 1e-12!r}"),
        ({"edge_size": 0.01, "grading": -1.0}, "grading must be > 0, got -1.0"),
        ({"edge_size": 0.01, "coarsen_below": -0.5}, "coarsen_below must be >= 0, got -0.5"),
        ({"edge_size": 0.01, "coarsen_below": 1.0}, "coarsen_below must be in [0, 1) (0: never coarsen), got 1.0"),
        ({}, "give exactly one of edge_size (mm) and edge_fraction (of the element size)"),
        ({"edge_size": 0.01, "bulk": "no"}, "bulk must be true or false, got 'no'"),
        ({"edge_size": 0.01, "coarsen_beyond": 1}, "coarsen_beyond must be true or false, got 1"),
        ({"edge_size": 0.01, "rake_length": -0.1}, "rake_length must be >= 0, got -0.1"),
    ],
)
def test_each_bad_option_is_named_with_its_value(options, message):
    import re

    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        SizeFieldInsertion(**options)


def test_the_options_bounds_and_defaults():
    assert SizeFieldInsertion(edge_fraction=1.0).edge_fraction == 1.0  # (0, 1]: one is allowed
    assert SizeFieldInsertion(edge_size=0.01, coarsen_below=0.0).coarsen_below == 0.0  # [0, 1): zero is allowed
    defaults = vars(SizeFieldInsertion(edge_size=0.01))
    assert defaults == {"mu": 1.03, "min_distance": 0.4, "max_particles": None, "at_tool": False,
                        "tool_min_distance": 0.25, "edge_size": 0.01, "edge_fraction": None, "grading": 0.5,
                        "coarsen_below": 0.5, "bulk": True, "coarsen_beyond": False, "rake_length": 0.0}  # fmt: skip
    # the paper's options reach the insertion it extends
    given = {"mu": 1.2, "min_distance": 0.3, "max_particles": 900, "at_tool": True, "tool_min_distance": 0.1}
    assert vars(SizeFieldInsertion(edge_size=0.01, **given)).items() >= given.items()


def test_without_a_rounded_edge_the_distance_is_to_the_tool_s_lowest_point():
    sharp = RigidTool.from_geometry(
        rake_angle=10, clearance_angle=7, edge_radius=0.0, depth_of_cut=0.1, edge_x=1.06, top=0.5, height=0.6,
        flank_length=0.3,
    )  # fmt: skip
    assert sharp.edge_arc is None
    points = np.array([[0.2, 0.1], [1.06, 0.4], [0.9, 0.45], [1.5, -0.2]])
    low = sharp.lowest_point
    expected = [np.hypot(x - low[0], y - low[1]) for x, y in points]
    np.testing.assert_allclose(SizeFieldInsertion(edge_size=0.01).edge_distance(points, sharp), expected, rtol=1e-14)


def test_with_rake_length_the_distance_is_also_to_the_rake_face_up_to_that_length():
    """Points beside the rake face, 0.02 mm off it into the chip: their distance is 0.02 up to
    ``rake_length`` along the face, then the distance to the band's end; the edge's circle still counts."""
    _, base, up = TOOL.rake_face
    out = np.array([-up[1], up[0]])  # the face's normal pointing away from the tool (towards the chip)
    assert TOOL.closest((base + 0.3 * up + 0.02 * out)[None]).signed_distance[0] == pytest.approx(0.02, rel=1e-9)
    along = np.array([0.1, 0.3, 0.4, 0.55])
    points = base + along[:, None] * up + 0.02 * out
    edge_only = SizeFieldInsertion(edge_size=0.0125).edge_distance(points, TOOL)
    banded = SizeFieldInsertion(edge_size=0.0125, rake_length=0.3).edge_distance(points, TOOL)
    centre, radius = TOOL.edge_arc[0], TOOL.edge_arc[1]
    np.testing.assert_allclose(edge_only, np.linalg.norm(points - centre, axis=1) - radius, rtol=1e-12)
    expected = np.minimum(edge_only, [0.02, 0.02, np.hypot(0.1, 0.02), np.hypot(0.25, 0.02)])
    np.testing.assert_allclose(banded, expected, rtol=1e-12)
    assert banded[1] < 0.1 * edge_only[1]  # 0.3 mm up the face the edge alone is far
    refiner = SizeFieldInsertion(edge_size=0.0125, grading=0.5, rake_length=0.3)
    size = refiner.size_at(points, np.full(4, 0.0887), TOOL)
    np.testing.assert_allclose(size, np.minimum(0.0887, 0.0125 + 0.5 * expected), rtol=1e-12)


def test_rake_length_with_a_polygon_tool_is_refused_by_the_scene():
    import pfemkit
    from pfemkit.errors import SceneError

    scene = {
        "name": "band",
        "material": {"model": "neo-hookean", "E": 1000.0, "nu": 0.3},
        "domain": {"rectangle": {"origin": [0.0, 0.0], "size": [2.0, 1.0]}, "divisions": [20, 10]},
        "boundary": [{"name": "base", "select": {"y": 0.0}, "displacement": [0.01, 0.0]}],
        "tool": {"polygon": [[2.1, 0.8], [2.6, 0.8], [2.6, 1.5], [2.1, 1.5]]},
        "strategies": {
            "boundary": "alpha-1",
            "refine": {"kind": "size-field", "edge_size": 0.02, "rake_length": 0.5},
        },
    }
    with pytest.raises(
        SceneError,
        match=r"^scene key 'strategies\.refine\.rake_length': refiner 'size-field': rake_length = 0\.5 needs a tool",
    ):
        pfemkit.load_scene(scene)
    scene["strategies"]["refine"]["rake_length"] = 0.0
    assert pfemkit.load_scene(scene).strategies["refine"].options["rake_length"] == 0.0


def crowded():
    """The grid with particles inserted by hand: a tight cluster in the bulk, one on the boundary."""
    p = grid()
    extra = np.array([[0.31, 0.21], [0.318, 0.216], [0.322, 0.206], [0.61, 0.26], [0.525, 0.0]])
    state = np.tile(p.state[0], (len(extra), 1))
    state[:, 5] = [0.1, 0.2, 0.3, 0.4, 0.5]  # a plastic strain to follow
    return p.appended(
        X0=extra, x=extra, v=np.zeros_like(extra), state=state, pressure=np.zeros(len(extra)),
        reference_area=np.full(len(extra), SPACING**2 / 2),
    )  # fmt: skip


def cloud_view(p, tool=None, triangles=None):
    """What coarsening receives: the cloud's mesh (its Delaunay triangulation unless given), the grid's 231 initial."""
    from pfemkit.strategies.base import CloudMesh

    tri = delaunay(p.x) if triangles is None else triangles
    return CloudMesh(p.x, tri, boundary_nodes(tri), CloudScale.of(p.x), 21 * 11, tool)


def test_coarsening_removes_crowded_inserted_particles_only():
    p = crowded()
    n0 = 21 * 11
    view = cloud_view(p)
    kept = SizeFieldInsertion(edge_size=0.0125).coarsen(p, view)
    removed = sorted(set(p.ids) - set(kept.ids))
    # independently (Qhull's neighbours): the inserted interior particles whose mean neighbour distance is
    # under half the size 0.05; they are neighbours of each other, so one goes per call, the most crowded
    from scipy.spatial import Delaunay

    indptr, indices = Delaunay(p.x).vertex_neighbor_vertices
    mean = np.array(
        [np.linalg.norm(p.x[indices[indptr[k] : indptr[k + 1]]] - p.x[k], axis=1).mean() for k in range(len(p.x))]
    )
    crowd = [k for k in range(n0, n0 + 4) if mean[k] < 0.025]
    assert crowd and n0 + 3 not in crowd  # the one at (0.61, 0.26) has room
    assert removed == [crowd[int(np.argmin(mean[crowd]))]]
    assert np.array_equal(kept.ids[:n0], p.ids[:n0]) and np.array_equal(kept.state[:n0], p.state[:n0])
    assert n0 + 4 in kept.ids  # on the boundary, 0.025 from two grid particles: not crowded
    # the remesh keeps the area: the body's outline is the same
    area = lambda q: triangle_areas(q.x, delaunay(q.x)).sum()  # noqa: E731
    assert area(kept) == pytest.approx(area(p), rel=1e-14) == pytest.approx(0.5, rel=1e-14)
    # the particles that remain carry their state unchanged, and a removed id is never given again
    for k in set(range(n0, n0 + 5)) - set(removed):
        assert kept.state[kept.ids == k, 5].tolist() == [p.state[k, 5]]
    again = kept.appended(
        X0=np.zeros((1, 2)), x=np.zeros((1, 2)), v=np.zeros((1, 2)), state=p.state[:1], pressure=np.zeros(1),
        reference_area=np.ones(1),
    )  # fmt: skip
    assert again.ids[-1] == n0 + 5
    # repeated until nothing changes: no inserted interior particle is left crowded (Qhull again)
    for _ in range(5):
        kept = SizeFieldInsertion(edge_size=0.0125).coarsen(kept, cloud_view(kept))
    assert n0 + 3 in kept.ids and n0 + 4 in kept.ids and np.array_equal(kept.ids[:n0], p.ids[:n0])
    indptr, indices = Delaunay(kept.x).vertex_neighbor_vertices
    for k in range(n0, len(kept.x) - 1):  # the last one is the boundary particle
        assert np.linalg.norm(kept.x[indices[indptr[k] : indptr[k + 1]]] - kept.x[k], axis=1).mean() >= 0.025
    assert SizeFieldInsertion(edge_size=0.0125, coarsen_below=0.0).coarsen(p, view) is p


def test_the_driver_refuses_a_coarsening_that_drops_the_initial_cloud():
    import pfemkit
    from pfemkit.errors import PfemkitError
    from pfemkit.loop.parts import Parts
    from pfemkit.loop.refine_step import coarsen

    scene = pfemkit.load_scene("examples/cutting_apfem_alpha1.toml", ["time.steps=2", "time.t_end=0.02"])
    parts = Parts.of(scene)
    p0 = parts.initial_particles()
    p = p0.appended(
        X0=p0.x[:1] + 0.01, x=p0.x[:1] + 0.01, v=p0.v[:1], state=p0.state[:1], pressure=p0.pressure[:1],
        reference_area=p0.reference_area[:1],
    )  # fmt: skip

    class DropsTheFirst(SizeFieldInsertion):
        def coarsen(self, particles, mesh):
            remove = np.zeros(len(particles), dtype=bool)
            remove[0] = True
            return particles.without(remove)

    bad = Parts(**{**parts.__dict__, "refine": DropsTheFirst(edge_size=0.01)})
    with pytest.raises(PfemkitError, match="coarsening keeps the initial cloud"):
        coarsen(bad, p, scene.domain.triangles)

    class AddsOne(SizeFieldInsertion):
        def coarsen(self, particles, mesh):
            return particles.appended(
                X0=particles.x[:1], x=particles.x[:1], v=particles.v[:1], state=particles.state[:1],
                pressure=particles.pressure[:1], reference_area=particles.reference_area[:1],
            )  # fmt: skip

    with pytest.raises(PfemkitError, match="coarsening keeps the initial cloud"):
        coarsen(Parts(**{**parts.__dict__, "refine": AddsOne(edge_size=0.01)}), p, scene.domain.triangles)
    kept, n = coarsen(
        Parts(**{**parts.__dict__, "refine": SizeFieldInsertion(edge_size=0.01)}), p, scene.domain.triangles
    )
    assert n == 0 and kept is p


def test_a_boundary_particle_may_go_only_where_the_outline_is_straight():
    p = grid()
    view = cloud_view(p)
    ok = SizeFieldInsertion(edge_size=0.0125)._removable_on_boundary(view, np.full(len(p.x), SPACING))
    corners = [0, 20, 21 * 10, 21 * 11 - 1]
    assert not ok[corners].any()
    assert ok.sum() == len(p.x) - 4  # every other particle: interior, or on a straight side


def coarsening_by_hand(p, triangles, n0, tool, edge_size, grading, below):
    """Which particles the coarsening removes, written out from its definition (sets and loops, no numpy tricks)."""
    from collections import Counter

    from pfemkit.strategies.size_field import FLAT

    n = len(p.x)
    neighbours = [set() for _ in range(n)]
    edges = Counter()
    for a, b, c in triangles.tolist():
        for i, j in ((a, b), (b, c), (c, a)):
            neighbours[i].add(j)
            neighbours[j].add(i)
            edges[frozenset((i, j))] += 1
    outline = [set() for _ in range(n)]  # a particle's neighbours along the boundary
    for edge, count in edges.items():
        if count == 1:
            i, j = tuple(edge)
            outline[i].add(j)
            outline[j].add(i)
    centre, radius = tool.edge_arc[0], tool.edge_arc[1]
    candidates, mean = [], {}
    for k in range(n0, n):
        x, y = p.x[k]
        own = (2.0 * p.reference_area[k]) ** 0.5
        size = min(own, edge_size + grading * max(((x - centre[0]) ** 2 + (y - centre[1]) ** 2) ** 0.5 - radius, 0.0))
        mean[k] = sum(((x - p.x[j][0]) ** 2 + (y - p.x[j][1]) ** 2) ** 0.5 for j in neighbours[k]) / len(neighbours[k])
        if outline[k]:
            if len(outline[k]) != 2:
                continue
            (ax, ay), (bx, by) = (p.x[j] for j in outline[k])
            if 0.5 * abs((x - ax) * (by - ay) - (y - ay) * (bx - ax)) > FLAT * size**2:
                continue  # a bend of the outline: removing it would cut a corner off the body
        if mean[k] < below * size:
            candidates.append(k)
    removed, blocked = set(), set()
    for k in sorted(candidates, key=lambda k: mean[k]):  # the most crowded first, ties by index
        if k not in blocked:
            removed.add(k)
            blocked |= neighbours[k]
    return removed, candidates, mean


def test_coarsening_removes_what_its_definition_says_near_the_tool_and_on_the_outline():
    """A grid with 60 particles inserted at random, a crowd by the edge and three on the outline, against the hand count."""
    rng = np.random.default_rng(7)
    inside = rng.uniform([0.02, 0.02], [0.98, 0.48], size=(60, 2))
    by_the_edge = np.array([[0.97, 0.41], [0.975, 0.395], [0.962, 0.402], [0.98, 0.43]])
    outline = np.array([[0.525, 0.0], [0.275, -7e-5], [0.725, 0.5 + 4e-4]])  # flat, nearly flat, bent
    crowd = np.array([[0.525, 0.011], [0.275, 0.012], [0.725, 0.489], [0.52, 0.02], [0.28, 0.021], [0.73, 0.48]])
    extra = np.vstack([inside, by_the_edge, outline, crowd])
    base = grid()
    n0 = len(base.x)
    reference = np.full(len(extra), SPACING**2 / 2)
    reference[:60][rng.uniform(size=60) < 0.3] = 0.03**2 / 2  # some inserted from elements refined before
    p = base.appended(
        X0=extra, x=extra, v=np.zeros_like(extra), state=np.tile(base.state[0], (len(extra), 1)),
        pressure=np.zeros(len(extra)), reference_area=reference,
    )  # fmt: skip
    triangles = delaunay(p.x)
    a, b, c = (p.x[triangles[:, i]] for i in range(3))
    sides = np.linalg.norm(b - c, axis=1) * np.linalg.norm(c - a, axis=1) * np.linalg.norm(a - b, axis=1)
    twice_area = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    # the body's mesh, not the convex hull's: without the slivers an outline particle off the side would span
    triangles = triangles[sides < 4.0 * SPACING * twice_area]  # circumradius abc / 4A below two spacings
    for below in (0.5, 0.7):
        refiner = SizeFieldInsertion(edge_size=0.0125, grading=0.5, coarsen_below=below)
        kept = refiner.coarsen(p, cloud_view(p, TOOL, triangles))
        removed = set(p.ids.tolist()) - set(kept.ids.tolist())
        expected, candidates, _ = coarsening_by_hand(p, triangles, n0, TOOL, 0.0125, 0.5, below)
        assert removed == expected
        assert len(removed) >= 5 and len(candidates) > len(removed)  # neighbours of a removed one wait
        assert np.array_equal(kept.x, p.x[[k for k in range(len(p.x)) if k not in removed]])
    # the test reaches every rule: the flat and the nearly flat outline particles may go, the bent one may not,
    # and the field by the edge (finer than the cloud) keeps particles the cloud's size alone would remove
    flat, nearly, bent = n0 + 60 + 4, n0 + 60 + 5, n0 + 60 + 6
    _, candidates, mean = coarsening_by_hand(p, triangles, n0, TOOL, 0.0125, 0.5, 0.7)
    assert flat in candidates and nearly in candidates and bent not in candidates and mean[bent] < 0.5 * SPACING
    _, coarse_field, _ = coarsening_by_hand(p, triangles, n0, TOOL, 1.0, 0.5, 0.7)  # the field never below the cloud
    assert set(coarse_field) - set(candidates) & set(range(n0 + 60, n0 + 64))


def test_without_the_bulk_only_the_field_s_elements_are_measured_and_refined():
    p = grid()
    view = static_view(p)
    with_bulk = SizeFieldInsertion(edge_size=0.0125, grading=0.5)
    without = SizeFieldInsertion(edge_size=0.0125, grading=0.5, bulk=False)
    measured, field_only = with_bulk.element_reference(p, view), without.element_reference(p, view)
    finer = measured < SPACING**2 / 2 * (1 - 1e-12)
    assert 0 < finer.sum() < len(finer)
    np.testing.assert_array_equal(field_only[finer], measured[finer])
    assert np.all(np.isposinf(field_only[~finer]))
    # every element grown by half: the paper's rule refines the bulk too, without it only where the field asks
    grown = StepMesh(
        view.points_start, view.points_end, view.triangles, view.areas_start, 1.5 * view.areas_end,
        view.element_state, view.boundary_nodes, view.scale, view.tool,
    )  # fmt: skip
    everywhere, at_the_edge = with_bulk.grown(p, grown), without.grown(p, grown)
    assert len(everywhere) == len(finer)
    assert set(at_the_edge.tolist()) == set(np.flatnonzero(finer).tolist())


def test_coarsen_beyond_removes_what_was_inserted_beyond_the_field_s_reach():
    """Two particles inserted at the centroid of a grid triangle: 0.85 mm from the edge, and 0.05 mm from it.

    Neither is crowded (mean neighbour distance about 0.65 of its size, above ``coarsen_below``);
    the field reaches the cloud's size 0.075 mm from the edge's circle, so beyond 0.125 (plus one size)
    only the far one goes.
    """
    base = grid()
    extra = np.array([[0.2 + SPACING / 3, 0.2 + SPACING / 3], [0.95 + SPACING / 3, 0.4 + SPACING / 3]])
    p = base.appended(
        X0=extra, x=extra, v=np.zeros_like(extra), state=np.tile(base.state[0], (2, 1)), pressure=np.zeros(2),
        reference_area=np.full(2, SPACING**2 / 2),
    )  # fmt: skip
    n0 = len(base.x)
    refiner = SizeFieldInsertion(edge_size=0.0125, grading=0.5)
    distance = refiner.edge_distance(extra, TOOL)
    assert distance[0] > 0.125 > 0.075 > distance[1]
    assert refiner.reach(np.array([SPACING]))[0] == pytest.approx(0.075, rel=1e-12)
    view = cloud_view(p, tool=TOOL)
    assert refiner.coarsen(p, view) is p  # by spacing alone neither goes
    beyond = SizeFieldInsertion(edge_size=0.0125, grading=0.5, coarsen_beyond=True).coarsen(p, view)
    assert sorted(set(p.ids) - set(beyond.ids)) == [n0]
    only_beyond = SizeFieldInsertion(edge_size=0.0125, grading=0.5, coarsen_below=0.0, coarsen_beyond=True)
    assert sorted(set(p.ids) - set(only_beyond.coarsen(p, view).ids)) == [n0]


def _meshed_with(parts, p0, extra, reference_area):
    """``(cloud, n0, triangles)``: the initial cloud with the particles ``extra`` appended (the first
    particle's state, at rest), and its mesh by the scene's own detection; every appended particle is meshed."""
    from pfemkit.loop.mesh_step import build_mesh

    k = len(extra)
    p = p0.appended(
        X0=extra, x=extra, v=np.zeros_like(extra), state=np.tile(p0.state[0], (k, 1)), pressure=np.zeros(k),
        reference_area=np.full(k, reference_area),
    )  # fmt: skip
    n0 = len(p0.x)
    triangles = build_mesh(parts, p).triangles
    assert set(range(n0, n0 + k)) <= set(np.unique(triangles).tolist())
    return p, n0, triangles


def test_the_loop_gives_back_the_area_of_a_removal_from_the_outline():
    """The loop's guard on a refiner's removals: a bump taken off the outline has its area given back by its neighbours."""
    import pfemkit
    from pfemkit.loop.parts import Parts
    from pfemkit.loop.refine_step import OPEN_TOLERANCE, _meshed_area, coarsen

    scene = pfemkit.load_scene("examples/cutting_adaptive_alpha1.toml", ["time.steps=2", "time.t_end=0.02"])
    parts = Parts.of(scene)
    p0 = parts.initial_particles()
    top = np.flatnonzero(np.isclose(p0.x[:, 1], p0.x[:, 1].max()))
    a, b = sorted(top, key=lambda k: p0.x[k, 0])[20:22]
    h = p0.x[b, 0] - p0.x[a, 0]
    mid = 0.5 * (p0.x[a] + p0.x[b])
    inside = p0.x[[a, b]].mean(axis=0) - [0.0, 4.5 * h]  # deep in the body
    extra = np.array([mid + [0.0, 0.3 * h], mid - [0.0, 0.0], inside + [0.3 * h, 0.1 * h]])
    extra[1, 0] += 5 * h  # the flat one on the same top row, five spacings along
    p, n0, triangles = _meshed_with(parts, p0, extra, p0.reference_area[a])

    class RemovesTheInserted(SizeFieldInsertion):
        def coarsen(self, particles, mesh):
            return particles.without(particles.ids >= n0)

    kept, n = coarsen(Parts(**{**parts.__dict__, "refine": RemovesTheInserted(edge_size=0.01)}), p, triangles)
    assert n == 3 and len(kept) == n0
    # without the bump the body would lose 0.15 h^2; its outline neighbours a and b rise to give it back
    allowed = OPEN_TOLERANCE * 2.0 * p0.reference_area[a]
    assert 0.5 * h * 0.3 * h > 10 * allowed
    assert abs(_meshed_area(parts, kept.x) - _meshed_area(parts, p.x)) <= allowed
    moved = np.flatnonzero(np.any(kept.x != p.x[:n0], axis=1))
    assert sorted(moved.tolist()) == sorted([a, b])
    lift = kept.x[[a, b], 1] - p.x[[a, b], 1]
    assert np.allclose(kept.x[[a, b], 0], p.x[[a, b], 0]) and np.allclose(lift, lift[0])
    assert 0.03 * h < lift[0] < 0.15 * h  # about the bump's area over the chord, shared with the edges beside it


def test_the_loop_refuses_a_removal_from_a_flat_outline_whose_remesh_drops_an_element():
    """A row of five particles 1.4 spacings apart, 0.7 above the top: taking the middle one off its flat row
    takes no triangle off the outline, but the chord left behind spans more than the alpha circle and the
    element under it goes. Moving the two neighbours up would give the area back as two bumps round a notch
    (the bumpy machined surface of docs/convergence.md); the removal is refused instead."""
    import pfemkit
    from pfemkit.loop.parts import Parts
    from pfemkit.loop.refine_step import OPEN_TOLERANCE, _meshed_area, coarsen

    scene = pfemkit.load_scene("examples/cutting_adaptive_alpha1.toml", ["time.steps=2", "time.t_end=0.02"])
    parts = Parts.of(scene)
    p0 = parts.initial_particles()
    top = np.flatnonzero(np.isclose(p0.x[:, 1], p0.x[:, 1].max()))
    row = sorted(top, key=lambda k: p0.x[k, 0])
    a = row[20]
    h = p0.x[row[21], 0] - p0.x[a, 0]
    extra = np.array([[p0.x[a, 0] + 1.4 * h * k, p0.x[a, 1] + 0.7 * h] for k in range(5)])
    p, n0, triangles = _meshed_with(parts, p0, extra, p0.reference_area[a])
    without = np.ones(len(p.x), dtype=bool)
    without[n0 + 2] = False
    loss = _meshed_area(parts, p.x) - _meshed_area(parts, p.x[without])
    assert (
        loss > 0.9 * h**2 > 100 * OPEN_TOLERANCE * 2.0 * p0.reference_area[a]
    )  # an element, not the flat row's nothing

    class RemovesTheMiddle(SizeFieldInsertion):
        def coarsen(self, particles, mesh):
            return particles.without(particles.ids == n0 + 2)

    kept, n = coarsen(Parts(**{**parts.__dict__, "refine": RemovesTheMiddle(edge_size=0.01)}), p, triangles)
    assert n == 0 and np.array_equal(kept.ids, p.ids) and np.array_equal(kept.x, p.x)


def test_the_loop_measures_each_removal_on_a_patch_as_on_the_whole_cloud(monkeypatch):
    """Sixty particles strewn about the top surface (above it, on it, below it) and all proposed for removal:
    the guard measured on the patches round each takes the same removals, and moves the same particles to
    the same places (to round-off), as measured on the whole cloud; the meshed area is kept."""
    import pfemkit
    from pfemkit.loop import refine_step
    from pfemkit.loop.parts import Parts

    scene = pfemkit.load_scene("examples/cutting_adaptive_alpha1.toml", ["time.steps=2", "time.t_end=0.02"])
    parts = Parts.of(scene)
    p0 = parts.initial_particles()
    top = p0.x[:, 1].max()
    row = np.sort(p0.x[np.isclose(p0.x[:, 1], top), 0])
    h = row[1] - row[0]
    rng = np.random.default_rng(7)
    extra = np.column_stack([rng.uniform(row[5], row[-5], 60), top + rng.uniform(-0.6, 0.5, 60) * h])
    p, n0, triangles = _meshed_with(parts, p0, extra, p0.reference_area[0] / 4)

    class RemovesTheInserted(SizeFieldInsertion):
        def coarsen(self, particles, mesh):
            return particles.without(particles.ids >= n0)

    guarded = Parts(**{**parts.__dict__, "refine": RemovesTheInserted(edge_size=0.01)})
    on_patches, n = refine_step.coarsen(guarded, p, triangles)
    monkeypatch.setattr(refine_step, "PATCH_RADIUS", np.inf)
    on_the_cloud, n_cloud = refine_step.coarsen(guarded, p, triangles)
    assert 0 < n == n_cloud < 60 and np.array_equal(on_patches.ids, on_the_cloud.ids)
    assert np.abs(on_patches.x - on_the_cloud.x).max() < 1e-12 * h
    moved = np.any(on_patches.x != p.x[np.isin(p.ids, on_patches.ids)], axis=1)
    assert np.count_nonzero(moved) >= 2  # some areas were given back
    allowed = refine_step.OPEN_TOLERANCE * 2.0 * p.reference_area[n0:].sum()
    assert abs(refine_step._meshed_area(parts, on_patches.x) - refine_step._meshed_area(parts, p.x)) <= allowed


def test_coarsen_beyond_also_proposes_a_bump_of_the_outline_beyond_the_reach():
    """A particle inserted 0.2 spacings above the top between two top particles, 0.7 mm from the edge.

    The outline bends there by 0.005 of the size squared, five times ``FLAT``: the plain coarsening
    keeps it, ``coarsen_beyond`` proposes it, for the loop removes it with its area given back.
    """
    from pfemkit.strategies.size_field import FLAT

    base = grid()
    bump = np.array([[0.3 + SPACING / 2, 0.5 + 0.2 * SPACING]])
    p = base.appended(
        X0=bump, x=bump, v=np.zeros_like(bump), state=base.state[:1], pressure=np.zeros(1),
        reference_area=np.full(1, SPACING**2 / 2),
    )  # fmt: skip
    triangles = delaunay(p.x)
    a, b, c = (p.x[triangles[:, i]] for i in range(3))
    sides = np.linalg.norm(b - c, axis=1) * np.linalg.norm(c - a, axis=1) * np.linalg.norm(a - b, axis=1)
    twice_area = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    triangles = triangles[sides < 4.0 * SPACING * twice_area]  # the body's mesh: no hull slivers off the bump
    view = cloud_view(p, TOOL, triangles)
    k = len(base.x)
    neighbours = set(triangles[np.any(triangles == k, axis=1)].ravel().tolist()) - {k}
    assert len(neighbours) == 4 and np.mean([np.hypot(*(p.x[j] - p.x[k])) for j in neighbours]) < 0.95 * SPACING
    assert 0.5 * SPACING * 0.2 * SPACING > 4 * FLAT * SPACING**2
    plain = SizeFieldInsertion(edge_size=0.0125, grading=0.5, coarsen_below=0.95)
    assert plain.coarsen(p, view) is p  # crowded at 0.95, but the outline is bent there
    beyond = SizeFieldInsertion(edge_size=0.0125, grading=0.5, coarsen_beyond=True)
    assert sorted(set(p.ids) - set(beyond.coarsen(p, view).ids)) == [len(base.x)]
