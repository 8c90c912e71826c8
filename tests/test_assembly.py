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


@pytest.mark.parametrize("pressure", [False, True], ids=["displacement", "mixed"])
def test_the_p1_pattern_is_the_general_one_entry_for_entry(pressure):
    """``for_p1`` against ``build`` on the same dof lists, with a node in no element (a row left empty)."""
    rng = np.random.default_rng(3)
    points = rng.random((60, 2))
    tri = Delaunay(points).simplices
    tri = np.where(tri >= 17, tri + 1, tri)  # node 17 belongs to no element
    n = 61
    u = (2 * tri[:, :, None] + np.arange(2)).reshape(-1, 6)
    dofs = np.hstack([u, 2 * n + tri]) if pressure else u
    general = SparsePattern.build(dofs, (3 if pressure else 2) * n)
    fast = SparsePattern.for_p1(tri, n, pressure=pressure)
    assert fast.shape == general.shape
    np.testing.assert_array_equal(fast.indptr, general.indptr)
    np.testing.assert_array_equal(fast.indices, general.indices)
    np.testing.assert_array_equal(fast.slot, general.slot)
    assert general.indptr[2 * 17 + 2] == general.indptr[2 * 17]  # node 17's rows are empty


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


def test_free_block_gathers_the_free_free_block_with_extra_entries(mesh):
    from pfemkit.fem.assembly import FreeBlock

    rng = np.random.default_rng(4)
    a = P1Assembler(mesh)
    K = a.matrix(a.uu_blocks(rng.standard_normal((len(a.tri), 2, 2, 2, 2))))
    free = np.flatnonzero(rng.random(a.n_u) > 0.2)
    block = FreeBlock(K, free)
    assert block.matches(K)
    nodes = rng.choice(a.n_nodes, 5, replace=False)
    rows = np.concatenate([2 * nodes, 2 * nodes + 1, 2 * nodes])
    cols = np.concatenate([2 * nodes, 2 * nodes + 1, 2 * nodes + 1])
    vals = rng.standard_normal(len(rows))
    import scipy.sparse as sp

    expected = (K + sp.coo_matrix((vals, (rows, cols)), shape=K.shape)).toarray()[np.ix_(free, free)]
    np.testing.assert_allclose(block(K, rows, cols, vals).toarray(), expected, atol=1e-12)
    np.testing.assert_allclose(block(K).toarray(), K.toarray()[np.ix_(free, free)], atol=0)
    # an entry outside the pattern (two unconnected nodes) is refused, not dropped
    far = np.argsort(np.linalg.norm(mesh.mesh.p.T - mesh.mesh.p.T[0], axis=1))[-1]
    assert block(K, np.array([0]), np.array([2 * far]), np.array([1.0])) is None
