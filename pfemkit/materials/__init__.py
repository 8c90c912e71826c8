"""Constitutive models. A registry (a plain dict) maps the scene's
``material.model`` name to a factory; built-ins register the same way a third
party would, through :func:`register_material`.

A factory receives a :class:`pfemkit.scene.reader.TableReader` on the
``[material]`` table and returns a material object with ``bulk_modulus``,
``shear_modulus`` and ``update(f, state) -> (s, new_state)``.
"""

from .j2 import J2Plasticity
from .neo_hookean import NeoHookean
from .state import MaterialState

_MATERIALS = {}


def register_material(name, factory):
    """Register ``factory(reader) -> material`` under ``name``."""
    if not callable(factory):
        raise TypeError(f"material factory for {name!r} is not callable")
    _MATERIALS[name] = factory


def material_factory(name):
    """The factory registered under ``name`` (``KeyError`` if there is none)."""
    return _MATERIALS[name]


def material_names():
    """Registered model names, sorted."""
    return sorted(_MATERIALS)


def _elastic_moduli(reader):
    has_e = reader.has("E") or reader.has("nu")
    has_k = reader.has("bulk_modulus") or reader.has("shear_modulus")
    if has_e and has_k:
        reader.fail("give either E and nu, or bulk_modulus and shear_modulus, not both")
    if has_e:
        from .moduli import from_young_poisson

        young = reader.number("E", gt=0.0)
        nu = reader.number("nu", gt=-1.0, lt=0.5)
        return from_young_poisson(young, nu)
    if has_k:
        return reader.number("bulk_modulus", gt=0.0), reader.number("shear_modulus", gt=0.0)
    reader.fail("missing elastic constants: give E and nu, or bulk_modulus and shear_modulus")


def _neo_hookean(reader):
    bulk, shear = _elastic_moduli(reader)
    return NeoHookean(bulk, shear)


def _j2(reader):
    bulk, shear = _elastic_moduli(reader)
    yield_stress = reader.number("yield_stress", gt=0.0)
    hardening = reader.number("hardening_modulus", ge=0.0, default=0.0)
    sat = reader.number("saturation_stress", gt=0.0, default=None)
    delta = reader.number("saturation_exponent", ge=0.0, default=0.0)
    if sat is not None and sat < yield_stress:
        reader.fail_key("saturation_stress", f"must be >= yield_stress ({yield_stress:g}), got {sat:g}")
    if (sat is not None) != reader.has("saturation_exponent"):
        reader.fail("saturation_stress and saturation_exponent go together")
    return J2Plasticity(bulk, shear, yield_stress, hardening, sat, delta)


register_material("neo-hookean", _neo_hookean)
register_material("j2", _j2)

__all__ = [
    "J2Plasticity",
    "MaterialState",
    "NeoHookean",
    "material_factory",
    "material_names",
    "register_material",
]
