"""The Newton correction that solves the contact exactly on the linearised body.

Oracle: the piecewise-linear problem (linear springs pressed against a wall)
solved by enumerating every active set, which shares no code with the
semi-smooth iteration under test.
"""

import itertools

import numpy as np
import pytest
import scipy.sparse as sp

from pfemkit.fem import linear
from pfemkit.fem.contact_direction import condensed_direction
from pfemkit.strategies import CloudScale
from pfemkit.strategies.node_to_surface import NodeToSurface
from pfemkit.tool import RigidTool


class _Springs:
    """``n`` particles on a line of springs above a wall ``y = 0``: the problem the Newton solver sees.

    Each particle is tied to its neighbours and to a fixed anchor above it; the
    contact is penalty contact with a wide wall below (its top face). All dofs are free
    and there is no pressure field.
    """

    def __init__(self, heights):
        n = len(heights)
        self.x_n = np.column_stack([np.linspace(0.2, 0.8, n), heights])
        self.n_u = 2 * n
        self.free = np.arange(2 * n)
        self.contact = _contact(self.x_n)
        rng = np.random.default_rng(3)
        A = rng.normal(size=(2 * n, 2 * n))
        self.K_material = A @ A.T + 2 * n * np.eye(2 * n)  # SPD, as the material tangent
        self.load = rng.normal(size=2 * n) * 3.0
        self.load[1::2] = -np.abs(self.load[1::2]) - 40.0  # every particle pushed down, toward the wall


def _contact(x_n):
    wall = np.array([[-10.0, -10.0], [10.0, -10.0], [10.0, 0.0], [-10.0, 0.0]])  # its top face is the wall
    tool = RigidTool(wall, rake_angle=None, clearance_angle=None, edge_radius=0.0, depth_of_cut=None)
    model = NodeToSurface(penalty=1.0)  # k = 100 with modulus 100: comparable to the springs
    return model.begin_step(tool, x_n, np.arange(len(x_n)), motion=1.0, scale=CloudScale(0.1, 0.1), modulus=100.0)


def _enumerated(problem):
    """The exact solution of ``K_m du = load + f_c(x_n + du)`` by trying every active set."""
    n = problem.n_u // 2
    k = 100.0
    for active in itertools.product([False, True], repeat=n):
        K = problem.K_material.copy()
        rhs = problem.load.copy()
        for i in np.flatnonzero(active):  # f_y = k (-(y_n + du_y)) on an active particle
            K[2 * i + 1, 2 * i + 1] += k
            rhs[2 * i + 1] -= k * problem.x_n[i, 1]
        du = np.linalg.solve(K, rhs)
        y = problem.x_n[:, 1] + du[1::2]
        if np.all((y < 0) == np.array(active)):
            return du
    raise AssertionError("no consistent active set")


def test_the_contact_exact_correction_solves_the_piecewise_linear_problem():
    heights = np.array([0.3, 0.05, 0.01, 0.2, -0.002])  # one already pressed in, others to come
    problem = _Springs(heights)
    z = np.zeros(problem.n_u)
    f_c, (rows, cols, vals) = problem.contact.forces(problem.x_n)
    J = np.zeros((problem.n_u, problem.n_u))
    np.add.at(J, (rows, cols), vals)
    K = problem.K_material - J  # the tangent Newton factorises: material minus contact
    R = problem.K_material @ z - problem.load - f_c
    exact, plain = condensed_direction(problem, z, -R, linear.factorize(sp.csc_matrix(K)))
    reference = _enumerated(problem)
    np.testing.assert_allclose(exact, reference, rtol=1e-10, atol=1e-12)
    # the plain correction is K^-1 (-R): it knows only the particle already in contact
    np.testing.assert_allclose(plain, np.linalg.solve(K, -R), rtol=1e-12)
    assert np.abs(plain - reference).max() > 1e-2  # so the test can tell the two apart
    y = problem.x_n[:, 1] + exact[1::2]
    assert (y < 0).sum() >= 2  # contact was gained along the way


def test_a_correction_along_which_the_contact_stays_linear_is_the_plain_one():
    heights = np.array([0.5, 0.6, 0.7])  # far above the wall: nothing can touch it
    problem = _Springs(heights)
    problem.load[1::2] = -1.0
    K = problem.K_material
    R = -problem.load
    exact, plain = condensed_direction(problem, np.zeros(problem.n_u), -R, linear.factorize(sp.csc_matrix(K)))
    assert exact is plain


@pytest.mark.slow
def test_the_search_along_the_contact_exact_correction_reaches_the_same_cut_in_no_more_iterations(monkeypatch):
    """60 steps of the README main job with the first attempt's energy search along the contact-exact
    correction (the default) and along the plain correction alone.

    Each step converges to the same solution, so the forces must agree to the Newton tolerance,
    and the search along the contact-exact correction must not cost iterations. Measured: ITER_EXACT
    against ITER_PLAIN Newton iterations (over whole runs: docs/formulation.md, "Searching along
    the contact-exact correction").
    """
    import os

    import pfemkit
    from pfemkit.fem import newton

    scene = pfemkit.load_scene(
        os.path.join(os.path.dirname(__file__), "..", "examples", "cutting_pfem_alpha1.toml"),
        ["time.steps=60", "time.t_end=0.6", "output.vtk=false"],
    )
    assert newton.SEARCH_ALONG_CONTACT_EXACT is True
    exact = pfemkit.simulate(scene).history
    monkeypatch.setattr(newton, "SEARCH_ALONG_CONTACT_EXACT", False)
    plain = pfemkit.simulate(scene).history
    tolerance = scene.solver.residual_tolerance * np.abs(plain["tool_force_x"]).max()
    np.testing.assert_allclose(exact["tool_force_x"], plain["tool_force_x"], atol=tolerance)
    np.testing.assert_allclose(exact["tool_force_y"], plain["tool_force_y"], atol=tolerance)
    spent = lambda h: float((h["newton_iterations"] + h["newton_failed"]).sum())  # noqa: E731
    assert spent(exact) <= spent(plain), (spent(exact), spent(plain))


def _kinked(start, slope_outside):
    """``q`` with ``g(d) = d - start + q(d)`` (``W = 1``) equal to ``d`` on ``|d| <= 1`` and of slope ``slope_outside`` beyond.

    From ``d = start`` outside the kink the semi-smooth step lands far on the
    other side, and from there it comes back: undamped, the iteration cycles
    between the two flat branches and never reaches the root ``d = 0``.
    """

    def kink(d):
        return np.where(np.abs(d) <= 1.0, d, np.sign(d) * (1.0 + slope_outside * (np.abs(d) - 1.0)))

    def q_and_slope(d):
        slope = np.where(np.abs(d) <= 1.0, 1.0, slope_outside)
        return kink(d) - d + start, np.diag(slope - 1.0)

    return q_and_slope


def test_a_cycling_semi_smooth_step_is_damped_to_the_root():
    from pfemkit.fem import contact_direction

    start, W, order = np.array([3.0]), np.eye(1), np.array([0])
    q_and_slope = _kinked(start, 0.05)
    d, seen = start.copy(), []  # the undamped iteration: 3 -> -19 -> 19 -> -19 ...
    for _ in range(6):
        q, dq = q_and_slope(d)
        d = d - (d - start + q) / (1.0 + dq[0, 0])
        seen.append(float(d[0]))
    np.testing.assert_allclose(seen, [-19.0, 19.0, -19.0, 19.0, -19.0, 19.0])
    settled = contact_direction._settle(start, W, order, q_and_slope)
    assert settled is not None
    d_root, _ = settled
    assert abs(d_root[0]) < 1e-12


def test_a_mismatch_below_the_positions_round_off_counts_as_settled():
    """Near convergence the contact forces see the positions' round-off, not the correction.

    As in a cut at 5.5 mm from the origin: corrections of 1e-12 mm, a flexibility of 1e-4 mm/N
    and a force residual that flips by 4e-12 N from one evaluation to the next whatever the
    correction does, so the mismatch ``g`` stays at 4e-16 mm: below the positions' resolution
    (8 eps 5.5 mm = 1e-14), and above any tolerance relative to the correction.
    """
    from pfemkit.fem import contact_direction

    start, W, order = np.array([1e-12, -2e-12]), np.eye(2) * 1e-4, np.array([0, 1])
    calls = []

    def flipping(d):
        calls.append(1)
        return np.array([4e-12, -3e-12]) * (-1.0) ** len(calls), np.zeros((2, 2))

    # without the resolution the damped iteration chases the noise, halving g each pass
    assert contact_direction._settle(start, W, order, flipping) is not None
    assert len(calls) > 40
    calls.clear()
    settled = contact_direction._settle(start, W, order, flipping, resolution=8 * np.finfo(float).eps * 5.5)
    assert len(calls) == 1  # settled at the start
    np.testing.assert_allclose(settled[0], start, atol=1e-15)


def test_a_small_system_without_a_root_gives_up_after_its_evaluation_budget():
    """A contact that never settles falls back on the plain correction at a bounded cost.

    ``g(d) = 1 + |d|`` has no root: the damped semi-smooth iteration halves its step again and
    again. It must stop after :data:`MAX_EVALUATIONS` contact evaluations, not run its 30
    iterations of 11 halvings each.
    """
    from pfemkit.fem import contact_direction

    start, W, order = np.array([3.0]), np.eye(1), np.array([0])
    calls = []

    def rootless(d):
        calls.append(1)
        return start - d + 1.0 + np.abs(d), np.diag(np.where(d >= 0.0, 1.0, -1.0) - 1.0)

    assert contact_direction._settle(start, W, order, rootless) is None
    assert len(calls) == contact_direction.MAX_EVALUATIONS
