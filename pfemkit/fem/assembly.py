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

    @classmethod
    def for_p1(cls, tri, n_nodes, *, pressure=False):
        """The pattern :meth:`build` gives for P1 displacements (and a P1 pressure) on ``tri (M, 3)``.

        The dofs are those of :class:`P1Assembler`: ``2 i + c`` for the two
        displacement components of node ``i``, then ``2 n + i`` for its
        pressure. Every dof of a node couples to every dof of the nodes it
        shares an element with, so the pattern is the node graph's times the
        dofs per node: the sort runs over the ``9 M`` node pairs instead of
        the ``(6 M)^2 / M`` or ``81 M`` dof pairs (five times faster on a
        6k-unknown cutting mesh); the entries are in the same order.
        """
        tri = np.asarray(tri, dtype=np.int64)
        m, n = len(tri), int(n_nodes)
        pair_rows = np.repeat(tri, 3, axis=1).ravel()
        pair_cols = np.tile(tri, (1, 3)).ravel()
        keys, pair_slot = np.unique(pair_rows * n + pair_cols, return_inverse=True)
        neighbours = keys % n
        node_ptr = np.searchsorted(keys // n, np.arange(n + 1))
        degree = np.diff(node_ptr)
        rank = pair_slot.ravel() - node_ptr[pair_rows]  # of the pair's column node in its row node's list
        per_node = 3 if pressure else 2
        n_dofs = per_node * n
        # one row's columns for node i: 2j, 2j + 1 for its neighbours j in order, then 2n + j
        owner = np.repeat(np.arange(n), degree)
        within = np.arange(len(keys)) - node_ptr[owner]
        start = per_node * node_ptr[owner]
        template = np.empty(per_node * len(keys), dtype=np.int64)
        template[start + 2 * within] = 2 * neighbours
        template[start + 2 * within + 1] = 2 * neighbours + 1
        if pressure:
            template[start + 2 * degree[owner] + within] = 2 * n + neighbours
        row_node = np.concatenate([np.repeat(np.arange(n), 2)] + ([np.arange(n)] if pressure else []))
        lengths = per_node * degree[row_node]
        indptr = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
        offsets = np.repeat(per_node * node_ptr[row_node] - indptr[:-1], lengths)
        indices = template[offsets + np.arange(indptr[-1])]
        # the element's local dofs: (x, y) of its three nodes, then their pressures
        local_node = np.array([0, 0, 1, 1, 2, 2] + ([0, 1, 2] if pressure else []))
        local_comp = np.array([0, 1] * 3 + ([2] * 3 if pressure else []))
        k = len(local_node)
        dof = np.where(local_comp < 2, 2 * tri[:, local_node] + local_comp, 2 * n + tri[:, local_node])
        pair = (3 * local_node[:, None] + local_node[None, :]).ravel()  # (a, b) pair of each (l, m)
        rank_lm = rank.reshape(m, 9)[:, pair].reshape(m, k, k)
        row_degree = degree[tri[:, local_node]][:, :, None]
        comp_m = local_comp[None, None, :]
        position = np.where(comp_m < 2, 2 * rank_lm + comp_m, 2 * row_degree + rank_lm)
        slot = (indptr[dof][:, :, None] + position).ravel()
        return cls((n_dofs, n_dofs), indices, indptr, slot)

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
        self.n_dofs = self.n_u + (self.n_nodes if pressure else 0)
        # (the dofs of an element: its u_dofs, then n_u + tri with a pressure)
        self.pattern = SparsePattern.for_p1(self.tri, self.n_nodes, pressure=pressure)

    def deformation_gradient(self, du):
        """``I + grad du`` per element, ``(M, 2, 2)``."""
        u = du[self.u_dofs].reshape(-1, 3, 2)
        return np.eye(2) + np.matmul(u.transpose(0, 2, 1), self.dN)  # sum_a u[a, i] dN[a, j]

    def centroid_values(self, nodal):
        """A nodal P1 field at the element centroids (the mean of its three nodes)."""
        return nodal[self.tri].mean(axis=1)

    def internal_force(self, P):
        """``int P : grad v`` for the first Piola stress ``P (M, 2, 2)``: ``(n_u,)``."""
        fe = self._contract(P, self.weights)
        return np.bincount(self.u_dofs.ravel(), weights=fe.ravel(), minlength=self.n_u)

    def _contract(self, T, weights):
        """``weights T[i, j] dN[a, j]`` per element as ``(M, 3, 2)`` (index order ``a, i``)."""
        return np.matmul(self.dN, T.transpose(0, 2, 1)) * weights[:, None, None]

    def nodal_source(self, g):
        """``int g q`` for an element-constant ``g (M,)``: ``(n_nodes,)``."""
        fe = np.repeat((self.weights * g / 3.0)[:, None], 3, axis=1)
        return np.bincount(self.tri.ravel(), weights=fe.ravel(), minlength=self.n_nodes)

    def uu_blocks(self, A):
        """Element matrices ``int grad v : A : grad u`` ``(M, 6, 6)`` for ``A = dP/dF (M, 2, 2, 2, 2)``."""
        m = len(self.weights)
        # K[a i, b k] = w dN[a, j] A[i, j, k, l] dN[b, l] as two batched matmuls: first the
        # element force of each perturbation (k, l), then its product with dN[b, l]
        # (a four-operand einsum is several times slower)
        Aw = A * self.weights[:, None, None, None, None]
        fe = np.matmul(self.dN[:, None], Aw.reshape(m, 2, 2, 4))  # (m, i, a, k l)
        k = np.matmul(fe.reshape(m, 12, 2), self.dN.transpose(0, 2, 1)).reshape(m, 2, 3, 2, 3)
        return k.transpose(0, 2, 1, 4, 3).reshape(m, 6, 6)

    def up_blocks(self, B):
        """Element matrices ``int (B : grad v) p`` ``(M, 6, 3)``: rows displacement, columns pressure.

        The three columns are equal (the pressure's shape functions are 1/3 at
        the centroid), so this is returned as a broadcast view.
        """
        k = self._contract(B, self.weights / 3.0).reshape(-1, 6, 1)
        return np.broadcast_to(k, (k.shape[0], 6, 3))

    def pu_blocks(self, C):
        """Element matrices ``int q (C : grad u)`` ``(M, 3, 6)``: rows pressure, columns displacement (a view)."""
        k = self._contract(C, self.weights / 3.0).reshape(-1, 1, 6)
        return np.broadcast_to(k, (k.shape[0], 3, 6))

    def pressure_mass_blocks(self):
        """Exact P1 mass and its centroid-rule (projected) counterpart, per element ``(M, 3, 3)`` each."""
        w = self.weights[:, None, None]
        return w * _P1_MASS, np.repeat(w / 9.0, 3, axis=1).repeat(3, axis=2)

    def matrix(self, uu, up=None, pu=None, pp=None):
        """The global CSR matrix from element blocks (displacement only, or all four for mixed)."""
        if not self.pressure:
            return self.pattern.assemble(uu)
        m = len(self.tri)
        k = np.empty((m, 9, 9))
        k[:, :6, :6] = uu
        k[:, :6, 6:] = 0.0 if up is None else up
        k[:, 6:, :6] = 0.0 if pu is None else pu
        k[:, 6:, 6:] = 0.0 if pp is None else pp
        return self.pattern.assemble(k)


class FreeBlock:
    """The free-free block of CSR matrices that share one sparsity pattern, by a gather.

    Newton solves ``K[free][:, free] dz = -R[free]`` every iteration with the
    same pattern; fancy-indexing the CSR twice each time costs as much as
    assembling it. This precomputes which stored entries survive and where
    extra entries (contact, follower-load triplets) land.
    """

    def __init__(self, matrix, free):
        n = matrix.shape[0]
        self.indptr_full = matrix.indptr.copy()
        self.indices_full = matrix.indices.copy()
        rows = np.repeat(np.arange(n), np.diff(matrix.indptr))
        self.keys = rows.astype(np.int64) * n + matrix.indices
        renumber = np.full(n, -1, dtype=np.int64)
        renumber[free] = np.arange(len(free))
        keep = (renumber[rows] >= 0) & (renumber[matrix.indices] >= 0)
        self.keep = np.flatnonzero(keep)
        counts = np.bincount(renumber[rows[self.keep]], minlength=len(free))
        self.indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        self.indices = renumber[matrix.indices[self.keep]]
        self.shape = (len(free), len(free))
        self.n = n

    def matches(self, matrix):
        """Whether ``matrix`` has the pattern this was built for."""
        return (
            matrix.shape[0] == self.n
            and np.array_equal(matrix.indptr, self.indptr_full)
            and np.array_equal(matrix.indices, self.indices_full)
        )

    def __call__(self, matrix, rows=None, cols=None, values=None):
        """``(matrix + coo(values, (rows, cols)))[free][:, free]`` as CSR; ``None`` if an extra entry
        falls outside the pattern."""
        data = matrix.data
        if rows is not None and len(rows):
            position = np.searchsorted(self.keys, rows.astype(np.int64) * self.n + cols)
            position = np.minimum(position, len(self.keys) - 1)
            if not np.array_equal(self.keys[position], rows.astype(np.int64) * self.n + cols):
                return None
            data = data + np.bincount(position, weights=values, minlength=len(data))
        return sp.csr_matrix((data[self.keep], self.indices, self.indptr), shape=self.shape)
