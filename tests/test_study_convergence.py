"""A study whose answer is known: its errors fall as the spacing shrinks, and its reference is that answer.

An elastic block, 1 x 0.5 mm, is pushed against a rigid frictionless wall
(a polygon tool) by its clamped left side (u_x = u, u_y = 0); top and bottom
are free. With u = 2e-6 mm the finite-strain answer is the linear one to
about 1e-6 relative, and the wall's force is ``F = K u``. ``K`` comes from
an independent computation written here: plane-strain linear elasticity on
P2 elements (scikit-fem directly, not pfemkit's assembly), on three nested
grids, Richardson-extrapolated at their own observed order. Its clamped-free
corners are singular (displacements ~ r^0.71 for nu = 0.3), so P1 forces
converge at about h^1.4, not h^2.

The study runs the whole PFEM loop (alpha shape, Delaunay remesh, contact,
transfer every step) at four spacings on Dask, and measures the force over
the last half of the run, when the displacement is held.
"""

import math

import numpy as np
import pytest
from conftest import TIGHT_SOLVER

from pfemkit.studies.work_precision import study

E, NU, LENGTH, HEIGHT = 210000.0, 0.3, 1.0, 0.5
PUSH = 2e-6  # mm: small enough that the neo-Hookean block answers as a linear one
SPACINGS = [0.1, 0.05, 0.025, 0.0125]
WALL = [[LENGTH, -HEIGHT], [1.5 * LENGTH, -HEIGHT], [1.5 * LENGTH, 2 * HEIGHT], [LENGTH, 2 * HEIGHT]]
"""The tool: touching the block's right side from the start, and covering all of it."""
HOLD = [[0.0, 0.0], [0.5, 1.0], [1.0, 1.0]]
"""The push ramps over the first half of the run and is held over the second, where the study measures."""


def push_scene(spacing):
    return {
        "name": "elastic-push",
        "material": {"model": "neo-hookean", "E": E, "nu": NU},
        "domain": {"rectangle": {"origin": [0.0, 0.0], "size": [LENGTH, HEIGHT]}, "spacing": spacing, "layout": "grid"},
        "tool": {"polygon": WALL},
        "strategies": {
            "boundary": {"kind": "alpha-1", "alpha": 1.3},
            "remesh": "delaunay",
            # a stiff penalty: its compliance (h / (1e4 L) of the push) is not the error measured here
            "contact": {"kind": "node-to-surface", "method": "penalty", "penalty": 1e4},
        },
        "boundary": [{"name": "platen", "select": {"x": 0.0}, "displacement": [PUSH, 0.0], "amplitude": HOLD}],
        "time": {"steps": 10, "t_end": 1.0},
        "output": {"every": 10},
        "solver": dict(TIGHT_SOLVER),  # the algebraic error far below the discretisation's 3e-4
    }


def linear_elastic_wall_force(cells):
    """The wall's force per unit push, P2 on a ``2 cells x cells`` grid (an independent solve)."""
    from scipy.sparse.linalg import spsolve
    from skfem import Basis, ElementTriP2, ElementVector, MeshTri, asm, condense
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    mesh = MeshTri.init_tensor(np.linspace(0.0, LENGTH, 2 * cells + 1), np.linspace(0.0, HEIGHT, cells + 1))
    basis = Basis(mesh, ElementVector(ElementTriP2()))
    stiffness = asm(linear_elasticity(*lame_parameters(E, NU)), basis)
    clamped = basis.get_dofs(lambda x: np.isclose(x[0], 0.0))
    left, left_x = clamped.all(), clamped.all("u^1")
    right_x = basis.get_dofs(lambda x: np.isclose(x[0], LENGTH)).all("u^1")
    u = np.zeros(stiffness.shape[0])
    u[left_x] = 1.0
    A, b, _, free = condense(stiffness, x=u, D=np.union1d(left, right_x))
    u[free] = spsolve(A.tocsc(), b, permc_spec="MMD_AT_PLUS_A")
    return -(stiffness @ u)[right_x].sum()


@pytest.fixture(scope="module")
def wall_stiffness():
    """K, extrapolated from P2 solves on 16, 32 and 64 cells (observed order measured: 1.41)."""
    f16, f32, f64 = (linear_elastic_wall_force(n) for n in (16, 32, 64))
    order = math.log2((f16 - f32) / (f32 - f64))
    assert 1.3 < order < 1.5  # the clamped-free corner's 2 x 0.71; a wrong oracle shows here
    return f64 - (f32 - f64) / (2**order - 1)  # measured: 116789.6 N/mm per mm


def test_a_study_s_error_falls_as_the_spacing_shrinks_and_its_reference_is_the_known_force(tmp_path, wall_stiffness):
    exact = wall_stiffness * PUSH
    result = study(push_scene(SPACINGS[0]), "domain.spacing", SPACINGS, ["pfem"], str(tmp_path), workers=2)
    rows = sorted(result.rows, key=lambda r: -r["value"])  # coarse to fine
    assert all(r["converged"] for r in rows), [r["message"] for r in rows]
    against_exact = [abs(r["cutting_force"] - exact) / exact for r in rows]
    # measured: 0.22, 0.13, 0.044, 0.018 %
    assert all(a > b for a, b in zip(against_exact, against_exact[1:])), against_exact
    assert against_exact[-1] < 3e-4
    # the study's own errors, against its reference, fall too (measured: 0.22, 0.12, 0.038, 0.012 %)
    errors = [r["force_error"] for r in rows]
    assert all(a > b for a, b in zip(errors, errors[1:])), errors
    # and that reference is the extrapolated force, which the study's own uncertainty band places
    # within reach of the known force (measured: 0.006 % off, grid convergence index 0.015 %)
    grid = result.convergence["pfem"]["cutting_force"]
    assert result.reference["force_reference"] == "extrapolated"
    assert 1.0 < grid.order < 2.0  # measured: 1.64
    assert abs(result.reference["cutting_force"] - exact) / exact < grid.gci_fine
