"""The vectorised P1 assembler against skfem's assembly of the same weak forms."""

import numpy as np
import pytest
from scipy.spatial import Delaunay
from skfem import asm

from pfemkit.fem.assembly import P1Assembler, SparsePattern
from pfemkit.fem.forms import (
    Bases,
    internal_force,
    material_tangent,
    scalar_source,
    scalar_vector,
    vector_scalar,
)
from pfemkit.fem.kinematics import to_field


@pytest.fixture(scope="module")
def mesh():
    rng = np.random.default_rng(7)
    points = np.vstack([rng.random((40, 2)), [[0, 0], [1, 0], [0, 1], [1, 1]]])
    return Bases.build(points, Delaunay(points).simplices)


def _dense(a):
    return a.toarray() if hasattr(a, "toarray") else np.asarray(a)


def test_pattern_sums_duplicates():
    pattern = SparsePattern.build(np.array([[0, 1], [1, 2]]), 3)
    blocks = np.array([[[1.0, 2.0], [3.0, 4.0]], [[10.0, 20.0], [30.0, 40.0]]])
    expected = np.array([[1.0, 2.0, 0.0], [3.0, 14.0, 20.0], [0.0, 30.0, 40.0]])
    np.testing.assert_array_equal(pattern.assemble(blocks).toarray(), expected)


def test_deformation_gradient_and_force(mesh):
    rng = np.random.default_rng(1)
    a = P1Assembler(mesh)
    du = 1e-2 * rng.standard_normal(a.n_u)
    g = mesh.vector.interpolate(du).grad[..., 0]
    np.testing.assert_allclose(a.deformation_gradient(du), np.eye(2) + np.moveaxis(g, -1, 0), atol=1e-14)
    P = rng.standard_normal((len(a.tri), 2, 2))
    np.testing.assert_allclose(a.internal_force(P), asm(internal_force, mesh.vector, P=to_field(P)), atol=1e-13)


def test_tangent_blocks(mesh):
    rng = np.random.default_rng(2)
    a = P1Assembler(mesh, pressure=True)
    m = len(a.tri)
    A = rng.standard_normal((m, 2, 2, 2, 2))
    B = rng.standard_normal((m, 2, 2))
    C = rng.standard_normal((m, 2, 2))
    K = a.matrix(a.uu_blocks(A), a.up_blocks(B), a.pu_blocks(C), np.zeros((m, 3, 3))).toarray()
    vec, sca = mesh.vector, mesh.scalar
    n = a.n_u
    np.testing.assert_allclose(K[:n, :n], _dense(asm(material_tangent, vec, A=to_field(A))), atol=1e-12)
    np.testing.assert_allclose(K[:n, n:], _dense(asm(vector_scalar, sca, vec, B=to_field(B))), atol=1e-12)
    np.testing.assert_allclose(K[n:, :n], _dense(asm(scalar_vector, vec, sca, C=to_field(C))), atol=1e-12)
    np.testing.assert_array_equal(K[n:, n:], 0.0)


def test_pressure_operators(mesh):
    rng = np.random.default_rng(3)
    a = P1Assembler(mesh, pressure=True)
    m = len(a.tri)
    g = rng.standard_normal(m)
    np.testing.assert_allclose(a.nodal_source(g), asm(scalar_source, mesh.scalar, g=g[:, None]), atol=1e-13)
    exact, projected = a.pressure_mass_blocks()
    zero = np.zeros((m, 6, 6))
    n = a.n_u
    reference_exact, reference_projected = mesh.pressure_masses()
    np.testing.assert_allclose(a.matrix(zero, pp=exact).toarray()[n:, n:], _dense(reference_exact), atol=1e-14)
    np.testing.assert_allclose(a.matrix(zero, pp=projected).toarray()[n:, n:], _dense(reference_projected), atol=1e-14)
    p = rng.standard_normal(a.n_nodes)
    np.testing.assert_allclose(a.centroid_values(p), mesh.scalar.interpolate(p)[:, 0], atol=1e-14)
