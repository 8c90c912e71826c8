"""Oxley's predictive machining theory, extended to any flow stress: the analytical answer a cut is read against.

Oxley's parallel-sided shear zone model of orthogonal cutting with a sharp
tool (P.L.B. Oxley, *The Mechanics of Machining*, Ellis Horwood 1989), in the
form Lalwani, Mehta & Jain gave it for a Johnson-Cook flow stress
(J. Mater. Process. Technol. 209, 2009, 5305-5312). Its unknowns are the shear
angle ``phi``, the strain-rate constant ``C`` of the primary zone and the
ratio ``delta`` of the secondary zone's thickness to the chip's. With ``V`` the
cutting speed, ``t1`` the uncut chip thickness, ``g`` the rake angle and unit
width (forces per unit width)::

    l_AB = t1 / sin(phi)      V_s = V cos(g) / cos(phi - g)      V_c = V sin(phi) / cos(phi - g)
    t2 = t1 cos(phi - g) / sin(phi)
    gamma_AB = cos(g) / (2 sin(phi) cos(phi - g))       rate_AB = C V_s / l_AB
    k_AB = sigma(gamma_AB / sqrt3, rate_AB / sqrt3, T_AB) / sqrt3       F_s = k_AB l_AB
    T_AB = T_w + eta (1 - beta) F_s V_s / (rho c V t1)                  (solved for T_AB)
    beta = 0.5 - 0.35 log10(R_T tan phi)   (R_T tan phi <= 10),   0.3 - 0.15 log10(R_T tan phi) above,
           at most 1 (a slow cut, R_T tan phi < 0.037, conducts all the primary zone's heat into the work)
    R_T = rho c V t1 / K
    n_eq = eps sigma_eps / sigma at the strain of AB        tan(theta) = 1 + 2 (pi/4 - phi) - C n_eq
    R = F_s / cos(theta)    lambda = theta - phi + g
    F_c = R cos(lambda - g)   F_t = R sin(lambda - g)   F = R sin(lambda)   N = R cos(lambda)
    h = t1 sin(theta) / (cos(lambda) sin(phi)) (1 + C n_eq / (3 (1 + 2 (pi/4 - phi) - C n_eq)))
    sigma_N' = k_AB (1 + pi/2 - 2 g - 2 C n_eq)       (the normal stress at B from the primary zone)
    gamma_int = 2 gamma_AB + h / (2 delta t2)          rate_int = V_c / (delta t2)
    T_int = T_w + (1 - beta) F_s V_s / (rho c V t1) + psi dT_M
    dT_c = F V_c / (rho c V t1),   log10(dT_M / dT_c) = 0.06 - 0.195 delta sqrt(R_T t2 / h) + 0.5 log10(R_T t2 / h)
    (c and K of the interface at the chip's mean temperature T_c = T_w + (1 - beta) F_s V_s / (rho c V t1) + dT_c)
    k_chip = sigma(gamma_int / sqrt3, rate_int / sqrt3, T_int) / sqrt3

and its three conditions: ``F / h = k_chip`` (the interface shears the chip)
fixes ``phi``; ``N / h = sigma_N'`` fixes ``C``; the least ``F_c`` over
``delta`` fixes ``delta``. Each is solved here by bracketing the last sign
change on a grid and Brent's method, so the stated imbalance is round-off where a
root exists (:attr:`OxleySolution.imbalance`).

Units as the rest of pfemkit: mm, N, MPa, s, K; density in t/mm^3, specific
heat in mm^2/(s^2 K), conductivity in N/(s K) (pfemkit.thermal.conduction).
The theory assumes a sharp tool and a chip that sticks along the rake face
(the interface stress is the chip's flow stress, not a Coulomb friction):
docs/thermal.md says what that means when it is read against a PFEM cut.
:mod:`pfemkit.studies.oxley_scene` builds the cut and the workpiece of a scene.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

SQRT3 = math.sqrt(3.0)
PHI_RANGE = (math.radians(5.0), math.radians(45.0))
C_RANGE = (2.0, 10.0)
DELTA_RANGE = (0.005, 0.2)


@dataclass(frozen=True, kw_only=True)
class Cut:
    """The conditions of an orthogonal cut: speed (mm/s), uncut chip thickness (mm), rake angle (degrees), T_w (K)."""

    speed: float
    depth: float
    rake_angle: float
    workpiece_temperature: float = 293.15

    def __post_init__(self):
        for key in ("speed", "depth", "workpiece_temperature"):
            if not getattr(self, key) > 0:
                raise ValueError(f"{key} must be > 0, got {getattr(self, key)!r}")
        if not -30.0 < self.rake_angle < 40.0:
            raise ValueError(f"rake_angle must be within (-30, 40) degrees, got {self.rake_angle!r}")


@dataclass(frozen=True, kw_only=True)
class Workpiece:
    """The workpiece's flow stress ``sigma(strain, rate, T)`` (MPa), its hardening index and heat properties.

    ``hardening_index(strain)`` is ``strain dsigma/dstrain / sigma`` of the
    strain part alone (Lalwani's ``n_eq``). ``specific_heat`` and
    ``conductivity`` are numbers or functions of the temperature (K).
    """

    flow_stress: Callable
    hardening_index: Callable
    density: float
    specific_heat: float | Callable
    conductivity: float | Callable

    def heat(self, temperature):
        """``(c, K)`` at ``temperature``."""
        c, k = self.specific_heat, self.conductivity
        return (c(temperature) if callable(c) else c), (k(temperature) if callable(k) else k)


@dataclass(frozen=True)
class OxleySolution:
    """The theory's answer; forces per unit width (N/mm), angles in degrees, temperatures in K."""

    shear_angle: float
    cutting_force: float
    thrust_force: float
    chip_thickness: float
    chip_thickness_ratio: float  # t1 / t2
    contact_length: float
    strain_rate_constant: float
    delta: float
    shear_zone_temperature: float  # T_AB, the middle of the primary zone
    chip_temperature: float  # T_c, the chip's mean past the secondary zone
    interface_temperature: float  # T_int, the mean along the rake face
    chip_strain: float  # the equivalent strain the primary zone leaves in the chip, 2 gamma_AB / sqrt3
    friction_ratio: float  # F / N on the rake face
    imbalance: tuple  # (F/h - k_chip, N/h - sigma_N') over k_AB at the solution

    def as_dict(self) -> dict:
        """The answer as plain numbers, for JSON."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out["imbalance"] = list(self.imbalance)
        return out


class _State:
    """One evaluation of the model at ``(phi, C, delta)``: every quantity of the module docstring."""

    def __init__(self, cut: Cut, work: Workpiece, eta: float, psi: float, phi: float, c0: float, delta: float):
        g, v, t1, tw = math.radians(cut.rake_angle), cut.speed, cut.depth, cut.workpiece_temperature
        self.phi, self.c0, self.delta = phi, c0, delta
        l_ab = t1 / math.sin(phi)
        v_s = v * math.cos(g) / math.cos(phi - g)
        v_c = v * math.sin(phi) / math.cos(phi - g)
        self.t2 = t1 * math.cos(phi - g) / math.sin(phi)
        self.gamma_ab = gamma_ab = math.cos(g) / (2.0 * math.sin(phi) * math.cos(phi - g))
        eps_ab, rate_ab = gamma_ab / SQRT3, c0 * v_s / l_ab / SQRT3

        def primary(temperature):
            c, k = work.heat(temperature)
            k_ab = work.flow_stress(eps_ab, rate_ab, temperature) / SQRT3
            rt_tan = math.tan(phi) * work.density * c * v * t1 / k
            beta = 0.5 - 0.35 * math.log10(rt_tan) if rt_tan <= 10.0 else 0.3 - 0.15 * math.log10(rt_tan)
            beta = min(max(beta, 0.0), 1.0)  # a slow cut conducts all of it into the work (R_T tan phi < 0.037)
            rise = (1.0 - beta) * k_ab * l_ab * v_s / (work.density * c * v * t1)
            return k_ab, rise

        self.t_ab = _temperature(lambda t: tw + eta * primary(t)[1], tw)
        self.k_ab, rise_sz = primary(self.t_ab)
        n_eq = work.hardening_index(eps_ab)
        self.theta = math.atan(1.0 + 2.0 * (math.pi / 4.0 - phi) - c0 * n_eq)
        r = self.k_ab * l_ab / math.cos(self.theta)
        lam = self.theta - phi + g
        self.fc, self.ft = r * math.cos(lam - g), r * math.sin(lam - g)
        friction, normal = r * math.sin(lam), r * math.cos(lam)
        self.friction_ratio = friction / normal
        self.sigma_n_prime = self.k_ab * (1.0 + math.pi / 2.0 - 2.0 * g - 2.0 * c0 * n_eq)
        self.h = (
            t1
            * math.sin(self.theta)
            / (math.cos(lam) * math.sin(phi))
            * (1.0 + c0 * n_eq / (3.0 * (1.0 + 2.0 * (math.pi / 4.0 - phi) - c0 * n_eq)))
        )
        self.tau_int, self.sigma_n = friction / self.h, normal / self.h
        self.valid = 0.0 < lam < math.pi / 2.0 and self.h > 0.0
        if not self.valid:  # the resultant does not press the chip onto the rake face with a friction up it
            self.t_chip = self.t_int = self.k_chip = math.nan
            return
        eps_int = (2.0 * gamma_ab + self.h / (2.0 * delta * self.t2)) / SQRT3
        rate_int = v_c / (delta * self.t2) / SQRT3

        def chip(temperature):  # the chip's mean temperature past the secondary zone sets c and K there
            return tw + rise_sz + friction * v_c / (work.density * work.heat(temperature)[0] * v * t1)

        self.t_chip = _temperature(chip, tw)
        c, k = work.heat(self.t_chip)
        rise_c = self.t_chip - tw - rise_sz
        x = work.density * c * v * t1 / k * self.t2 / self.h
        rise_m = rise_c * 10.0 ** (0.06 - 0.195 * delta * math.sqrt(x) + 0.5 * math.log10(x))
        self.t_int = tw + rise_sz + psi * rise_m
        self.k_chip = work.flow_stress(eps_int, rate_int, self.t_int) / SQRT3


def _temperature(heated, tw):
    """The temperature ``T = heated(T)`` above ``tw``: the heat a zone receives depends on its own temperature."""
    hi = max(heated(tw), tw) + 1.0
    for _ in range(60):
        if hi - heated(hi) >= 0.0:
            return brentq(lambda t: t - heated(t), tw, hi, xtol=1e-10)
        hi = tw + 2.0 * (hi - tw)
    raise ValueError(f"no temperature balances the heat of the zone above {tw:g} K")


def _root(function, lo, hi, samples, what):
    """The last sign change of ``function`` on ``samples`` points of ``[lo, hi]``, refined by Brent's method.

    The last, because a material that hardens little has the trivial shear
    angle ``phi = g`` too (the shear plane along the rake face, no chip).

    Without one: ``None``, or :class:`ValueError` naming ``what`` when no point is admissible.
    """
    xs = np.linspace(lo, hi, samples)
    values = np.array([function(x) for x in xs])
    change = np.nonzero(np.sign(values[:-1]) * np.sign(values[1:]) <= 0)[0]
    if len(change):
        i = change[-1]
        return brentq(function, xs[i], xs[i + 1], xtol=1e-13, rtol=1e-13)
    if not np.isfinite(values).any():
        raise ValueError(f"no admissible {what} in [{lo:.4g}, {hi:.4g}]")
    return None


def balanced_state(cut: Cut, work: Workpiece, delta: float, *, eta=0.9, psi=0.9, samples=21):
    """The model's state at ``delta`` whose ``phi`` meets ``F / h = k_chip`` and whose ``C`` meets ``N / h = sigma_N'``.

    Without a root in ``C`` (a material that does not harden leaves ``C``
    out of both sides) ``C`` is the grid's value closest to it, and the
    solution's :attr:`OxleySolution.imbalance` says by how much it misses.
    Without a shear angle: :class:`ValueError`.
    """

    def sheared(c0):
        phi = _root(
            lambda p: _gap(_State(cut, work, eta, psi, p, c0, delta), "shear"), *PHI_RANGE, samples, "shear angle"
        )
        if phi is None:
            raise ValueError(
                f"at C = {c0:.3g}, delta = {delta:.3g} no shear angle in 5-45 deg lets the rake-face interface shear "
                "the chip (F / h = k_chip): the chip's flow stress at the interface strain stays above it"
            )
        return _State(cut, work, eta, psi, phi, c0, delta)

    c0 = _root(lambda c: _gap(sheared(c), "normal"), *C_RANGE, samples, "strain-rate constant")
    if c0 is None:
        grid = np.linspace(*C_RANGE, samples)
        c0 = grid[int(np.argmin([abs(_gap(sheared(c), "normal")) for c in grid]))]
    return sheared(c0)


def _gap(state, which):
    if which == "shear":
        return (state.tau_int - state.k_chip) / state.k_ab
    return (state.sigma_n - state.sigma_n_prime) / state.k_ab


def solve(cut: Cut, work: Workpiece, *, eta: float = 0.9, psi: float = 0.9, samples: int = 21) -> OxleySolution:
    """Oxley's solution of ``cut`` for ``work``: ``phi`` and ``C`` by their conditions, ``delta`` at the least F_c.

    ``eta`` and ``psi`` are Oxley's temperature factors of the primary zone and
    the interface (0.9 and 0.9, as Lalwani et al. use for AISI 1045), each in
    ``(0, 1]``.
    """
    for name, value in (("eta", eta), ("psi", psi)):
        if not 0.0 < value <= 1.0:
            raise ValueError(f"{name} must be in (0, 1], got {value!r}")

    def balanced(delta):
        return balanced_state(cut, work, delta, eta=eta, psi=psi, samples=samples)

    best = minimize_scalar(lambda d: balanced(d).fc, bounds=DELTA_RANGE, method="bounded", options={"xatol": 1e-6})
    s = balanced(best.x)
    numbers = dict(
        shear_angle=math.degrees(s.phi),
        cutting_force=s.fc,
        thrust_force=s.ft,
        chip_thickness=s.t2,
        chip_thickness_ratio=cut.depth / s.t2,
        contact_length=s.h,
        strain_rate_constant=s.c0,
        delta=s.delta,
        shear_zone_temperature=s.t_ab,
        chip_temperature=s.t_chip,
        interface_temperature=s.t_int,
        chip_strain=2.0 * s.gamma_ab / SQRT3,
        friction_ratio=s.friction_ratio,
    )
    gaps = (_gap(s, "shear"), _gap(s, "normal"))
    return OxleySolution(**{k: float(v) for k, v in numbers.items()}, imbalance=tuple(float(g) for g in gaps))
