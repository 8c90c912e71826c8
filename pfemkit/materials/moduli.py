"""Conversion between the usual pairs of isotropic elastic constants."""


def from_young_poisson(young, poisson):
    """Return ``(bulk_modulus, shear_modulus)`` for Young's modulus and Poisson's ratio."""
    return young / (3.0 * (1.0 - 2.0 * poisson)), young / (2.0 * (1.0 + poisson))


def to_young_poisson(bulk, shear):
    """Return ``(young, poisson)`` for a bulk and a shear modulus."""
    young = 9.0 * bulk * shear / (3.0 * bulk + shear)
    poisson = (3.0 * bulk - 2.0 * shear) / (2.0 * (3.0 * bulk + shear))
    return young, poisson
