"""The Newton correction of a shifted tangent, where the plain one climbs or inverts an element.

Levenberg-Marquardt on the displacement block: docs/formulation.md, "The
shifted correction".
"""

import logging

import numpy as np
import scipy.sparse as sp

from ..timing import phase
from . import linear

log = logging.getLogger(__name__)

# where the plain correction is not a descent direction of the potential, or its full step inverts
# an element, the displacement block of the tangent is shifted by these multiples of the median of
# its diagonal, in turn, until neither holds (Levenberg-Marquardt); each shift costs one more
# factorisation (docs/formulation.md)
DESCENT_SHIFTS = (1e-3, 1e-2, 1e-1, 1.0)


def _slope(problem, dz, R):
    """The potential's slope ``dz . R`` over the free displacement unknowns."""
    free = problem.free
    displacements = free[free < problem.n_u]
    return float(dz[displacements] @ R[displacements])


def shifted_correction(problem, z, K, R, dz, linear_kind):
    """``dz``, or the first shifted correction that descends and keeps every element, if ``dz`` does not.

    A tangent that is not positive definite on the displacements (a sliver
    element, or a particle hanging by one element, pressed by the tool) gives
    a correction along which the potential rises, and a nearly singular one
    a correction that throws a loose particle several spacings and inverts
    its elements. The energy line search then falls back on the residual
    rule, or halves the length until no element inverts; either way the
    whole body advances a few hundredths of the correction an iteration
    while one particle sets the length (docs/formulation.md). Shifting the
    displacement block by ``lambda I``, with ``lambda`` a multiple
    (:data:`DESCENT_SHIFTS`) of the median of its diagonal, damps the soft
    modes far more than the stiff ones, and for ``lambda`` large enough the
    correction descends. The pressure block is left alone: the shift then
    makes the Schur complement on the displacements more definite. ``dz``
    itself is returned when it is fine or no shift gives a better one.
    """
    inverts = getattr(problem, "inverts", lambda z: False)  # (a problem without elements inverts none)
    if _slope(problem, dz, R) < 0.0 and not inverts(z + dz):
        return dz
    free = problem.free
    on_u = (free < problem.n_u).astype(float)
    scale = float(np.median(np.abs(K.diagonal()[on_u > 0])))
    for shift in DESCENT_SHIFTS:
        try:
            with phase("linear_solve"):
                shifted = linear.factorize((K + sp.diags(shift * scale * on_u)).tocsc(), linear_kind)(-R[free])
        except RuntimeError:
            continue
        trial = np.zeros_like(dz)
        trial[free] = shifted
        if np.all(np.isfinite(trial)) and _slope(problem, trial, R) < 0.0 and not inverts(z + trial):
            log.debug("correction with the tangent shifted by %.0e of its diagonal", shift)
            return trial
    return dz
