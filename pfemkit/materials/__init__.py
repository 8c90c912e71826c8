"""Constitutive models. The registry :data:`pfemkit.plugins.MATERIALS` maps the
scene's ``material.model`` name to a factory; built-ins are declared in the
``pfemkit.materials`` entry-point group exactly as a third party's would be.

A factory receives a :class:`pfemkit.scene.reader.TableReader` on the
``[material]`` table and returns a material object with ``bulk_modulus``,
``shear_modulus`` and ``update(f, state) -> (s, new_state)``.
"""

from .j2 import J2Plasticity
from .neo_hookean import NeoHookean
from .state import MaterialState

from ..plugins import MATERIALS


def register_material(name, factory):
    """Register ``factory(reader) -> material`` under ``name`` at run time."""
    MATERIALS.register(name, factory)


def material_factory(name):
    """The factory registered under ``name`` (``KeyError`` if there is none)."""
    return MATERIALS.load(name)


def material_names():
    """Registered model names, sorted."""
    return MATERIALS.names()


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


def neo_hookean_from_scene(reader):
    """Neo-Hookean material from a ``[material]`` table."""
    bulk, shear = _elastic_moduli(reader)
    return NeoHookean(bulk, shear)


def j2_from_scene(reader):
    """J2 plasticity from a ``[material]`` table."""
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


__all__ = [
    "J2Plasticity",
    "MaterialState",
    "NeoHookean",
    "material_factory",
    "material_names",
    "register_material",
]
