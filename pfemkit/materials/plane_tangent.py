"""The consistent tangent of the plane-strain J2 update in closed form (Simo & Hughes, Box 9.2).

:func:`pfemkit.materials.plane_strain.j2` is differentiated here by hand, in
forward mode: every intermediate quantity of the update carries its
derivative with respect to the four components ``(a, b, c, d)`` of the
relative deformation gradient ``f = [[a, b], [c, d]]`` as a trailing axis of
length 4. The radial return contributes through the implicit derivative of
its consistency condition

    g(dgamma) = f_tr - 2 mubar dgamma - sqrt(2/3) (sigma_y(alpha_n + sqrt(2/3) dgamma) - sigma_y(alpha_n)) = 0,

    d dgamma = (d f_tr - 2 dgamma d mubar) / (2 mubar + 2/3 sigma_y'(alpha)),

which is Simo's algorithmic tangent written for the components pfemkit
stores. The Johnson-Cook material has the same algorithm with a flow stress
that also depends on the step's rate ``sqrt(2/3) dgamma / dt`` and on the
temperature; its ``2/3 sigma_y'`` is the derivative of its own consistency
condition (``return_slope`` of each material), the rest is unchanged. The
result is the exact derivative of the algorithm, so it equals the
complex-step tangent of :mod:`pfemkit.fem.tangent` (the test oracle,
tests/test_plane_tangent.py) at the cost of one real evaluation and a few
dozen element-wise products, where the complex step costs four complex ones.
A neo-Hookean solid is the elastic branch.
"""

import numpy as np

from .plane_strain import SQRT23, _columns, deviatoric, norm, plastic_bbar, pushed_forward

# derivatives of a, b, c, d with respect to (a, b, c, d)
_E = np.eye(4)


def j2_derivatives(material, f2, state_columns):
    """``(s, ds, Je, dJe, columns)`` of the plane-strain update of ``material`` (J2, Johnson-Cook or neo-Hookean).

    ``s`` is the tuple of deviatoric Kirchhoff components ``(xx, yy, zz, xy)``
    and ``ds`` their derivatives, each ``(n, 4)`` over ``(a, b, c, d)``;
    ``Je``/``dJe`` the new elastic volume ratio and its derivative;
    ``columns`` the new state columns, as :func:`~pfemkit.materials.plane_strain.j2` returns.
    """
    a, b, c, d = (f2[:, 0, 0], f2[:, 0, 1], f2[:, 1, 0], f2[:, 1, 1])
    Bxx, Byy, Bzz, Bxy = (state_columns[:, k] for k in range(4))
    zero = np.zeros_like(a)
    j = a * d - b * c
    dj = np.column_stack([d, -c, -b, a])
    scale = j ** (-2.0 / 3.0)
    dscale = (-2.0 / 3.0) * (scale / j)[:, None] * dj
    u_xx = a * a * Bxx + 2.0 * a * b * Bxy + b * b * Byy  # bbar_tr = scale * u (derivatives only)
    u_xy = a * c * Bxx + (a * d + b * c) * Bxy + b * d * Byy
    u_yy = c * c * Bxx + 2.0 * c * d * Bxy + d * d * Byy
    du_xx = np.column_stack([2 * (a * Bxx + b * Bxy), 2 * (a * Bxy + b * Byy), zero, zero])
    du_xy = np.column_stack([c * Bxx + d * Bxy, c * Bxy + d * Byy, a * Bxx + b * Bxy, a * Bxy + b * Byy])
    du_yy = np.column_stack([zero, zero, 2 * (c * Bxx + d * Bxy), 2 * (c * Bxy + d * Byy)])
    # the values exactly as plane_strain computes them (the same operations in the same order)
    bbar, Je = pushed_forward(f2, state_columns)
    dbbar = (
        dscale * u_xx[:, None] + scale[:, None] * du_xx,
        dscale * u_yy[:, None] + scale[:, None] * du_yy,
        dscale * Bzz[:, None],
        dscale * u_xy[:, None] + scale[:, None] * du_xy,
    )
    dJe = state_columns[:, 4][:, None] * dj
    dev, third = deviatoric(bbar)
    dthird = (dbbar[0] + dbbar[1] + dbbar[2]) / 3.0
    mu = material.shear_modulus
    s_tr = tuple(mu * x for x in dev)
    ds_tr = (mu * (dbbar[0] - dthird), mu * (dbbar[1] - dthird), mu * (dbbar[2] - dthird), mu * dbbar[3])
    alpha_n = state_columns[:, 5]
    if not hasattr(material, "flow_stress"):  # hyperelastic: the elastic branch everywhere
        return s_tr, ds_tr, Je, dJe, _columns(bbar, Je, alpha_n)
    norm_tr = norm(s_tr)
    mubar = mu * third
    plastic, dgamma = material.plane_return(norm_tr, mubar, alpha_n)
    if not np.any(plastic):
        return s_tr, ds_tr, Je, dJe, _columns(bbar, Je, alpha_n)
    safe = np.where(plastic, norm_tr, 1.0)
    dnorm = (
        s_tr[0][:, None] * ds_tr[0]
        + s_tr[1][:, None] * ds_tr[1]
        + s_tr[2][:, None] * ds_tr[2]
        + 2.0 * s_tr[3][:, None] * ds_tr[3]
    ) / safe[:, None]
    dmubar = mu * dthird
    alpha = alpha_n + SQRT23 * dgamma
    slope = material.return_slope(alpha_n, dgamma, plastic)  # d(sqrt(2/3) sigma_y)/d dgamma
    ddgamma = (dnorm - 2.0 * dgamma[:, None] * dmubar) / (2.0 * mubar + slope)[:, None]
    ddgamma[~plastic] = 0.0
    factor = np.where(plastic, 1.0 - 2.0 * mubar * dgamma / safe, 1.0)
    dfactor = np.where(
        plastic[:, None],
        -2.0 * (dmubar * dgamma[:, None] + mubar[:, None] * ddgamma) / safe[:, None]
        + (2.0 * mubar * dgamma / safe**2)[:, None] * dnorm,
        0.0,
    )
    s = tuple(factor * x for x in s_tr)
    ds = tuple(factor[:, None] * dx + dfactor * x[:, None] for x, dx in zip(s_tr, ds_tr))
    # the state's spherical part does not enter the stress, so it has no derivative here
    return s, ds, Je, dJe, _columns(plastic_bbar(mu, s, third, bbar, plastic), Je, alpha)


def mixed_piola(material, f2, state_columns, p_centroid):
    """First Piola stress, volumetric source and their derivatives for the mixed u-p formulation.

    Returns ``((P, g), (dP, dg), (sigma components, columns))`` in the layout of
    :func:`pfemkit.fem.tangent.evaluate`: ``dP (n, 2, 2, 2, 2)`` with
    ``dP[..., i, j, k, l] = d P_ij / d f_kl`` and ``dg (n, 2, 2)``.
    """
    from .neo_hookean import volumetric_pressure, volumetric_stiffness

    s, ds, Je, dJe, columns = j2_derivatives(material, f2, state_columns)
    sig = (s[0] / Je + p_centroid, s[1] / Je + p_centroid, s[2] / Je + p_centroid, s[3] / Je)
    dsig = tuple(dx / Je[:, None] - (x / Je**2)[:, None] * dJe for x, dx in zip(s, ds))
    a, b, c, d = (f2[:, 0, 0], f2[:, 0, 1], f2[:, 1, 0], f2[:, 1, 1])
    sxx, syy, _, sxy = sig
    dxx, dyy, _, dxy = dsig
    P = np.empty_like(f2)
    P[:, 0, 0] = sxx * d - sxy * b
    P[:, 0, 1] = sxy * a - sxx * c
    P[:, 1, 0] = sxy * d - syy * b
    P[:, 1, 1] = syy * a - sxy * c
    dP = np.empty(f2.shape + (4,))
    dP[:, 0, 0] = dxx * d[:, None] - dxy * b[:, None] + sxx[:, None] * _E[3] - sxy[:, None] * _E[1]
    dP[:, 0, 1] = dxy * a[:, None] - dxx * c[:, None] + sxy[:, None] * _E[0] - sxx[:, None] * _E[2]
    dP[:, 1, 0] = dxy * d[:, None] - dyy * b[:, None] + sxy[:, None] * _E[3] - syy[:, None] * _E[1]
    dP[:, 1, 1] = dyy * a[:, None] - dxy * c[:, None] + syy[:, None] * _E[0] - sxy[:, None] * _E[2]
    g = volumetric_pressure(Je, material.bulk_modulus)
    dg = volumetric_stiffness(Je, material.bulk_modulus)[:, None] * dJe
    n = f2.shape[0]
    return (P, g), (dP.reshape(n, 2, 2, 2, 2), dg.reshape(n, 2, 2)), (sig, columns)
