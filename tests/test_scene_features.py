"""Scene features: mesh files, selectors, velocity boundaries, overrides, amplitudes."""

import numpy as np
import pytest
from conftest import STEEL, block_scene

import pfemkit
from pfemkit.scene.overrides import apply_overrides


def test_mesh_file_and_box_selector(tmp_path):
    import meshio

    from pfemkit.mesh.generate import polygon_mesh

    points, tris = polygon_mesh([[0, 0], [1, 0], [1, 1], [0, 1]], 0.2)
    path = tmp_path / "square.msh"
    meshio.write(str(path), meshio.Mesh(np.column_stack([points, np.zeros(len(points))]), [("triangle", tris)]))
    scene = block_scene({"model": "neo-hookean", "E": 100.0, "nu": 0.3}, steps=2, top=0.05)
    scene["domain"] = {"mesh": str(path)}
    scene["boundary"][2]["select"] = {"box": [-0.01, 0.99, 1.01, 1.01]}
    result = pfemkit.simulate(scene)
    assert result.converged
    assert len(result.particles) == len(points)
    top = result.scene.boundaries[2].nodes
    np.testing.assert_allclose(result.particles.displacement[top, 1], 0.05, atol=1e-12)


def test_velocity_boundary_matches_displacement(steel):
    moved = pfemkit.simulate(block_scene(steel, steps=5, top=-0.05, time={"steps": 5, "t_end": 2.0}))
    driven = block_scene(steel, steps=5, top=0.0, time={"steps": 5, "t_end": 2.0})
    driven["boundary"][2] = {
        "name": "top",
        "select": {"y": 1.0},
        "velocity": ["free", -0.025],
        "amplitude": [[0.0, 1.0], [2.0, 1.0]],  # constant speed, no ramp
    }
    driven = pfemkit.simulate(driven)
    assert moved.converged and driven.converged
    # a linear ramp of displacement to -0.05 at t = 2 is the constant speed -0.025
    np.testing.assert_allclose(driven.history["reaction_top_y"], moved.history["reaction_top_y"], rtol=1e-10)
    np.testing.assert_allclose(driven.particles.x, moved.particles.x, atol=1e-12)


def test_overrides_by_index_and_name():
    scene = block_scene(STEEL)
    out = apply_overrides(scene, ["boundary.top.displacement=['free', -0.2]", "boundary.0.name=west", "time.steps=3"])
    assert out["boundary"][2]["displacement"] == ["free", -0.2]
    assert out["boundary"][0]["name"] == "west"
    assert out["time"]["steps"] == 3
    assert scene["time"]["steps"] == 10  # the input is not mutated
    with pytest.raises(pfemkit.SceneError, match="no entry named"):
        apply_overrides(scene, ["boundary.nowhere.traction=[1, 0]"])


def test_amplitude_holds_the_load():
    scene = block_scene({"model": "neo-hookean", "E": 100.0, "nu": 0.3}, steps=4, top=0.1)
    scene["time"]["amplitude"] = [[0.0, 0.0], [0.5, 1.0], [1.0, 1.0]]
    h = pfemkit.simulate(scene).history
    np.testing.assert_allclose(h["probe_corner_uy"], [0.05, 0.1, 0.1, 0.1], atol=1e-12)
