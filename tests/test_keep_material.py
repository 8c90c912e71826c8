"""The bad-element rule that moves the free node onto the tool (``[tool] bad_elements = "move"``)."""

import numpy as np
import pytest

import pfemkit
from pfemkit.mesh.keep_material import MIN_AREA_FRACTION, moved_onto_tool
from pfemkit.mesh.topology import orient_ccw, signed_areas, triangle_areas
from pfemkit.tool import RigidTool

# a wedge pointing down, its tip at the origin: the tool is y > |x| (below y = 1)
WEDGE = RigidTool(
    np.array([[0.0, 0.0], [1.0, 1.0], [-1.0, 1.0]]), rake_angle=None, clearance_angle=None, edge_radius=0.0,
    depth_of_cut=None, bad_elements="move",
)  # fmt: skip
# A, B on the tool's faces, C just under the tip: ABC is a bad element (centroid inside the tool)
A, B, C, D, E, F = (-0.3, 0.3), (0.3, 0.3), (0.0, -0.05), (-0.6, 0.0), (0.6, 0.0), (0.0, -0.5)


def patch(points):
    x = np.array(points, dtype=float)
    return x, orient_ccw(x, np.array([[0, 2, 1], [0, 3, 2], [2, 4, 1], [3, 5, 2], [2, 5, 4]]))


def material(tool, x, triangles):
    """Area of the mesh outside the tool, by clipping each element (an independent measure)."""
    return float(triangle_areas(x, triangles).sum() - tool.area_inside(x, triangles).sum())


def test_the_free_node_moves_onto_the_tool_and_the_material_is_kept():
    x, tri = patch([A, B, C, D, E, F])
    bad = WEDGE.overlapping_elements(x, tri, tolerance=0.01)
    assert bad.tolist() == [True, False, False, False, False]
    on_tool = WEDGE.closest(x).signed_distance <= 0.01
    new, moved = moved_onto_tool(WEDGE, x, tri, bad, on_tool, np.zeros(len(x), dtype=bool))
    assert moved.tolist() == [2]
    np.testing.assert_allclose(new[2], [0.0, 0.0], atol=1e-15)  # C's closest tool point: the tip
    assert np.array_equal(np.delete(new, 2, axis=0), np.delete(x, 2, axis=0))  # nothing else moves
    kept = tri[~bad]
    before = material(WEDGE, x, tri)
    # the paper's rule loses the part of ABC outside the tool: |ABC| - |AB tip| = 0.105 - 0.09
    assert before - material(WEDGE, x, kept) == pytest.approx(0.015, rel=1e-12)
    assert material(WEDGE, new, kept) == pytest.approx(before, rel=1e-14)
    assert np.all(signed_areas(new, kept) > 0)


def test_where_all_three_nodes_count_as_on_the_tool_the_farthest_moves():
    """C 0.005 under the tip, inside the tolerance 0.01: ABC has no free node, yet 0.0015 of it is material."""
    x, tri = patch([A, B, (0.0, -0.005), D, E, F])
    bad = WEDGE.overlapping_elements(x, tri, tolerance=0.01)
    distance = WEDGE.closest(x).signed_distance
    on_tool = distance <= 0.01
    assert bad.tolist() == [True, False, False, False, False] and on_tool[[0, 1, 2]].all()
    none_free = moved_onto_tool(WEDGE, x, tri, bad, on_tool, np.zeros(len(x), dtype=bool))
    assert len(none_free[1]) == 0  # without the distances nothing is free to move
    new, moved = moved_onto_tool(WEDGE, x, tri, bad, on_tool, np.zeros(len(x), dtype=bool), distance=distance)
    assert moved.tolist() == [2]
    np.testing.assert_allclose(new[2], [0.0, 0.0], atol=1e-15)
    kept = tri[~bad]
    before = material(WEDGE, x, tri)
    assert before - material(WEDGE, x, kept) == pytest.approx(0.3 * 0.005, rel=1e-12)  # what the paper's rule drops
    assert material(WEDGE, new, kept) == pytest.approx(before, rel=1e-14)
    # a node already on the outline (within the clearance) is not moved
    x[2] = (0.0, -0.0005)
    assert (
        len(
            moved_onto_tool(
                WEDGE,
                x,
                tri,
                bad,
                on_tool,
                np.zeros(len(x), dtype=bool),
                0.001,
                distance=WEDGE.closest(x).signed_distance,
            )[1]
        )
        == 0
    )


def test_a_fixed_particle_stays():
    x, tri = patch([A, B, C, D, E, F])
    bad = WEDGE.overlapping_elements(x, tri, tolerance=0.01)
    fixed = np.zeros(len(x), dtype=bool)
    fixed[2] = True
    new, moved = moved_onto_tool(WEDGE, x, tri, bad, WEDGE.closest(x).signed_distance <= 0.01, fixed)
    assert len(moved) == 0 and np.array_equal(new, x)


def test_a_move_that_would_flatten_a_neighbour_is_halved():
    """E just outside the tool's right face, on the line from B through the tip: the full move flattens C E B."""
    x, tri = patch([A, B, C, D, (0.6, 0.598), F])
    bad = WEDGE.overlapping_elements(x, tri, tolerance=0.01)
    on_tool = WEDGE.closest(x).signed_distance <= 0.01
    new, moved = moved_onto_tool(WEDGE, x, tri, bad, on_tool, np.zeros(len(x), dtype=bool))
    assert moved.tolist() == [2]
    kept = tri[~bad]
    share = signed_areas(new, kept) / signed_areas(x, kept)
    assert share.min() > MIN_AREA_FRACTION
    # moved part of the way: along C -> tip, by a power of two
    fraction = (new[2, 1] - C[1]) / (0.0 - C[1])
    assert new[2, 0] == 0.0 and fraction in (0.5, 0.25, 0.125)


@pytest.mark.slow  # two 100-step A-PFEM cuts (50 s); the rule itself is checked on constructed elements above
def test_a_cut_keeps_much_of_what_the_paper_s_rule_drops():
    """A-PFEM alpha-1, 1 mm: the history's account closes with area_moved, and the area lost falls.

    Measured over 1 mm: -0.0244 mm^2 with "drop", -0.0122 with "move" (-0.0151 on the code before
    the predictor held pressed particles at their depth). Over the first 0.3 mm alone the ratio
    is a matter of the path (0.36 then, 0.60 now), so the cut is a millimetre long.
    """
    lost = {}
    for rule in ("drop", "move"):
        scene = pfemkit.load_scene(
            "examples/cutting_apfem_alpha1.toml",
            ["time.steps=100", "time.t_end=1.0", f"tool.bad_elements={rule}", "output.vtk=false"],
        )
        h = pfemkit.simulate(scene).history
        before = np.concatenate([[4.95], h["volume"][:-1]])
        account = h["area_remeshed"] - h["area_dropped"] - h["area_detached"] + h["area_moved"] + h["area_solve"]
        np.testing.assert_allclose(h["volume"] - before, account, rtol=0, atol=1e-11)
        lost[rule] = 4.95 - h["volume"][-1]
        if rule == "move":
            assert h["n_moved_onto_tool"].sum() > 0 and np.all(h["area_moved"][h["n_moved_onto_tool"] > 0] > 0)
    assert lost["move"] < 0.7 * lost["drop"], lost


def test_the_rule_is_a_checked_scene_key():
    with pytest.raises(pfemkit.PfemkitError, match="bad_elements"):
        pfemkit.load_scene("examples/cutting_apfem_alpha1.toml", ["tool.bad_elements=keep"])
