"""Compressible neo-Hookean material of the seed paper, eqs. (3)-(6).

Stored energy ``W = U(J) + Wbar(bbar)`` with

    U(J)    = kappa/2 [ (J^2 - 1)/2 - ln J ]
    Wbar    = mu/2 (tr bbar - 3),       bbar = J^(-2/3) F F^T

so that the Kirchhoff stress is ``tau = J U'(J) 1 + mu dev(bbar)`` with
``U'(J) = kappa/2 (J - 1/J)``. kappa is the bulk and mu the shear modulus
(the paper swaps the two names in one sentence; see docs/formulation.md).

In the updated-Lagrangian setting the state is pushed forward by the
relative deformation gradient ``f`` of the step: ``bbar <- fbar bbar fbar^T``
with ``fbar = det(f)^(-1/3) f`` and ``J <- det(f) J``. This is exactly the
elastic predictor of the J2 model, which reuses :func:`elastic_predictor`.

All functions are vectorised over a leading axis of points and are written
with operations that are analytic in their arguments, so that the tangent
can be obtained by complex-step differentiation (see fem/tangent.py).
"""

from dataclasses import dataclass

import numpy as np

from .state import MaterialState


def det3(a):
    """Determinant of ``(n, 3, 3)`` arrays, complex-safe."""
    return (
        a[:, 0, 0] * (a[:, 1, 1] * a[:, 2, 2] - a[:, 1, 2] * a[:, 2, 1])
        - a[:, 0, 1] * (a[:, 1, 0] * a[:, 2, 2] - a[:, 1, 2] * a[:, 2, 0])
        + a[:, 0, 2] * (a[:, 1, 0] * a[:, 2, 1] - a[:, 1, 1] * a[:, 2, 0])
    )


def deviator(a):
    """Deviatoric part of ``(n, 3, 3)`` tensors."""
    return a - (np.trace(a, axis1=1, axis2=2) / 3.0)[:, None, None] * np.eye(3)


def volumetric_pressure(J, bulk_modulus):
    """``U'(J) = kappa/2 (J - 1/J)``: the Cauchy pressure (tension positive)."""
    return 0.5 * bulk_modulus * (J - 1.0 / J)


def volumetric_stiffness(J, bulk_modulus):
    """``U''(J) = kappa/2 (1 + 1/J^2)``."""
    return 0.5 * bulk_modulus * (1.0 + 1.0 / J**2)


def elastic_predictor(f, state):
    """Push ``bbar_e`` and ``Je`` forward by the relative deformation gradient ``f``.

    Returns ``(bbar_trial, Je_new)``; ``f`` has shape ``(n, 3, 3)``.
    """
    j = det3(f)
    fbar = f * (j ** (-1.0 / 3.0))[:, None, None]
    bbar = fbar @ state.bbar_e @ np.swapaxes(fbar, 1, 2)
    return bbar, j * state.Je


@dataclass(frozen=True)
class NeoHookean:
    """Hyperelastic neo-Hookean solid (paper eq. 3-6)."""

    bulk_modulus: float
    shear_modulus: float

    name = "neo-hookean"

    def __post_init__(self):
        if not (self.bulk_modulus > 0 and self.shear_modulus > 0):
            raise ValueError("bulk and shear modulus must be positive")

    def update(self, f, state):
        """Stress update for the step with relative deformation gradient ``f``.

        Returns ``(s, new_state)`` where ``s`` is the deviatoric Kirchhoff
        stress ``mu dev(bbar_e)``, shape ``(n, 3, 3)``. The volumetric part is
        ``U'(Je)`` of the new ``Je``; a formulation combines the two.
        """
        bbar, Je = elastic_predictor(f, state)
        s = self.shear_modulus * deviator(bbar)
        return s, MaterialState(bbar, Je, state.alpha)

    def update_plane(self, f2, state_columns):
        """Plane-strain :meth:`update` on component arrays (see :mod:`pfemkit.materials.plane_strain`)."""
        from .plane_strain import neo_hookean

        return neo_hookean(self, f2, state_columns)
