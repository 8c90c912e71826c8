"""The ``none`` refiner: plain PFEM, a fixed number of particles."""

from .base import Refiner


class NoRefinement(Refiner):
    """Return the cloud unchanged (registered as ``none``)."""

    def __init__(self):
        pass

    def refine(self, particles, mesh):
        """The same cloud."""
        return particles
