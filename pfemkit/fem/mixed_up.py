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

from ..materials.neo_hookean import volumetric_pressure
from .assembly import P1Assembler
from .evaluation import Evaluation, checked_jacobian, head_state
from .kinematics import det2, embed_plane_strain, inv_transpose2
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
        self.assembler = P1Assembler(bases, pressure=True)
        self.n_u = self.assembler.n_u
        self.n_dofs = self.assembler.n_dofs
        kappa, mu = material.bulk_modulus, material.shear_modulus
        self.h = float(np.sqrt(np.mean(bases.areas)))
        exact, projected = self.assembler.pressure_mass_blocks()
        stab = stabilization * kappa / mu
        self.pp_blocks = -(exact + stab * (exact - projected)) / self.h
        self.K_pp = self.assembler.matrix(np.zeros((len(exact), 6, 6)), pp=self.pp_blocks)[self.n_u :, self.n_u :]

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
        asm = self.assembler
        f2 = asm.deformation_gradient(du)
        j = checked_jacobian(f2)
        m = f2.shape[0]
        p_c = asm.centroid_values(p)
        (P, g), derivatives, (sigma, new) = evaluate(self._piola, f2, self.state, p_c, tangent=tangent)
        f_u = asm.internal_force(P)
        f_p = asm.nodal_source(g) / self.h + self.K_pp @ p
        K = None
        if tangent:
            A, C = derivatives
            B = j[:, None, None] * inv_transpose2(f2)
            K = asm.matrix(asm.uu_blocks(A), asm.up_blocks(B), asm.pu_blocks(C) / self.h, self.pp_blocks)
        return Evaluation(np.concatenate([f_u, f_p]), K, sigma[:m].real, head_state(new, m), j)
