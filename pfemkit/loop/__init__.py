"""The PFEM time loop (the paper's Fig. 1) as one module per step; :func:`simulate` runs it."""

from .driver import SimulationResult, simulate

__all__ = ["SimulationResult", "simulate"]
