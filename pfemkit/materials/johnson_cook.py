"""Finite-strain J2 plasticity with the Johnson-Cook flow stress (rate and temperature dependent).

The algorithm is the paper's (Simo's, :mod:`pfemkit.materials.j2`); only the
flow stress changes (Johnson & Cook, *Proc. 7th Int. Symp. Ballistics*, 1983)::

    sigma_y(alpha, rate, T) = (A + B alpha^n) (1 + C ln(max(rate / rate_0, 1))) (1 - theta^m)
    theta = (T - T_room) / (T_melt - T_room), clipped to [0, MAX_HOMOLOGOUS]

With the backward-Euler return map the rate is the step's,
``rate = sqrt(2/3) dgamma / dt``, so the radial return solves::

    |s_tr| - 2 mubar dgamma - sqrt(2/3) sigma_y(alpha_n + sqrt(2/3) dgamma, sqrt(2/3) dgamma / dt, T) = 0

for ``dgamma > 0`` whenever the trial state exceeds the quasi-static flow
stress ``sigma_y(alpha_n, 0, T)``. The left side falls strictly with
``dgamma`` from a positive value to ``-sqrt(2/3) sigma_y < 0`` at
``|s_tr| / (2 mubar)``, so the root is unique; a Newton iteration kept inside
that bracket (bisection when it would leave it) finds it also where
``alpha^n`` has an infinite slope (``n < 1`` at ``alpha = 0``).

The temperature is the step's start value (the isothermal split of
:mod:`pfemkit.thermal`): ``T`` and ``dt`` are data of the step, set by
:meth:`JohnsonCook.at_step`, which returns a new material. Without them the
rate term is off and ``T = T_room``. The consistent tangent is written out in
closed form (:mod:`pfemkit.materials.plane_tangent`, with :meth:`return_slope`
in the derivative of the return); its test oracle is the complex step of this
algorithm (pfemkit.fem.tangent), for which the real root is found first and
two Newton passes in complex arithmetic carry the derivative.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from .j2 import J2Plasticity, tensor_return, tensor_trial
from .plane_strain import SQRT23, j2
from .state import MaterialState

MAX_HOMOLOGOUS = 0.99
"""The homologous temperature is capped here: the flow stress never falls below 1 % of its cold value."""


@dataclass(frozen=True, kw_only=True)
class JohnsonCook:
    """J2 plasticity with the Johnson-Cook flow stress; ``dt`` and ``temperature`` are the step's (:meth:`at_step`)."""

    bulk_modulus: float
    shear_modulus: float
    A: float
    B: float
    n: float
    C: float = 0.0
    reference_rate: float = 1.0
    m: float = 1.0
    room_temperature: float = 293.15
    melting_temperature: float = 1733.15
    dt: float | None = None
    temperature: object = None  # K: a number, or one per material point

    name = "johnson-cook"

    def __post_init__(self):
        positive = ("bulk_modulus", "shear_modulus", "A", "n", "reference_rate", "m", "room_temperature")
        for key in positive:
            if not getattr(self, key) > 0:
                raise ValueError(f"{key} must be > 0, got {getattr(self, key)!r}")
        if self.B < 0 or self.C < 0:
            raise ValueError("B and C must be >= 0")
        if not self.melting_temperature > self.room_temperature:
            raise ValueError(
                f"melting_temperature must be above room_temperature ({self.room_temperature:g}), "
                f"got {self.melting_temperature!r}"
            )

    @property
    def yield_stress(self) -> float:
        """The initial, cold, quasi-static yield stress ``A``."""
        return self.A

    def at_step(self, *, dt: float, temperature) -> JohnsonCook:
        """The material of one step: its length ``dt`` (s) and the points' temperature (K) at its start."""
        return replace(self, dt=dt, temperature=temperature)

    # -- the flow stress -------------------------------------------------------
    def thermal_factor(self, temperature):
        """``1 - theta^m`` at ``temperature`` (K)."""
        theta = (np.asarray(temperature, dtype=float) - self.room_temperature) / (
            self.melting_temperature - self.room_temperature
        )
        return 1.0 - np.clip(theta, 0.0, MAX_HOMOLOGOUS) ** self.m

    def flow_stress(self, alpha, rate=0.0, temperature=None):
        """``sigma_y(alpha, rate, T)``; ``temperature`` defaults to the step's (or the room's)."""
        return self._strain(alpha) * self._rate(rate)[0] * self._thermal(temperature, np.shape(alpha))

    def hardening_index(self, alpha):
        """``alpha d sigma / d alpha / sigma`` of the strain factor alone (Lalwani's ``n_eq``, read by Oxley's theory)."""
        return alpha * self._strain_slope(alpha) / self._strain(alpha)

    def _strain(self, alpha):
        return self.A + self.B * alpha**self.n

    def _strain_slope(self, alpha):
        return self.B * self.n * alpha ** (self.n - 1.0)

    def _rate(self, rate):
        """``(R, dR/drate)`` of the rate factor (branch chosen on real parts, analytic in each)."""
        rate = np.asarray(rate)
        fast = np.real(rate) > self.reference_rate
        safe = np.where(fast, rate, self.reference_rate)
        return np.where(fast, 1.0 + self.C * np.log(safe / self.reference_rate), 1.0), np.where(
            fast, self.C / safe, 0.0
        )

    def _thermal(self, temperature, shape):
        if temperature is None:
            temperature = self.room_temperature if self.temperature is None else self.temperature
        return _per_point(self.thermal_factor(temperature), shape)

    def plastic_work_density(self, alpha_start, alpha_end):
        """Plastic work per unit reference volume of a step: ``sigma_y`` at its end times ``d alpha``.

        The return map holds the stress on the yield surface at the end of the
        step, so this is the work the algorithm dissipates (and stores in hardening).
        """
        a0, a1 = np.asarray(alpha_start, dtype=float), np.asarray(alpha_end, dtype=float)
        increment = np.maximum(a1 - a0, 0.0)
        rate = increment / self.dt if self.dt else 0.0
        return self.flow_stress(a1, rate) * increment

    # -- the return map ----------------------------------------------------------
    def _return_map(self, norm_tr, mubar, alpha_n, factor):
        """``dgamma`` at the plastic points; ``factor`` is their thermal factor."""

        def residual(dg, real):
            a = alpha_n.real + SQRT23 * dg if real else alpha_n + SQRT23 * dg
            rate = SQRT23 * dg / self.dt if self.dt else 0.0 * dg
            R, dR = self._rate(rate)
            nt, mb = (norm_tr.real, mubar.real) if real else (norm_tr, mubar)
            g = nt - 2.0 * mb * dg - SQRT23 * self._strain(a) * R * factor
            slope = self._strain_slope(a) * R + (self._strain(a) * dR / self.dt if self.dt else 0.0)
            return g, -2.0 * mb - (2.0 / 3.0) * slope * factor

        lo = np.zeros(norm_tr.shape)
        hi = norm_tr.real / (2.0 * mubar.real)
        dg = hi.copy()
        for _ in range(200):
            g, dgdx = residual(dg, real=True)
            lo, hi = np.where(g > 0, dg, lo), np.where(g > 0, hi, dg)
            newton = dg - g / dgdx
            inside = (newton > lo) & (newton < hi)
            new = np.where(inside, newton, 0.5 * (lo + hi))
            done = np.abs(new - dg) <= 1e-15 * np.maximum(np.abs(new), 1e-300)
            dg = new
            if np.all(done) or np.all(hi - lo <= 4e-16 * hi):
                break
        else:
            raise FloatingPointError("Johnson-Cook return map did not converge")
        if np.iscomplexobj(norm_tr) or np.iscomplexobj(mubar) or np.iscomplexobj(alpha_n):
            for _ in range(2):  # carry the derivative in the imaginary part (the real part is converged)
                g, dgdx = residual(dg, real=False)
                dg = dg - g / dgdx.real
        return dg

    def plane_return(self, norm_tr, mubar, alpha_n):
        """``(plastic, dgamma)`` as :meth:`J2Plasticity.plane_return`, at the step's rate and temperature."""
        factor = self._thermal(None, np.shape(alpha_n))
        f_tr = norm_tr - SQRT23 * self._strain(alpha_n) * factor
        plastic = f_tr.real > 1e-12 * self.A
        dgamma = np.zeros_like(f_tr)
        if np.any(plastic):
            dgamma[plastic] = self._return_map(norm_tr[plastic], mubar[plastic], alpha_n[plastic], factor[plastic])
        return plastic, dgamma

    def return_slope(self, alpha_n, dgamma, plastic):
        """``d (sqrt(2/3) sigma_y) / d dgamma`` at the end of the return, at the ``plastic`` points (0 elsewhere).

        With ``alpha = alpha_n + sqrt(2/3) dgamma`` and the rate ``sqrt(2/3) dgamma / dt``:
        ``(2/3) (1 - theta^m) [sigma_alpha'(alpha) R + sigma_alpha(alpha) R'(rate) / dt]``,
        the derivative of the return map's consistency condition (:meth:`_return_map`).
        """
        factor = self._thermal(None, np.shape(alpha_n))[plastic]
        dg = dgamma[plastic]
        alpha = alpha_n[plastic] + SQRT23 * dg
        R, dR = self._rate(SQRT23 * dg / self.dt if self.dt else 0.0 * dg)
        slope = self._strain_slope(alpha) * R + (self._strain(alpha) * dR / self.dt if self.dt else 0.0)
        out = np.zeros_like(dgamma)
        out[plastic] = (2.0 / 3.0) * slope * factor
        return out

    def update_plane(self, f2, state_columns):
        """Plane-strain update on component arrays (as :meth:`J2Plasticity.update_plane`)."""
        return j2(self, f2, state_columns)

    def update(self, f, state):
        """``(s, new_state)`` on 3x3 tensors: deviatoric Kirchhoff stress and internal variables."""
        mu = self.shear_modulus
        bbar_tr, Je, s_tr, trace_third, norm_tr = tensor_trial(mu, f, state)
        mubar = mu * trace_third
        factor = self._thermal(None, np.shape(state.alpha))
        f_tr = norm_tr - SQRT23 * self._strain(state.alpha) * factor
        plastic = f_tr.real > 1e-12 * self.A
        if not np.any(plastic):
            return s_tr, MaterialState(bbar_tr, Je, state.alpha)
        dgamma = self._return_map(norm_tr[plastic], mubar[plastic], state.alpha[plastic], factor[plastic])
        return tensor_return(mu, s_tr, norm_tr, mubar, trace_third, bbar_tr, Je, state.alpha, plastic, dgamma)


def _per_point(values, shape):
    """``values`` (a number, or one per material point) on ``shape`` points.

    The complex-step tangent evaluates four perturbed copies of the points in
    one call, so a per-point array is tiled when the call has a whole number
    of copies of it.
    """
    values = np.asarray(values, dtype=float)
    n = shape[0] if len(shape) else 1
    if values.ndim == 0:
        return np.full(shape, float(values))
    if len(values) == n:
        return values
    if len(values) and n % len(values) == 0:
        return np.tile(values, n // len(values))
    raise ValueError(f"{len(values)} temperatures for {n} material points")


@dataclass(frozen=True, kw_only=True)
class SoftenedJ2(JohnsonCook):
    """The paper's J2 steel (linear, optionally saturating hardening) with Johnson-Cook's thermal softening.

    ``sigma_y(alpha, T) = [sigma_Y + K alpha + (sigma_inf - sigma_Y)(1 - exp(-delta alpha))] (1 - theta^m)``:
    rate independent; at room temperature it is :class:`~pfemkit.materials.j2.J2Plasticity`
    (``model = "j2"`` with ``melting_temperature``).
    """

    hardening_modulus: float = 0.0
    saturation_stress: float | None = None
    saturation_exponent: float = 0.0

    name = "j2"

    def plastic_work_density(self, alpha_start, alpha_end):
        """``int sigma_y d alpha`` at the step's temperature (the trapezoid rule, exact for linear hardening)."""
        a0, a1 = np.asarray(alpha_start, dtype=float), np.asarray(alpha_end, dtype=float)
        return 0.5 * (self.flow_stress(a0) + self.flow_stress(a1)) * np.maximum(a1 - a0, 0.0)

    @cached_property
    def _hardening(self) -> J2Plasticity:
        """The paper's material with the same hardening: its flow stress is the cold one here."""
        return J2Plasticity(
            self.bulk_modulus, self.shear_modulus, self.A, self.hardening_modulus,
            self.saturation_stress, self.saturation_exponent,
        )  # fmt: skip

    def _strain(self, alpha):
        return self._hardening.flow_stress(alpha)

    def _strain_slope(self, alpha):
        return self._hardening.flow_stress_slope(alpha)
