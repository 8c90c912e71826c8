"""Plane-strain kernels of the built-in materials on component arrays.

In plane strain every symmetric tensor of the models (``bbar_e``, the
Kirchhoff stress) has the form ``[[xx, xy, 0], [xy, yy, 0], [0, 0, zz]]``,
so it is stored as four component arrays ``(xx, yy, zz, xy)`` (the order of
:data:`pfemkit.materials.state.VOIGT`) and every operation of the 3x3 update
becomes a few element-wise operations over all points. This is the same
algorithm as :meth:`J2Plasticity.update` and :meth:`NeoHookean.update`
(tests/test_plane_strain.py compares them), several times faster for the
batched complex-step tangent, whose cost is mostly array overhead on tiny
3x3 matrices.

Functions take and return tuples of arrays; everything stays analytic in the
deformation gradient for complex steps.
"""

import numpy as np

SQRT23 = np.sqrt(2.0 / 3.0)


def pushed_forward(f2, state_columns):
    """Elastic predictor ``bbar_tr = fbar bbar_n fbar^T``, ``Je = det f Je_n``.

    ``f2`` is ``(n, 2, 2)`` (``f33 = 1``); ``state_columns`` the ``(n, 6)``
    particle-state columns ``(b_xx, b_yy, b_zz, b_xy, Je, alpha)``. Returns
    ``((b_xx, b_yy, b_zz, b_xy), Je)``.
    """
    a, b, c, d = f2[:, 0, 0], f2[:, 0, 1], f2[:, 1, 0], f2[:, 1, 1]
    Bxx, Byy, Bzz, Bxy = (state_columns[:, k] for k in range(4))
    j = a * d - b * c
    scale = j ** (-2.0 / 3.0)
    row0 = (a * Bxx + b * Bxy, a * Bxy + b * Byy)  # first row of f B
    row1 = (c * Bxx + d * Bxy, c * Bxy + d * Byy)
    bxx = scale * (row0[0] * a + row0[1] * b)
    bxy = scale * (row0[0] * c + row0[1] * d)
    byy = scale * (row1[0] * c + row1[1] * d)
    bzz = scale * Bzz
    return (bxx, byy, bzz, bxy), j * state_columns[:, 4]


def deviatoric(t):
    """``(dev t, tr t / 3)`` of a component tuple."""
    third = (t[0] + t[1] + t[2]) / 3.0
    return (t[0] - third, t[1] - third, t[2] - third, t[3]), third


def norm(t):
    """Frobenius norm of a symmetric plane tensor (the shear component counts twice); analytic."""
    return np.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2] + 2.0 * t[3] * t[3])


def neo_hookean(material, f2, state_columns):
    """Deviatoric Kirchhoff stress components and new state columns of :class:`NeoHookean`."""
    bbar, Je = pushed_forward(f2, state_columns)
    dev, _ = deviatoric(bbar)
    mu = material.shear_modulus
    s = tuple(mu * x for x in dev)
    return s, _columns(bbar, Je, state_columns[:, 5])


def j2(material, f2, state_columns):
    """Deviatoric Kirchhoff stress components and new state columns of a J2 material.

    ``material`` provides ``plane_return`` (:class:`J2Plasticity`,
    :class:`~pfemkit.materials.johnson_cook.JohnsonCook`): the flow stress is
    all that differs between them.
    """
    mu = material.shear_modulus
    bbar_tr, Je, s_tr, third, norm_tr = plane_trial(mu, f2, state_columns)
    alpha_n = state_columns[:, 5]
    mubar = mu * third
    plastic, dgamma = material.plane_return(norm_tr, mubar, alpha_n)
    if not np.any(plastic):
        return s_tr, _columns(bbar_tr, Je, alpha_n)
    return radial_return(mu, s_tr, norm_tr, mubar, third, bbar_tr, Je, alpha_n, plastic, dgamma)


def plane_trial(mu, f2, state_columns):
    """The elastic trial state on components: ``(bbar_tr, Je, s_tr, tr(bbar_tr)/3, |s_tr|)``."""
    bbar_tr, Je = pushed_forward(f2, state_columns)
    dev, third = deviatoric(bbar_tr)
    s_tr = tuple(mu * x for x in dev)
    return bbar_tr, Je, s_tr, third, norm(s_tr)


def radial_return(mu, s_tr, norm_tr, mubar, third, bbar_tr, Je, alpha_n, plastic, dgamma):
    """The stress and state columns after the return by ``dgamma`` on the ``plastic`` points (elastic elsewhere)."""
    # s = s_tr (1 - 2 mubar dgamma / |s_tr|) on the plastic points, s_tr elsewhere
    safe_norm = np.where(plastic, norm_tr, 1.0)
    factor = np.where(plastic, 1.0 - 2.0 * mubar * dgamma / safe_norm, 1.0)
    s = tuple(factor * x for x in s_tr)
    alpha = alpha_n + SQRT23 * dgamma
    return s, _columns(plastic_bbar(mu, s, third, bbar_tr, plastic), Je, alpha)


def plastic_bbar(mu, s, third, bbar_tr, plastic):
    """``bbar_e`` after the return: ``s / mu + I 1`` at the ``plastic`` points, the trial elsewhere.

    ``I`` is the spherical part that keeps ``det bbar_e = 1`` (:func:`isochoric_trace`,
    from ``third = tr(bbar_tr)/3``): the plastic flow is isochoric, and the
    stored energy ``mu/2 (tr bbar_e - 3)`` holds for a unimodular ``bbar_e`` only.
    """
    # only the plastic points: the cubic is the update's one per-point loop, elastic points keep the trial
    d = tuple(x[plastic] / mu for x in s)
    second = 0.5 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + 2.0 * d[3] * d[3])
    spherical = isochoric_trace(second, d[2] * (d[0] * d[1] - d[3] * d[3]), third[plastic])
    bbar = tuple(x.copy() for x in bbar_tr)
    for k in range(3):
        bbar[k][plastic] = d[k] + spherical
    bbar[3][plastic] = d[3]
    return bbar


def isochoric_trace(second, third_invariant, start):
    """The root ``I`` of ``det(d + I 1) = I^3 - J2 I + J3 = 1`` nearest ``start``.

    ``d`` is a deviator (``s / mu`` after the return) with invariants
    ``J2 = tr(d^2)/2`` (``second``) and ``J3 = det d`` (``third_invariant``);
    ``bbar_e = d + I 1`` is then unimodular, as the multiplicative model
    defines it (``bbar_e = Je^(-2/3) Fe Fe^T``, seed paper eq. 4). Simo's
    update keeps the trial's trace instead, ``I = tr(bbar_tr)/3`` (Simo &
    Hughes, *Computational Inelasticity*, Box 9.1), and so lets ``det
    bbar_e`` drift from 1 over a large plastic flow: by 1.9 % in
    plane-strain simple shear to an equivalent plastic strain of 1.15 in
    1000 steps, by 12 % in 40, up to 66 % in the chip of the README main
    job. Keeping the deviator (the returned stress) and choosing the
    spherical part is pfemkit's choice (docs/formulation.md). Newton from
    ``start`` (a relative distance of order ``J2``) converges in two or
    three iterations; it stays analytic for complex steps.
    """
    x = start
    for _ in range(ISOCHORIC_ITERATIONS):
        x = x - (x * x * x - second * x + third_invariant - 1.0) / (3.0 * x * x - second)
    return x


# Newton passes of isochoric_trace: the first correction is of order J2 ~ (sigma_y / mu)^2 ~ 1e-5
# relative, so two passes reach round-off for any stress a metal holds; five leave a wide margin
ISOCHORIC_ITERATIONS = 5


def _columns(bbar, Je, alpha):
    dtype = np.result_type(*bbar, Je, alpha)
    out = np.empty((len(Je), 6), dtype=dtype)
    for k in range(4):
        out[:, k] = bbar[k]
    out[:, 4] = Je
    out[:, 5] = alpha
    return out
