"""Node-to-surface contact: tangent, penetration, and a Dirichlet-equivalent indentation."""

import numpy as np
import pytest
from conftest import TIGHT_SOLVER, central_differences

import pfemkit
from pfemkit.strategies import CloudScale
from pfemkit.strategies.node_to_surface import NodeToSurface
from pfemkit.tool import RigidTool

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


@pytest.mark.parametrize("friction", [0.0, 0.3])
def test_contact_tangent_matches_finite_differences(friction):
    tool = RigidTool(SQUARE, rake_angle=None, clearance_angle=None, edge_radius=0.0, depth_of_cut=None)
    x_n = np.array([[0.3, 1.01], [0.7, 1.02], [0.5, -0.01], [2.0, 2.0]])
    x = x_n + np.array([[0.004, -0.02], [-0.003, -0.025], [0.002, 0.015], [0.0, 0.0]])
    model = NodeToSurface(penalty=10.0, friction=friction)
    # a motion of 10 puts every particle within reach of the broad phase
    step = model.begin_step(tool, x_n, np.arange(4), motion=10.0, scale=CloudScale(0.1, 0.1), modulus=1000.0)
    f, (rows, cols, vals) = step.forces(x)
    jac = np.zeros((8, 8))
    np.add.at(jac, (rows, cols), vals)
    fd = central_differences(lambda y: step.forces(y)[0], x, 1e-7)
    assert np.abs(jac - fd).max() < 1e-5 * np.abs(fd).max()
    # normal force: k * penetration along the outward normal (up for the top face)
    assert f[1] == pytest.approx(10.0 * 1000.0 * 0.01, rel=1e-12)
    assert f[6:] == pytest.approx([0.0, 0.0])
    if friction:
        # sliding far beyond the regularisation: Coulomb, opposing the slip
        assert f[0] == pytest.approx(-friction * f[1], rel=1e-3)
    # the step's report: the force on each particle, the tool's as their opposite sum
    report = step.finish(x)
    np.testing.assert_array_equal(report.particle_forces, f.reshape(-1, 2))
    np.testing.assert_array_equal(report.tool_force, -f.reshape(-1, 2).sum(axis=0))
    assert report.n_active == 3


def _block(top_condition, tool=None, contact=None):
    scene = {
        "name": "indent",
        "material": {"model": "neo-hookean", "E": 1000.0, "nu": 0.3},
        "formulation": {"kind": "mixed-up"},
        "domain": {"rectangle": {"origin": [0.0, 0.0], "size": [2.0, 1.0]}, "divisions": [20, 10]},
        "boundary": [{"name": "base", "select": {"y": 0.0}, "displacement": [0.0, 0.01]}],
        "time": {"steps": 4},
    }
    if top_condition:
        scene["boundary"].append(top_condition)
    if tool is not None:
        scene["tool"] = {"polygon": tool}
        scene["strategies"] = {"contact": contact}
    return scene


def test_flat_indenter_matches_the_dirichlet_problem():
    punch = [[0.55, 1.0], [1.45, 1.0], [1.45, 1.5], [0.55, 1.5]]
    contact = {"kind": "node-to-surface", "method": "augmented-lagrangian", "penetration_tolerance": 1e-4}
    with_contact = pfemkit.simulate(_block(None, punch, contact))
    assert with_contact.converged
    dirichlet = pfemkit.simulate(
        _block({"name": "punch", "select": {"box": [0.55, 1.0, 1.45, 1.0]}, "displacement": ["free", 0.0]})
    )
    assert dirichlet.converged
    fy_contact = with_contact.history["tool_force_y"][-1]
    fy_dirichlet = -dirichlet.history["reaction_punch_y"][-1]
    assert fy_dirichlet > 0  # the block pushes the punch up
    assert fy_contact == pytest.approx(fy_dirichlet, rel=0.01)
    assert with_contact.history["contact_particles"][-1] == 9
    assert with_contact.history["max_penetration"][-1] <= 1e-4 * 0.1
    # and the tool force is what the base supports: equilibrium
    assert fy_contact == pytest.approx(with_contact.history["reaction_base_y"][-1], rel=1e-6)


def test_penalty_penetration_is_force_over_stiffness():
    punch = [[0.55, 1.0], [1.45, 1.0], [1.45, 1.5], [0.55, 1.5]]
    pens, forces = [], []
    for penalty in (100.0, 1e4, 1e6):
        r = pfemkit.simulate(_block(None, punch, {"kind": "node-to-surface", "penalty": penalty}))
        assert r.converged
        pens.append(r.history["max_penetration"][-1] * penalty)
        forces.append(r.history["tool_force_y"][-1])
    # once the penetration is small against the indentation, force / (penalty E) no longer
    # depends on the penalty, and the force converges (to the Dirichlet value, see above)
    assert pens[1] == pytest.approx(pens[0], rel=0.01)
    assert pens[2] == pytest.approx(pens[1], rel=1e-4)
    assert forces[2] == pytest.approx(forces[1], rel=1e-4)


def test_a_block_sliding_under_a_punch_carries_coulomb_friction():
    """Pressed up into a fixed punch and moved sideways, the block slides: F_x = mu F_y on the tool."""
    punch = [[0.55, 1.0], [1.45, 1.0], [1.45, 1.5], [0.55, 1.5]]
    mu = 0.3
    scene = _block(None, punch, {"kind": "node-to-surface", "penalty": 1e4, "friction": mu})
    scene["boundary"][0]["displacement"] = [0.05, 0.01]  # 0.0125 of slip a step: sliding (delta = 1e-4)
    scene["solver"] = dict(TIGHT_SOLVER)  # the base's reaction equals the tool's force to Newton's tolerance
    result = pfemkit.simulate(scene)
    assert result.converged
    fx, fy = result.history["tool_force_x"], result.history["tool_force_y"]
    assert np.all(fy > 0)
    # the friction on the block opposes its motion (+x), so it drags the punch along +x
    np.testing.assert_allclose(fx / fy, mu, rtol=1e-3)
    np.testing.assert_allclose(fx, result.history["reaction_base_x"], rtol=1e-6)  # and the base holds it


def test_the_regularised_friction_law_below_and_at_full_sliding():
    """One node pressed 0.01 into a face: f_T = -mu f_N s / sqrt(s^2 + delta^2) along the face."""
    tool = RigidTool(SQUARE, rake_angle=None, clearance_angle=None, edge_radius=0.0, depth_of_cut=None)
    model = NodeToSurface(penalty=10.0, friction=0.4, slip_regularization=1e-3)
    x_n = np.array([[0.5, 0.99]])
    step = model.begin_step(tool, x_n, np.arange(1), motion=1.0, scale=CloudScale(0.1, 0.1), modulus=1000.0)
    delta = 1e-3 * 0.1
    f_normal = 10.0 * 1000.0 * 0.01
    for shift in (0.1 * delta, delta, 100 * delta):
        x = x_n + np.array([[shift, 0.0]])
        slip = x[0, 0] - x_n[0, 0]  # the shift as the positions carry it
        f = step.forces(x)[0]
        assert f[1] == pytest.approx(f_normal, rel=1e-12)
        # the top face's tangent is (-1, 0): the friction opposes the slip along +x
        assert f[0] == pytest.approx(-0.4 * f_normal * slip / np.hypot(slip, delta), rel=1e-12)
        assert abs(f[0]) <= 0.4 * f[1]  # never beyond Coulomb's cone
