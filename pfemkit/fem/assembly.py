"""Vectorised assembly on P1 triangles with a sparsity pattern built once per mesh.

The bases come from scikit-fem (:class:`~pfemkit.fem.forms.Bases`); this
module reuses their arrays (element nodes, shape-function gradients at the
centroid, quadrature weights) to assemble the step's forces and tangents
without skfem's per-form overhead. Every Newton iteration of a step
assembles on the same mesh, so the index arithmetic (which global entry
each element entry adds to) is done once, in the constructor, and each
assembly is then one ``einsum`` over all elements and one ``bincount``.
``tests/test_assembly.py`` checks every operator against ``skfem.asm`` of
the weak forms in :mod:`pfemkit.fem.forms`.

Dof numbering follows skfem's ``ElementVector(ElementTriP1())``: node ``a``
owns displacement dofs ``2a`` and ``2a + 1``; a pressure field, when present,
follows at ``n_u + a``.
"""

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

# exact P1 mass on a triangle of unit area: (1 + delta_ab) / 12
_P1_MASS = (np.ones((3, 3)) + np.eye(3)) / 12.0


@dataclass(frozen=True)
class SparsePattern:
    """Where each entry of the element matrices ``(M, k, k)`` lands in a CSR matrix."""

    shape: tuple
    indices: np.ndarray
    indptr: np.ndarray
    slot: np.ndarray = field(repr=False)

    @classmethod
    def build(cls, element_dofs, n):
        """Pattern of ``n x n`` matrices assembled from element dof lists ``(M, k)``."""
        m, k = element_dofs.shape
        rows = np.repeat(element_dofs, k, axis=1).ravel().astype(np.int64)
        cols = np.tile(element_dofs, (1, k)).ravel().astype(np.int64)
        keys, slot = np.unique(rows * n + cols, return_inverse=True)
        indptr = np.searchsorted(keys // n, np.arange(n + 1)).astype(np.int64)
        return cls((n, n), (keys % n).astype(np.int64), indptr, slot.ravel())

    def assemble(self, element_matrices):
        """The CSR sum of ``element_matrices (M, k, k)``."""
        data = np.bincount(self.slot, weights=np.ravel(element_matrices), minlength=len(self.indices))
        return sp.csr_matrix((data, self.indices, self.indptr), shape=self.shape)


class P1Assembler:
    """Forces, tangents and pressure operators of one P1 mesh (one point per element).

    ``bases`` is a :class:`~pfemkit.fem.forms.Bases`; ``pressure`` adds a
    nodal P1 pressure field after the displacements, for mixed formulations.
    """

    def __init__(self, bases, *, pressure=False):
        mesh = bases.mesh
        self.tri = mesh.t.T.astype(np.int64)  # skfem's node order, which its bases use
        self.n_nodes = mesh.p.shape[1]
        self.n_u = 2 * self.n_nodes
        self.weights = bases.vector.dx[:, 0].copy()  # centroid rule: the element areas
        # scalar shape-function gradients at the centroid, (M, 3 nodes, 2)
        self.dN = np.stack([bases.scalar.basis[a][0].grad[:, :, 0].T for a in range(3)], axis=1)
        self.u_dofs = (2 * self.tri[:, :, None] + np.arange(2)).reshape(-1, 6)
        self.pressure = pressure
        if pressure:
            dofs = np.hstack([self.u_dofs, self.n_u + self.tri])
            self.n_dofs = self.n_u + self.n_nodes
        else:
            dofs = self.u_dofs
            self.n_dofs = self.n_u
        self.pattern = SparsePattern.build(dofs, self.n_dofs)

    def deformation_gradient(self, du):
        """``I + grad du`` per element, ``(M, 2, 2)``."""
        u = du[self.u_dofs].reshape(-1, 3, 2)
        return np.eye(2) + np.einsum("mai,maj->mij", u, self.dN)

    def centroid_values(self, nodal):
        """A nodal P1 field at the element centroids (the mean of its three nodes)."""
        return nodal[self.tri].mean(axis=1)

    def internal_force(self, P):
        """``int P : grad v`` for the first Piola stress ``P (M, 2, 2)``: ``(n_u,)``."""
        fe = np.einsum("m,mij,maj->mai", self.weights, P, self.dN)
        return np.bincount(self.u_dofs.ravel(), weights=fe.ravel(), minlength=self.n_u)

    def nodal_source(self, g):
        """``int g q`` for an element-constant ``g (M,)``: ``(n_nodes,)``."""
        fe = np.repeat((self.weights * g / 3.0)[:, None], 3, axis=1)
        return np.bincount(self.tri.ravel(), weights=fe.ravel(), minlength=self.n_nodes)

    def uu_blocks(self, A):
        """Element matrices ``int grad v : A : grad u`` ``(M, 6, 6)`` for ``A = dP/dF (M, 2, 2, 2, 2)``."""
        m = len(self.weights)
        # K[a i, b k] = w dN[a, j] A[i, j, k, l] dN[b, l], as two batched matmuls over (i, k) pairs
        # (a four-operand einsum is several times slower)
        Aw = (A * self.weights[:, None, None, None, None]).transpose(0, 1, 3, 2, 4).reshape(m, 4, 2, 2)
        t = np.matmul(self.dN[:, None], np.matmul(Aw, self.dN.transpose(0, 2, 1)[:, None]))
        return t.reshape(m, 2, 2, 3, 3).transpose(0, 3, 1, 4, 2).reshape(m, 6, 6)

    def up_blocks(self, B):
        """Element matrices ``int (B : grad v) p`` ``(M, 6, 3)``: rows displacement, columns pressure."""
        k = np.einsum("m,mij,maj->mai", self.weights / 3.0, B, self.dN).reshape(-1, 6, 1)
        return np.repeat(k, 3, axis=2)

    def pu_blocks(self, C):
        """Element matrices ``int q (C : grad u)`` ``(M, 3, 6)``: rows pressure, columns displacement."""
        k = np.einsum("m,mkl,mbl->mbk", self.weights / 3.0, C, self.dN).reshape(-1, 1, 6)
        return np.repeat(k, 3, axis=1)

    def pressure_mass_blocks(self):
        """Exact P1 mass and its centroid-rule (projected) counterpart, per element ``(M, 3, 3)`` each."""
        w = self.weights[:, None, None]
        return w * _P1_MASS, np.repeat(w / 9.0, 3, axis=1).repeat(3, axis=2)

    def matrix(self, uu, up=None, pu=None, pp=None):
        """The global CSR matrix from element blocks (displacement only, or all four for mixed)."""
        if not self.pressure:
            return self.pattern.assemble(uu)
        m = len(self.tri)
        k = np.zeros((m, 9, 9))
        k[:, :6, :6] = uu
        if up is not None:
            k[:, :6, 6:] = up
        if pu is not None:
            k[:, 6:, :6] = pu
        if pp is not None:
            k[:, 6:, 6:] = pp
        return self.pattern.assemble(k)
