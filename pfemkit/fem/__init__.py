"""Finite-element formulations on P1 triangles (scikit-fem) and the Newton solver.

The registry :data:`pfemkit.plugins.FORMULATIONS` maps ``formulation.kind``
to a factory ``factory(reader, material) -> formulation``; built-ins are
declared in the ``pfemkit.formulations`` entry-point group like any extension.
"""

from .displacement import DisplacementFormulation
from .mixed_up import MixedUPFormulation
from .nodal_pressure import NodalPressureFormulation

DEFAULT_FORMULATION = "mixed-up"
from ..plugins import FORMULATIONS


def register_formulation(name, factory):
    """Register ``factory(reader, material) -> formulation`` under ``name`` at run time."""
    FORMULATIONS.register(name, factory)


def formulation_factory(name):
    """The factory registered under ``name``."""
    return FORMULATIONS.load(name)


def formulation_names():
    """Registered formulation names, sorted."""
    return FORMULATIONS.names()


def displacement_from_scene(reader, material):
    """Plain P1 displacement formulation (locks for isochoric flow)."""
    return DisplacementFormulation()


def nodal_pressure_from_scene(reader, material):
    """Averaged nodal pressure formulation."""
    return NodalPressureFormulation()


def mixed_up_from_scene(reader, material):
    """P1-P1 mixed u-p formulation with pressure-projection stabilization."""
    return MixedUPFormulation(reader.number("stabilization", gt=0.0, default=1.0))

__all__ = [
    "DEFAULT_FORMULATION",
    "DisplacementFormulation",
    "MixedUPFormulation",
    "NodalPressureFormulation",
    "formulation_factory",
    "formulation_names",
    "register_formulation",
]
