"""Constitutive models and their scene constructors.

A scene's ``material.model`` names a constructor registered in the
``pfemkit.materials`` entry-point group (pfemkit's own are :func:`neo_hookean`
and :func:`j2`); it is called with the rest of the ``[material]`` table as
keyword options and returns a material object with ``name``,
``bulk_modulus``, ``shear_modulus`` and ``update(f, state) -> (s, new_state)``.
"""

from __future__ import annotations

from ..options import finite_number
from .j2 import J2Plasticity
from .moduli import elastic_moduli
from .neo_hookean import NeoHookean
from .state import MaterialState


def neo_hookean(
    *,
    E: float | None = None,
    nu: float | None = None,
    bulk_modulus: float | None = None,
    shear_modulus: float | None = None,
) -> NeoHookean:
    """Neo-Hookean solid (paper eq. 3-6) from ``E`` and ``nu`` or the bulk and shear moduli."""
    bulk, shear = elastic_moduli(E=E, nu=nu, bulk_modulus=bulk_modulus, shear_modulus=shear_modulus)
    return NeoHookean(bulk, shear)


def j2(
    *,
    yield_stress: float,
    E: float | None = None,
    nu: float | None = None,
    bulk_modulus: float | None = None,
    shear_modulus: float | None = None,
    hardening_modulus: float = 0.0,
    saturation_stress: float | None = None,
    saturation_exponent: float | None = None,
) -> J2Plasticity:
    """J2 plasticity with isotropic (linear, optionally saturating) hardening, paper section 3."""
    bulk, shear = elastic_moduli(E=E, nu=nu, bulk_modulus=bulk_modulus, shear_modulus=shear_modulus)
    sigma_y = finite_number("yield_stress", yield_stress, gt=0.0)
    hardening = finite_number("hardening_modulus", hardening_modulus, ge=0.0)
    if (saturation_stress is None) != (saturation_exponent is None):
        raise ValueError("saturation_stress and saturation_exponent go together")
    sat, delta = None, 0.0
    if saturation_stress is not None:
        sat = finite_number("saturation_stress", saturation_stress, gt=0.0)
        delta = finite_number("saturation_exponent", saturation_exponent, ge=0.0)
        if sat < sigma_y:
            raise ValueError(f"saturation_stress must be >= yield_stress ({sigma_y:g}), got {sat:g}")
    return J2Plasticity(bulk, shear, sigma_y, hardening, sat, delta)


__all__ = ["J2Plasticity", "MaterialState", "NeoHookean", "elastic_moduli", "j2", "neo_hookean"]
