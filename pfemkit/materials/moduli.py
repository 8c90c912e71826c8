"""The isotropic elastic constants of a scene's ``[material]`` table."""

from __future__ import annotations

import math

from ..options import finite_number


def from_young_poisson(young: float, poisson: float) -> tuple[float, float]:
    """Return ``(bulk_modulus, shear_modulus)`` for Young's modulus and Poisson's ratio."""
    return young / (3.0 * (1.0 - 2.0 * poisson)), young / (2.0 * (1.0 + poisson))


def elastic_moduli(
    *,
    E: float | None = None,
    nu: float | None = None,
    bulk_modulus: float | None = None,
    shear_modulus: float | None = None,
) -> tuple[float, float]:
    """``(bulk_modulus, shear_modulus)`` from either ``E`` and ``nu`` or the two moduli (``ValueError`` naming the key)."""
    has_e = E is not None or nu is not None
    has_k = bulk_modulus is not None or shear_modulus is not None
    if has_e and has_k:
        raise ValueError("give either E and nu, or bulk_modulus and shear_modulus, not both")
    if has_e:
        if E is None or nu is None:
            raise ValueError(f"{'E' if E is None else 'nu'} is required with {'nu' if E is None else 'E'}")
        young = finite_number("E", E, gt=0.0)
        poisson = finite_number("nu", nu, gt=-1.0, lt=0.5)
        bulk, shear = from_young_poisson(young, poisson)
        if not (math.isfinite(bulk) and math.isfinite(shear)):
            raise ValueError(f"nu = {poisson!r} with E = {young:g} gives a bulk modulus beyond floating point")
        return bulk, shear
    if has_k:
        if bulk_modulus is None or shear_modulus is None:
            lacking = "bulk_modulus" if bulk_modulus is None else "shear_modulus"
            raise ValueError(
                f"{lacking} is required with {'shear_modulus' if bulk_modulus is None else 'bulk_modulus'}"
            )
        return finite_number("bulk_modulus", bulk_modulus, gt=0.0), finite_number(
            "shear_modulus", shear_modulus, gt=0.0
        )
    raise ValueError("missing elastic constants: give E and nu, or bulk_modulus and shear_modulus")
