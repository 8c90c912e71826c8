"""Orthogonal cutting end to end: equilibrium, output series, chip formation."""

import json
import os

import numpy as np
import pytest

import pfemkit

HERE = os.path.dirname(__file__)
EXAMPLES = os.path.join(HERE, "..", "examples")
SHORT = ["time.steps=25", "time.t_end=0.25"]  # 0.2 mm of cut after first contact


def example(name):
    return os.path.join(EXAMPLES, name)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cut")
    scene = pfemkit.load_scene(example("cutting_pfem_alpha2.toml"), SHORT)
    return pfemkit.simulate(scene, out=out), out


def test_tool_force_balances_the_driven_boundary(short_run):
    result, _ = short_run
    assert result.converged
    h = result.history
    force = np.column_stack([h["tool_force_x"], h["tool_force_y"]])
    reaction = np.column_stack([h["reaction_base_x"], h["reaction_base_y"]])
    loaded = np.linalg.norm(force, axis=1) > 1.0
    assert loaded.sum() >= 15  # contact from t = 0.05 on
    # reaction = force the support exerts on the workpiece = minus the force the workpiece exerts on it
    err = np.linalg.norm(force - reaction, axis=1)[loaded] / np.linalg.norm(force, axis=1)[loaded]
    assert err.max() < 1e-8  # equilibrium to the Newton tolerance (1e-9 relative; measured 2e-11)
    assert np.all(h["tool_force_x"][loaded] > 0)  # the cutting force points along the cutting direction


def test_history_has_the_pfem_columns(short_run):
    result, out = short_run
    h = result.history
    for col in (
        "tool_force_x",
        "tool_force_y",
        "min_angle",
        "n_free_particles",
        "time_detect",
        "time_remesh",
        "time_solve",
        "time_transfer",
        "time_refine",
        "spurious_holes",
    ):
        assert col in h.columns
    assert np.all(h["n_particles"] == 560)  # plain PFEM: particles neither added nor lost
    assert np.all((h["min_angle"] > 0) & (h["min_angle"] <= 60.0))
    assert np.all(h["time_detect"] > 0) and np.all(h["time_solve"] > 0)
    # the particle cloud covers the volume: 4.95 up to elastic compression and boundary changes
    # (measured: at most 0.23 % off in these 25 steps)
    assert np.all(np.abs(h["volume"] - 4.95) < 0.004 * 4.95)


def test_history_counts_the_holes_of_the_written_mesh(short_run):
    import meshio

    from pfemkit.mesh.quality import HOLE_MIN_AREA
    from pfemkit.strategies import CloudScale
    from pfemkit.studies.defects import spurious_holes

    result, out = short_run
    h = result.history
    spacing = CloudScale.of(result.scene.domain.points).h_mean
    for step in (10, 20):  # the output steps of SHORT
        mesh = meshio.read(os.path.join(out, f"{result.scene.name}_{step:06d}.vtu"))
        holes = spurious_holes(mesh.points[:, :2], mesh.cells_dict["triangle"], min_area=HOLE_MIN_AREA * spacing**2)
        assert h["spurious_holes"][step - 1] == holes.count
    summary = json.loads((out / "summary.json").read_text())
    assert summary["strategies"]["boundary"] == "alpha-2 (pfemkit)"
    assert summary["strategies"]["contact"] == "node-to-surface (pfemkit)"


def test_vtk_series_show_mesh_particles_and_tool(short_run):
    pv = pytest.importorskip("pyvista")
    result, out = short_run
    name = result.scene.name
    mesh = pv.get_reader(str(out / f"{name}.pvd"))
    cloud = pv.get_reader(str(out / f"{name}_particles.pvd"))
    tool = pv.get_reader(str(out / f"{name}_tool.pvd"))
    # a t = 0 frame and the output steps 5, 10, ..., 25, at the times the scene means (no round-off)
    expected = [0.0] + [result.scene.time.time_of(s) for s in (5, 10, 15, 20, 25)]
    assert mesh.time_values == cloud.time_values == tool.time_values == expected
    assert expected[1:] == [0.05, 0.1, 0.15, 0.2, 0.25]
    mesh.set_active_time_value(mesh.time_values[-1])
    m = mesh.read()[0]
    for field in ("sigma_xx", "von_mises", "eq_plastic_strain", "displacement", "contact_force"):
        assert field in m.point_data
    # point and cell fields have distinct names: the element values are element_*
    assert not set(m.point_data) & set(m.cell_data)
    assert "element_sigma_xx" in m.cell_data and float(m.field_data["TimeValue"][0]) == 0.25
    assert int(m.field_data["step"][0]) == 25 and int(m.field_data["current_configuration"][0]) == 1
    assert m.n_cells == result.history["n_elements"][-1]
    cloud.set_active_time_value(cloud.time_values[-1])
    c = cloud.read()[0]
    assert c.n_points == 560
    assert np.issubdtype(c.point_data["id"].dtype, np.integer) and np.issubdtype(c.point_data["free"].dtype, np.integer)
    np.testing.assert_array_equal(c.point_data["id"], result.particles.ids)
    np.testing.assert_allclose(c.points[:, :2], result.particles.x)
    # the particles' contact forces sum to the force on the tool of the last step (opposite sign)
    h = result.history
    total = c.point_data["contact_force"][:, :2].sum(axis=0)
    np.testing.assert_allclose(-total, [h["tool_force_x"][-1], h["tool_force_y"][-1]], rtol=1e-12, atol=1e-9)
    tool.set_active_time_value(tool.time_values[-1])
    t = tool.read()[0]
    np.testing.assert_allclose(t.points[:, :2], result.scene.tool.vertices)
    assert t.n_cells == len(result.scene.tool.vertices)  # closed outline
    # so do the tool segments' forces, and only segments the particles touch carry one
    on_tool = t.cell_data["contact_force"][:, :2]
    np.testing.assert_allclose(on_tool.sum(axis=0), -total, rtol=1e-12, atol=1e-9)
    assert 0 < np.count_nonzero(np.any(on_tool != 0, axis=1)) < t.n_cells
    # meshio, which pfemkit reads its own output with, reads every file and its field data
    import meshio

    from pfemkit.io.vtk import read_pvd

    for suffix in ("", "_particles", "_tool"):
        for t_frame, path in read_pvd(out / f"{name}{suffix}.pvd"):
            assert float(meshio.read(path).field_data["TimeValue"][0]) == t_frame
    # the t = 0 frame is the cloud at rest on the initial mesh
    mesh.set_active_time_value(0.0)
    m0 = mesh.read()[0]
    np.testing.assert_allclose(m0.points[:, :2], result.scene.domain.points)
    assert m0.n_cells == len(result.scene.domain.triangles) and not np.any(m0.point_data["displacement"])


@pytest.mark.slow
def test_example_forms_a_chip(tmp_path):
    """The README's main job: alpha-1 PFEM cuts 1.4 mm (> 3 x depth) and the chip rises above the top."""
    scene = pfemkit.load_scene(example("cutting_pfem_alpha1.toml"))
    result = pfemkit.simulate(scene, out=tmp_path, progress=None)
    assert result.converged
    depth = scene.tool.depth_of_cut
    top = scene.domain.points[:, 1].max()
    h = result.history
    first_contact = h["time"][np.argmax(h["tool_force_x"] > 1.0)]
    cut_length = h["time"][-1] - first_contact  # base velocity 1 mm/s
    # measured on the particles: the workpiece's driven base has carried its end this far past the edge
    base = result.particles.X0[:, 1] == 0.0
    travelled = result.particles.x[base, 0].max() - scene.tool.lowest_point[0]
    assert travelled >= 3 * depth
    start_gap = scene.domain.points[base, 0].max() - scene.tool.lowest_point[0]  # the end starts short of the edge
    assert travelled == pytest.approx(start_gap + cut_length + first_contact, abs=1e-9)  # 1 mm/s since t = 0
    # the chip: material in front of the rake face risen above the original surface by the depth of cut
    x = result.particles.x
    assert x[:, 1].max() - top >= depth
    assert np.all(h["n_particles"] == len(scene.domain.points))
    # frictionless contact on the rake face alone: the force is normal to it, Ft / Fc = -tan(rake)
    steady = h["time"] > first_contact + 0.5 * cut_length
    ratio = h["tool_force_y"][steady].mean() / h["tool_force_x"][steady].mean()
    # holds to round-off (measured: 13 digits) while only the rake face touches the chip
    assert ratio == pytest.approx(-np.tan(np.radians(scene.tool.rake_angle)), rel=1e-10)


def test_a_mesh_piece_cut_loose_from_the_base_is_not_solved():
    from pfemkit.loop.mesh_step import anchored
    from pfemkit.loop.parts import Parts

    parts = Parts.of(pfemkit.load_scene(example("cutting_pfem_alpha2.toml")))
    pts, tri = parts.scene.domain.points, parts.scene.domain.triangles
    piece = (pts[:, 0] >= 5.0) & (pts[:, 1] >= 0.6)  # the top-right corner
    inside = piece[tri]
    cut = tri[inside.all(axis=1) | ~inside.any(axis=1)]  # drop the elements straddling the corner's edge
    kept, n_detached = anchored(parts, cut, len(pts))
    assert n_detached == int(inside.all(axis=1).sum()) > 0
    assert len(kept) == int((~inside.any(axis=1)).sum())


def test_the_area_account_closes_every_step(short_run):
    """volume - previous volume = area_remeshed - area_dropped - area_detached + area_moved + area_solve, per step."""
    from pfemkit.mesh.topology import triangle_areas

    result, _ = short_run
    h = result.history
    start = float(triangle_areas(result.scene.domain.points, result.scene.domain.triangles).sum())
    before = np.concatenate([[start], h["volume"][:-1]])
    account = h["area_remeshed"] - h["area_dropped"] - h["area_detached"] + h["area_moved"] + h["area_solve"]
    np.testing.assert_allclose(h["volume"] - before, account, rtol=0, atol=1e-12 * start)
    assert np.all(h["area_moved"] == 0) and np.all(h["n_moved_onto_tool"] == 0)  # the paper's rule moves nothing
    assert np.all(h["area_dropped_in_tool"] <= h["area_dropped"] + 1e-15)
    assert np.all(h["area_dropped"][h["n_dropped_elements"] == 0] == 0)
