"""Finite-strain J2 flow theory with isotropic hardening (seed paper, section 3).

Simo's formulation (Simo & Hughes, *Computational Inelasticity*, Box 9.1),
multiplicative split ``F = Fe Fp``, isochoric plastic flow, stored energy of
:mod:`pfemkit.materials.neo_hookean`. One step with relative deformation
gradient ``f``:

1. elastic predictor: ``bbar_tr = fbar bbar_n fbar^T``, ``Je = det(f) Je_n``;
2. trial deviator ``s_tr = mu dev(bbar_tr)``, ``mubar = mu tr(bbar_tr)/3``;
3. yield check ``f_tr = |s_tr| - sqrt(2/3) sigma_y(alpha_n)`` (paper eq. 7);
4. radial return: find ``dgamma >= 0`` with
   ``|s_tr| - 2 mubar dgamma = sqrt(2/3) sigma_y(alpha_n + sqrt(2/3) dgamma)``,
   then ``s = s_tr - 2 mubar dgamma n``, ``alpha = alpha_n + sqrt(2/3) dgamma``
   (eq. 9), ``bbar_e = s/mu + I 1`` (eq. 8 integrated) with ``I`` the spherical
   part that keeps ``det bbar_e = 1`` (:func:`~pfemkit.materials.plane_strain.isochoric_trace`;
   Simo's ``I = tr(bbar_tr)/3`` lets it drift over a large plastic flow).

Hardening: ``sigma_y(a) = sigma_Y + (sigma_inf - sigma_Y)(1 - exp(-delta a)) + K a``.
Without ``saturation_stress`` it is the paper's linear law and the return has
a closed form; otherwise a scalar Newton iteration per point (vectorised).

The consistent tangent is the exact derivative of this algorithm. For the
plane-strain kernel it is written out in closed form
(:mod:`pfemkit.materials.plane_tangent`); the complex-step derivative of
:mod:`pfemkit.fem.tangent` is its test oracle and the tangent of a plugin's
material, so every operation here stays analytic and the elastic/plastic
branch is chosen on real parts only.
"""

from dataclasses import dataclass

import numpy as np

from .neo_hookean import deviator, elastic_predictor
from .plane_strain import isochoric_trace
from .state import MaterialState

SQRT23 = np.sqrt(2.0 / 3.0)


@dataclass(frozen=True)
class J2Plasticity:
    """Elastoplastic solid with von Mises yield and isotropic hardening."""

    bulk_modulus: float
    shear_modulus: float
    yield_stress: float
    hardening_modulus: float = 0.0
    saturation_stress: float | None = None
    saturation_exponent: float = 0.0

    name = "j2"

    def __post_init__(self):
        if not (self.bulk_modulus > 0 and self.shear_modulus > 0 and self.yield_stress > 0):
            raise ValueError("moduli and yield stress must be positive")
        if self.hardening_modulus < 0:
            raise ValueError("hardening modulus must be >= 0")

    @property
    def saturates(self):
        """Whether the exponential saturation term is active."""
        return self.saturation_stress is not None and self.saturation_exponent > 0

    def flow_stress(self, alpha):
        """Current uniaxial yield stress ``sigma_y(alpha)``."""
        sy = self.yield_stress + self.hardening_modulus * alpha
        if self.saturates:
            sy = sy + (self.saturation_stress - self.yield_stress) * (1.0 - np.exp(-self.saturation_exponent * alpha))
        return sy

    def hardening_index(self, alpha):
        """``alpha d sigma_y / d alpha / sigma_y`` (Lalwani's ``n_eq``, read by Oxley's theory)."""
        return alpha * self.flow_stress_slope(alpha) / self.flow_stress(alpha)

    def flow_stress_slope(self, alpha):
        """``d sigma_y / d alpha``."""
        slope = self.hardening_modulus + 0.0 * alpha
        if self.saturates:
            slope = slope + (self.saturation_stress - self.yield_stress) * self.saturation_exponent * np.exp(
                -self.saturation_exponent * alpha
            )
        return slope

    def update(self, f, state):
        """Return ``(s, new_state)``: deviatoric Kirchhoff stress and internal variables."""
        mu = self.shear_modulus
        bbar_tr, Je, s_tr, trace_third, norm_tr = tensor_trial(mu, f, state)
        mubar = mu * trace_third
        f_tr = norm_tr - SQRT23 * self.flow_stress(state.alpha)
        plastic = f_tr.real > 1e-12 * self.yield_stress
        if not np.any(plastic):
            return s_tr, MaterialState(bbar_tr, Je, state.alpha)

        dgamma = self._return_map(f_tr[plastic], mubar[plastic], state.alpha[plastic])
        return tensor_return(mu, s_tr, norm_tr, mubar, trace_third, bbar_tr, Je, state.alpha, plastic, dgamma)

    def plane_return(self, norm_tr, mubar, alpha_n):
        """``(plastic, dgamma)``: the points whose trial stress ``|s_tr| = norm_tr`` yields, and their return.

        ``dgamma`` is zero at the elastic points. The branch is chosen on real
        parts, so complex-step arguments carry the derivative through.
        """
        f_tr = norm_tr - SQRT23 * self.flow_stress(alpha_n)
        plastic = f_tr.real > 1e-12 * self.yield_stress
        dgamma = np.zeros_like(f_tr)
        if np.any(plastic):
            dgamma[plastic] = self._return_map(f_tr[plastic], mubar[plastic], alpha_n[plastic])
        return plastic, dgamma

    def return_slope(self, alpha_n, dgamma, plastic):
        """``d (sqrt(2/3) sigma_y) / d dgamma`` at the end of the return, ``(2/3) sigma_y'(alpha)``, at the ``plastic`` points."""
        return np.where(plastic, (2.0 / 3.0) * self.flow_stress_slope(alpha_n + SQRT23 * dgamma), 0.0)

    def update_plane(self, f2, state_columns):
        """Plane-strain :meth:`update` on component arrays (see :mod:`pfemkit.materials.plane_strain`).

        ``f2 (n, 2, 2)`` and the particle-state columns ``(n, 6)``; returns the
        deviatoric Kirchhoff stress components ``(xx, yy, zz, xy)`` and the new
        state columns.
        """
        from .plane_strain import j2

        return j2(self, f2, state_columns)

    def _return_map(self, f_tr, mubar, alpha_n):
        """Plastic multiplier ``dgamma`` at the plastic points."""
        K = self.hardening_modulus
        dgamma = f_tr / (2.0 * mubar * (1.0 + K / (3.0 * mubar)))
        if not self.saturates:
            return dgamma
        sy_n = self.flow_stress(alpha_n)
        for _ in range(50):
            alpha = alpha_n + SQRT23 * dgamma
            g = f_tr - 2.0 * mubar * dgamma - SQRT23 * (self.flow_stress(alpha) - sy_n)
            dg = 2.0 * mubar + (2.0 / 3.0) * self.flow_stress_slope(alpha)
            step = g / dg
            dgamma = dgamma + step
            if np.max(np.abs(step.real)) <= 1e-15 * max(1.0, np.max(np.abs(dgamma.real))):
                # one more pass converges the derivative carried in the imaginary part
                alpha = alpha_n + SQRT23 * dgamma
                g = f_tr - 2.0 * mubar * dgamma - SQRT23 * (self.flow_stress(alpha) - sy_n)
                dg = 2.0 * mubar + (2.0 / 3.0) * self.flow_stress_slope(alpha)
                return dgamma + g / dg
        raise FloatingPointError("J2 return map did not converge")


def tensor_trial(mu, f, state):
    """The elastic trial state on 3x3 tensors: ``(bbar_tr, Je, s_tr, tr(bbar_tr)/3, |s_tr|)``."""
    bbar_tr, Je = elastic_predictor(f, state)
    s_tr = mu * deviator(bbar_tr)
    trace_third = np.trace(bbar_tr, axis1=1, axis2=2) / 3.0
    # sqrt of the sum of squares, not abs(): stays analytic for complex steps
    norm_tr = np.sqrt(np.einsum("nij,nij->n", s_tr, s_tr))
    return bbar_tr, Je, s_tr, trace_third, norm_tr


def tensor_return(mu, s_tr, norm_tr, mubar, trace_third, bbar_tr, Je, alpha_n, plastic, dgamma):
    """``(s, new_state)`` after the radial return by ``dgamma`` (given at the ``plastic`` points only)."""
    n = s_tr[plastic] / norm_tr[plastic][:, None, None]
    s = s_tr.copy()
    s[plastic] = s_tr[plastic] - (2.0 * mubar[plastic] * dgamma)[:, None, None] * n
    alpha = alpha_n.astype(np.result_type(alpha_n, dgamma)).copy()
    alpha[plastic] = alpha_n[plastic] + SQRT23 * dgamma
    bbar = bbar_tr.copy()
    d = s[plastic] / mu
    second = 0.5 * np.einsum("nij,nji->n", d, d)
    det = (
        d[:, 0, 0] * (d[:, 1, 1] * d[:, 2, 2] - d[:, 1, 2] * d[:, 2, 1])
        - d[:, 0, 1] * (d[:, 1, 0] * d[:, 2, 2] - d[:, 1, 2] * d[:, 2, 0])
        + d[:, 0, 2] * (d[:, 1, 0] * d[:, 2, 1] - d[:, 1, 1] * d[:, 2, 0])
    )  # (np.linalg.det is not analytic for complex steps)
    spherical = isochoric_trace(second, det, trace_third[plastic])  # det bbar_e = 1
    bbar[plastic] = d + spherical[:, None, None] * np.eye(3)
    return s, MaterialState(bbar, Je, alpha)
