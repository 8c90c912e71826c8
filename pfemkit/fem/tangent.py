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
