"""Averaged nodal pressure (ANP) on P1 triangles: the locking-free default.

Bonet & Burton, *Commun. Numer. Meth. Engng* 14 (1998). Volumes are
measured on node patches instead of single elements, which gives the
volumetric constraint one equation per particle (about half as many as
displacement unknowns) instead of one per element (about as many), so
isochoric plastic flow and near-incompressibility no longer lock.

Updated Lagrangian on ``Omega_n``. With element areas ``A_e`` (start of
step) and ``a_e`` (current), node ``a``'s volumes are ``V_a = sum A_e/3``
and ``v_a = sum a_e/3`` over its elements. The particle's elastic volume
ratio is updated *on the particle*, ``Je_a = Je_a^n v_a / V_a``, and its
pressure is ``p_a = U'(Je_a)``. An element's Cauchy stress is

    sigma_e = pbar_e 1 + s_e / (j_e Je_e^n),   pbar_e = mean of p_a over its nodes,

with ``s_e`` the material's deviatoric Kirchhoff stress from ``f_e``. The
volumetric part derives from the potential ``sum_a V_a U(Je_a)``, so its
tangent is exact and symmetric:

    K_vol = G^T B^T diag(U''(Je_a) Je_a^n / V_a) B G + sum_e pbar_e H_e

where ``G`` holds the gradients of ``a_e`` with respect to the node
positions, ``B`` averages element areas to nodes and ``H_e`` is the
(constant) Hessian of a triangle's area. The deviatoric tangent is the
complex-step derivative of the element update (see fem/tangent.py).
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..errors import InadmissibleState
from ..materials.neo_hookean import volumetric_pressure, volumetric_stiffness
from ..mesh.topology import orient_ccw, signed_areas
from ..timing import phase
from .assembly import P1Assembler
from .evaluation import Evaluation, checked_jacobian, head_state
from .kinematics import embed_plane_strain, inv_transpose2
from .tangent import evaluate

# local (x_i, y_{i+1}) pairs of a triangle's area Hessian: d2a/dx_i dy_j = +1/2 for j = i+1
_NEXT = ((0, 1), (1, 2), (2, 0))


@dataclass(frozen=True)
class NodalPressureFormulation:
    """Factory of per-step systems for the averaged-nodal-pressure formulation."""

    name = "nodal-pressure"
    has_pressure = False
    nodal_volume = True

    def system(self, bases, material, state, nodal_Je):
        """The nonlinear system of one step; ``nodal_Je`` are the particles' ``Je``."""
        return NodalPressureSystem(bases, material, state, nodal_Je)


class NodalPressureSystem:
    """Residual and tangent of one step; unknowns are the nodal increments ``du``."""

    def __init__(self, bases, material, state, nodal_Je):
        self.bases, self.material, self.state = bases, material, state
        self.assembler = P1Assembler(bases)
        self.x_n = bases.mesh.p.T.copy()
        # skfem may reorder an element's nodes; signed areas need them counter-clockwise
        self.tri = orient_ccw(self.x_n, bases.mesh.t.T.copy())
        self.n_nodes = self.x_n.shape[0]
        self.n_u = self.assembler.n_u
        self.n_dofs = self.n_u
        m = self.tri.shape[0]
        rows = self.tri.ravel()
        cols = np.repeat(np.arange(m), 3)
        self.B = sp.csr_matrix((np.full(3 * m, 1.0 / 3.0), (rows, cols)), shape=(self.n_nodes, m))
        self.A = self._areas(self.x_n)
        self.V = self.B @ self.A
        self.Je_n = np.asarray(nodal_Je, dtype=float)
        # dof indices of each element's 6 coordinates (x0, y0, x1, y1, x2, y2)
        self.edofs = np.stack([2 * self.tri[:, k // 2] + (k % 2) for k in range(6)], axis=1)
        self._hessian_pattern = self._area_hessian_pattern()
        # sparsity indices of G and of the area Hessians: fixed for the step, built once
        self._g_rows = np.repeat(np.arange(m), 6)
        self._hessian_index = (np.repeat(self.edofs, 6, axis=1).ravel(), np.tile(self.edofs, (1, 6)).ravel())

    def initial_guess(self, pressure):
        """Zero increment."""
        return np.zeros(self.n_dofs)

    def _areas(self, x):
        return signed_areas(x, self.tri)

    def _area_gradient(self, x):
        """``(M, 6)`` gradient of each (signed, CCW-positive) element area."""
        p = x[self.tri]
        g = np.empty((len(self.tri), 6))
        for i in range(3):
            j, k = (i + 1) % 3, (i + 2) % 3
            g[:, 2 * i] = 0.5 * (p[:, j, 1] - p[:, k, 1])
            g[:, 2 * i + 1] = 0.5 * (p[:, k, 0] - p[:, j, 0])
        return g

    def _area_hessian_pattern(self):
        h = np.zeros((6, 6))
        for i, j in _NEXT:
            h[2 * i, 2 * j + 1] += 0.5
            h[2 * j + 1, 2 * i] += 0.5
            h[2 * j, 2 * i + 1] -= 0.5
            h[2 * i + 1, 2 * j] -= 0.5
        return h

    def _deviatoric_piola(self, f2, state, Je_e_n):
        s, new = self.material.update(embed_plane_strain(f2), state)
        P = (s[:, :2, :2] / Je_e_n[:, None, None]) @ inv_transpose2(f2)
        return (P,), (s, new)

    def evaluate(self, z, tangent=True):
        """Internal force (and tangent) at the trial increment ``z``."""
        f2 = self.assembler.deformation_gradient(z)
        j = checked_jacobian(f2)
        m = f2.shape[0]
        x = self.x_n + z.reshape(-1, 2)
        a = self.A * j  # current areas; j > 0 was checked above
        theta = (self.B @ a) / self.V
        Je_nodes = self.Je_n * theta
        if np.any(Je_nodes <= 0) or not np.all(np.isfinite(Je_nodes)):
            raise InadmissibleState("non-positive nodal volume")
        kappa = self.material.bulk_modulus
        p_nodes = volumetric_pressure(Je_nodes, kappa)
        p_bar = self.B.T @ p_nodes  # B^T carries the 1/3 weights: the mean over the 3 nodes
        Je_e_n = self.state.Je
        with phase("constitutive"):
            (P,), derivatives, (s, new) = evaluate(self._deviatoric_piola, f2, self.state, Je_e_n, tangent=tangent)
        g = self._area_gradient(x)
        force = self.assembler.internal_force(P)
        np.add.at(force, self.edofs, p_bar[:, None] * g)
        K = None
        if tangent:
            n = self.n_u
            K_dev = self.assembler.matrix(self.assembler.uu_blocks(derivatives[0]))
            G = sp.csr_matrix((g.ravel(), (self._g_rows, self.edofs.ravel())), shape=(m, n))
            BG = (self.B @ G).tocsr()
            weight = volumetric_stiffness(Je_nodes, kappa) * self.Je_n / self.V
            K_vol = BG.T @ sp.diags(weight) @ BG
            hv = p_bar[:, None, None] * self._hessian_pattern[None]
            K_geo = sp.coo_matrix((hv.ravel(), self._hessian_index), shape=(n, n))
            K = (K_dev + K_vol + K_geo).tocsr()
        Je_e = j * Je_e_n
        sigma = s[:m].real / Je_e[:, None, None] + p_bar[:, None, None] * np.eye(3)
        state = head_state(new, m)
        return Evaluation(force, K, sigma, state, j, nodal_Je=Je_nodes, nodal_pressure=p_nodes)
