"""Homogeneous plane-strain compression and tension on frictionless supports.

The FE result must match an independent integration of the same
constitutive algorithm (Simo's, written out below on principal stretches in
plain Python scalars) to 1e-8: the deformation is F = diag(l1, l2, 1) with
l2 prescribed and l1 found from sigma_xx = 0 by a scalar root search.
"""

import math

import numpy as np
import pytest
from conftest import block_scene, unimodular
from scipy.optimize import brentq

import pfemkit

E, NU, SY, K = 210e3, 0.3, 450.0, 129.0
KAPPA, MU = E / (3 * (1 - 2 * NU)), E / (2 * (1 + NU))


def sat_flow(alpha, s_inf=None, delta=0.0):
    sy = SY + K * alpha
    if s_inf is not None:
        sy += (s_inf - SY) * (1.0 - math.exp(-delta * alpha))
    return sy


def point_update(b, Je, alpha, f1, f2, s_inf=None, delta=0.0):
    """One step of Simo's algorithm on principal components; returns stresses and state."""
    j = f1 * f2
    fb = [f1 * j ** (-1 / 3), f2 * j ** (-1 / 3), j ** (-1 / 3)]
    btr = [fb[i] ** 2 * b[i] for i in range(3)]
    tr3 = sum(btr) / 3.0
    s = [MU * (bi - tr3) for bi in btr]
    norm = math.sqrt(sum(si * si for si in s))
    mubar = MU * tr3
    ftr = norm - math.sqrt(2 / 3) * sat_flow(alpha, s_inf, delta)
    Je1 = Je * j
    if ftr > 0:
        g = lambda dg: (
            norm
            - 2 * mubar * dg
            - math.sqrt(2 / 3)
            * sat_flow(  # noqa: E731
                alpha + math.sqrt(2 / 3) * dg, s_inf, delta
            )
        )
        dg = brentq(g, 0.0, norm / (2 * mubar), xtol=1e-20, rtol=1e-15, maxiter=500)
        s = [si * (1 - 2 * mubar * dg / norm) for si in s]
        alpha = alpha + math.sqrt(2 / 3) * dg
        btr = unimodular([si / MU for si in s])
    p = 0.5 * KAPPA * (Je1 - 1 / Je1)
    sigma = [si / Je1 + p for si in s]
    return sigma, btr, Je1, alpha


def reference_path(l2_path, s_inf=None, delta=0.0):
    """sigma_yy and l1 along prescribed l2 with sigma_xx = 0."""
    b, Je, alpha, l1_prev, l2_prev = [1.0, 1.0, 1.0], 1.0, 0.0, 1.0, 1.0
    out = []
    for l2 in l2_path:
        f2 = l2 / l2_prev

        def sxx(f1, b=b, Je=Je, alpha=alpha, f2=f2):  # this step's start, bound now
            return point_update(b, Je, alpha, f1, f2, s_inf, delta)[0][0]

        f1 = brentq(sxx, 0.5, 2.0, xtol=1e-15, rtol=1e-15)
        sigma, b, Je, alpha = point_update(b, Je, alpha, f1, f2, s_inf, delta)
        l1_prev, l2_prev = l1_prev * f1, l2
        out.append((l1_prev, sigma[1], alpha))
    return np.array(out)


@pytest.mark.parametrize("kind", ["mixed-up", "nodal-pressure", "displacement"])
@pytest.mark.parametrize("stroke", [-0.25, 0.15], ids=["compression", "tension"])
@pytest.mark.parametrize("saturation", [False, True], ids=["linear", "saturation"])
def test_matches_independent_integration(kind, stroke, saturation):
    material = {"model": "j2", "E": E, "nu": NU, "yield_stress": SY, "hardening_modulus": K}
    s_inf, delta = (None, 0.0)
    if saturation:
        s_inf, delta = 715.0, 16.93  # Simo's steel (Simo & Hughes 1998, sec. 9.4)
        material.update(saturation_stress=s_inf, saturation_exponent=delta)
    steps = 12
    result = pfemkit.simulate(block_scene(material, kind=kind, spacing=0.34, steps=steps, top=stroke))
    assert result.converged
    h = result.history
    ref = reference_path([1.0 + stroke * (k + 1) / steps for k in range(steps)], s_inf, delta)
    l1 = 1.0 + h["probe_corner_ux"]
    sigma_yy = h["reaction_top_y"] / l1  # force per unit thickness over the current width
    assert ref[-1, 2] > 0.1  # large plastic strain
    np.testing.assert_allclose(l1, ref[:, 0], rtol=1e-8)
    np.testing.assert_allclose(sigma_yy, ref[:, 1], rtol=1e-8)
    np.testing.assert_allclose(result.particles.alpha, ref[-1, 2], rtol=1e-8)
