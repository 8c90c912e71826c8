"""Finite-element formulations on P1 triangles (scikit-fem) and the Newton solver.

A scene's ``formulation.kind`` names a formulation class registered in the
``pfemkit.formulations`` entry-point group; it is constructed with the rest
of the ``[formulation]`` table as keyword options.
"""

from .displacement import DisplacementFormulation
from .mixed_up import MixedUPFormulation
from .nodal_pressure import NodalPressureFormulation

DEFAULT_FORMULATION = "mixed-up"

__all__ = ["DEFAULT_FORMULATION", "DisplacementFormulation", "MixedUPFormulation", "NodalPressureFormulation"]
