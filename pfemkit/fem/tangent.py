"""Exact derivatives of stress updates by complex-step differentiation.

For an analytic map ``P(f)``, ``dP/df_kl = Im P(f + i h e_kl) / h`` holds to
round-off for tiny ``h`` because no difference of nearly equal numbers is
formed (Squire & Trapp 1998; used for consistent tangents by Tanaka et al.,
CMAME 269, 2014). Applied to the whole algorithmic update (predictor,
return map, stress), this *is* the consistent tangent of the algorithm,
including the geometric stiffness, at the price of four batched complex
evaluations.
"""

import numpy as np

from ..errors import InadmissibleState

STEP = 1e-30
_COMPONENTS = ((0, 0), (0, 1), (1, 0), (1, 1))


def perturbed(f2):
    """The four complex-perturbed copies of ``f2`` ``(n, 2, 2)``, stacked to ``(4n, 2, 2)``."""
    n = f2.shape[0]
    fc = np.repeat(f2[None].astype(complex), 4, axis=0)
    for k, (a, b) in enumerate(_COMPONENTS):
        fc[k, :, a, b] += 1j * STEP
    return fc.reshape(4 * n, 2, 2)


def split(value, n):
    """Real value and derivative from a batched complex result of shape ``(4n, ...)``.

    Returns ``(value (n, ...), derivative (n, ..., 2, 2))``.
    """
    v = value.reshape((4, n) + value.shape[1:])
    real = v[0].real
    deriv = np.empty(real.shape + (2, 2))
    for k, (a, b) in enumerate(_COMPONENTS):
        deriv[..., a, b] = v[k].imag / STEP
    return real, deriv


def evaluate(fun, f2, state, *args, tangent=True):
    """Call a stress update ``fun(f2, state, *args) -> (outputs, rest)`` with or without derivatives.

    ``state`` is a :class:`MaterialState` or an ``(n, k)`` array of state columns.
    ``outputs`` is a tuple of arrays to differentiate with respect to ``f2``;
    ``rest`` anything else the update returns (its first ``n`` points are
    the real values). Per-point ``args`` are tiled for the batched call.
    Returns ``(values, derivatives or None, rest)`` and raises
    :class:`InadmissibleState` if a value is not finite.
    """
    n = f2.shape[0]
    if tangent:
        tiled = np.tile(state, (4, 1)) if isinstance(state, np.ndarray) else state.repeat(4)
        outputs, rest = fun(perturbed(f2), tiled, *(np.tile(a, 4) for a in args))
        pairs = [split(o, n) for o in outputs]
        values, derivatives = tuple(p[0] for p in pairs), tuple(p[1] for p in pairs)
    else:
        values, rest = fun(f2, state, *args)
        derivatives = None
    if not all(np.all(np.isfinite(v)) for v in values):
        raise InadmissibleState("non-finite stress")
    return values, derivatives, rest
