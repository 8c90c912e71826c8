"""Plain P1 displacement formulation (the paper's 3-node triangle).

Updated Lagrangian on the configuration at the start of the step: with the
relative deformation gradient ``f = I + grad du`` the internal force is
``int_{Omega_n} P : grad v`` where ``P = det(f) sigma f^{-T}`` and the Cauchy
stress is ``sigma = (s + Je U'(Je) 1)/Je``. P1 with one point per element
locks under isochoric flow; see :mod:`pfemkit.fem.mixed_up`.
"""

from dataclasses import dataclass

import numpy as np

from ..materials.neo_hookean import volumetric_pressure
from ..timing import phase
from .assembly import P1Assembler
from .evaluation import Evaluation, checked_jacobian, head_state
from .kinematics import det2, embed_plane_strain, inv_transpose2
from .tangent import evaluate


@dataclass(frozen=True)
class DisplacementFormulation:
    """Factory of per-step systems for the plain P1 formulation."""

    name = "displacement"
    has_pressure = False

    nodal_volume = False

    def system(self, bases, material, state, nodal_Je=None):
        """The nonlinear system of one step on ``bases`` from element ``state``."""
        return DisplacementSystem(bases, material, state)


class DisplacementSystem:
    """Residual and tangent of one step; unknowns are the nodal increments ``du``."""

    def __init__(self, bases, material, state):
        self.bases, self.material, self.state = bases, material, state
        self.assembler = P1Assembler(bases)
        self.n_u = self.assembler.n_u
        self.n_dofs = self.n_u

    def initial_guess(self, pressure):
        """Zero increment (the formulation has no pressure unknown)."""
        return np.zeros(self.n_dofs)

    def _piola(self, f2, state):
        s, new = self.material.update(embed_plane_strain(f2), state)
        pressure = volumetric_pressure(new.Je, self.material.bulk_modulus)
        sigma = s / new.Je[:, None, None] + pressure[:, None, None] * np.eye(3)
        P = det2(f2)[:, None, None] * sigma[:, :2, :2] @ inv_transpose2(f2)
        return (P,), (sigma, new)

    def evaluate(self, z, tangent=True):
        """Internal force (and tangent) at the trial increment ``z``."""
        asm = self.assembler
        f2 = asm.deformation_gradient(z)
        j = checked_jacobian(f2)
        m = f2.shape[0]
        with phase("constitutive"):
            (P,), derivatives, (sigma, new) = evaluate(self._piola, f2, self.state, tangent=tangent)
        K = None if derivatives is None else asm.matrix(asm.uu_blocks(derivatives[0]))
        force = asm.internal_force(P)
        return Evaluation(force, K, sigma[:m].real, head_state(new, m), j)
