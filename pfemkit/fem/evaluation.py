"""What a formulation returns for one trial solution of a step."""

from dataclasses import dataclass

import numpy as np

from ..errors import InadmissibleState
from ..materials.state import MaterialState
from .kinematics import det2


@dataclass(frozen=True)
class Evaluation:
    """Internal force, tangent and the element (centroid) results of one trial.

    ``force`` covers every unknown (displacement first, then any pressure);
    ``stress`` is the Cauchy stress ``(M, 3, 3)``; ``state`` the updated
    internal variables; ``j`` the volume ratio of the step per element.
    Formulations that measure volume on the particles (nodal pressure) also
    return the particles' new ``Je`` and pressure.
    """

    force: np.ndarray
    tangent: object
    stress: np.ndarray
    state: MaterialState
    j: np.ndarray
    nodal_Je: np.ndarray | None = None
    nodal_pressure: np.ndarray | None = None


def checked_jacobian(f2):
    """``det f`` per element; raise :class:`InadmissibleState` if any element inverts."""
    j = det2(f2)
    if not np.all(np.isfinite(j)):
        raise InadmissibleState("non-finite deformation gradient")
    if np.any(j <= 0.0):
        raise InadmissibleState(f"{int(np.sum(j <= 0))} element(s) inverted (J <= 0)")
    return j


def head_state(state, n):
    """The real part of the first ``n`` points of a (batched, complex) state."""
    return MaterialState(state.bbar_e[:n].real.copy(), state.Je[:n].real.copy(), state.alpha[:n].real.copy())
