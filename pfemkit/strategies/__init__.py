"""The PFEM loop's exchangeable steps: the four interfaces and pfemkit's implementations.

The interfaces and the data they exchange are in :mod:`pfemkit.strategies.base`;
each implementation is one module here. They are registered through entry
points (see :mod:`pfemkit.plugins`), as a third party's would be.
"""

from .base import (
    BoundaryDetector,
    CloudMesh,
    CloudScale,
    ContactModel,
    ContactReport,
    ContactStep,
    Refiner,
    Remesher,
    Shape,
    StepMesh,
)

__all__ = [
    "BoundaryDetector",
    "CloudMesh",
    "CloudScale",
    "ContactModel",
    "ContactReport",
    "ContactStep",
    "Refiner",
    "Remesher",
    "Shape",
    "StepMesh",
]
