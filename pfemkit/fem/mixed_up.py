"""Locking-free mixed u-p formulation, P1-P1 with polynomial pressure projection.

Unknowns: nodal displacement increments ``du`` and a nodal Cauchy pressure
``p`` (an independent field). With ``f = I + grad du`` on ``Omega_n``:

    R_u = int P : grad v,        P = det(f) (p 1 + s/Je) f^{-T}
    R_p = (1/h) int q (U'(Je) - p) - (1/h) (c kappa/mu) int (p - Pi p)(q - Pi q)

``Pi`` is the element-mean (L2) projection: the stabilisation of Dohrmann &
Bochev (IJNMF 46, 2004) that makes equal-order P1-P1 inf-sup stable without
any mesh-dependent parameter; ``c`` (``formulation.stabilization``, default
1) scales it. The pressure equations are multiplied by ``kappa/h`` (``h`` a
mean element size) so that both residual blocks have units of force per unit
thickness; this changes no solution. The pressure is solved for at every
step: it is not state carried by the particles.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from skfem import asm

from ..materials.neo_hookean import volumetric_pressure
from .evaluation import Evaluation, checked_jacobian, head_state
from .forms import internal_force, material_tangent, scalar_source, scalar_vector, vector_scalar
from .kinematics import det2, embed_plane_strain, inv_transpose2, to_field
from .tangent import evaluate


@dataclass(frozen=True)
class MixedUPFormulation:
    """Factory of per-step systems for the stabilised P1-P1 mixed formulation."""

    stabilization: float = 1.0

    name = "mixed-up"
    has_pressure = True

    def __post_init__(self):
        if not self.stabilization > 0:
            raise ValueError("stabilization must be positive")

    nodal_volume = False

    def system(self, bases, material, state, nodal_Je=None):
        """The nonlinear system of one step on ``bases`` from element ``state``."""
        return MixedUPSystem(bases, material, state, self.stabilization)


class MixedUPSystem:
    """Residual and tangent of one step; unknowns ``[du (2N), p (N)]``."""

    def __init__(self, bases, material, state, stabilization):
        self.bases, self.material, self.state = bases, material, state
        self.n_u = bases.vector.N
        self.n_dofs = self.n_u + bases.scalar.N
        kappa, mu = material.bulk_modulus, material.shear_modulus
        self.h = float(np.sqrt(np.mean(bases.areas)))
        exact, projected = bases.pressure_masses()
        stab = stabilization * kappa / mu
        self.K_pp = (-(exact + stab * (exact - projected)) / self.h).tocsr()

    def initial_guess(self, pressure):
        """Zero increment and the particles' last pressure."""
        z = np.zeros(self.n_dofs)
        if pressure is not None:
            z[self.n_u :] = pressure
        return z

    def _piola(self, f2, state, p_centroid):
        s, new = self.material.update(embed_plane_strain(f2), state)
        sigma = s / new.Je[:, None, None] + p_centroid[:, None, None] * np.eye(3)
        fit = inv_transpose2(f2)
        P = det2(f2)[:, None, None] * sigma[:, :2, :2] @ fit
        g = volumetric_pressure(new.Je, self.material.bulk_modulus)
        return (P, g), (sigma, new)

    def evaluate(self, z, tangent=True):
        """Internal force (and tangent) at the trial ``z = [du, p]``."""
        du, p = z[: self.n_u], z[self.n_u :]
        f2 = self.bases.deformation_gradient(du)
        j = checked_jacobian(f2)
        m = f2.shape[0]
        p_c = np.asarray(self.bases.scalar.interpolate(p))[:, 0]
        (P, g), derivatives, (sigma, new) = evaluate(self._piola, f2, self.state, p_c, tangent=tangent)
        vec, sca = self.bases.vector, self.bases.scalar
        f_u = asm(internal_force, vec, P=to_field(P))
        f_p = asm(scalar_source, sca, g=g[:, None]) / self.h + self.K_pp @ p
        K = None
        if tangent:
            A, C = derivatives
            B = j[:, None, None] * inv_transpose2(f2)
            K_uu = asm(material_tangent, vec, A=to_field(A))
            K_up = asm(vector_scalar, sca, vec, B=to_field(B))
            K_pu = asm(scalar_vector, vec, sca, C=to_field(C)) / self.h
            K = sp.bmat([[K_uu, K_up], [K_pu, self.K_pp]], format="csr")
        return Evaluation(np.concatenate([f_u, f_p]), K, sigma[:m].real, head_state(new, m), j)
