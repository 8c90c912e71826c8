"""Finite-element formulations on P1 triangles (scikit-fem) and the Newton solver.

A registry (a plain dict) maps ``formulation.kind`` to a factory
``factory(reader, material) -> formulation``; built-ins use
:func:`register_formulation` like any extension.
"""

from .displacement import DisplacementFormulation
from .mixed_up import MixedUPFormulation
from .nodal_pressure import NodalPressureFormulation

DEFAULT_FORMULATION = "mixed-up"
_FORMULATIONS = {}


def register_formulation(name, factory):
    """Register ``factory(reader, material) -> formulation`` under ``name``."""
    if not callable(factory):
        raise TypeError(f"formulation factory for {name!r} is not callable")
    _FORMULATIONS[name] = factory


def formulation_factory(name):
    """The factory registered under ``name``."""
    return _FORMULATIONS[name]


def formulation_names():
    """Registered formulation names, sorted."""
    return sorted(_FORMULATIONS)


register_formulation("displacement", lambda reader, material: DisplacementFormulation())
register_formulation("nodal-pressure", lambda reader, material: NodalPressureFormulation())
register_formulation(
    "mixed-up",
    lambda reader, material: MixedUPFormulation(reader.number("stabilization", gt=0.0, default=1.0)),
)

__all__ = [
    "DEFAULT_FORMULATION",
    "DisplacementFormulation",
    "MixedUPFormulation",
    "NodalPressureFormulation",
    "formulation_factory",
    "formulation_names",
    "register_formulation",
]
