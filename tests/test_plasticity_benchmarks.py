"""Elastoplastic benchmarks with closed-form answers: the thick cylinder (tests/cylinder.py).

1. Perfect plasticity, elastic-plastic expansion: the outer radial
   displacement follows Hill's solution as the plastic front crosses the wall.
2. Near the limit load: the structure carries 98 % of p_lim, and the
   load-controlled run stops (cleanly, converged = False) before 1.04 p_lim.
3. At 0.9 p_lim, every element's radial and hoop stress against Hill's field
   (plastic for r < c, elastic beyond): no pressure oscillation, no smearing.
"""

import numpy as np
import pytest
from cylinder import P_ELASTIC, P_LIM, cylinder_scene, hill_outer_displacement

import pfemkit


@pytest.mark.parametrize("kind", ["mixed-up", "nodal-pressure"])
def test_outer_displacement_follows_hill(kind):
    p_max = 0.98 * P_LIM
    result = pfemkit.simulate(cylinder_scene(p_max, 14, kind=kind))
    assert result.converged
    h = result.history
    p = p_max * h["time"]
    ratio = h["probe_outer_ux"] / np.array([hill_outer_displacement(x) for x in p])
    assert np.sum(p > P_ELASTIC) >= 6  # the front crosses the wall in these points
    assert np.all(np.abs(ratio[p <= 0.92 * P_LIM] - 1) < 0.01)  # measured <= 0.45 %
    assert abs(ratio[-1] - 1) < 0.04  # 0.98 p_lim: front near the outer wall, measured 2.8 %
    assert result.particles.alpha.max() > 0
    # the symmetry line carries the pressure on the (deformed) inner radius
    u_inner = result.particles.displacement[np.argmin(np.abs(np.hypot(*result.particles.X0.T) - 100.0))]
    assert abs(-h["reaction_symx_x"][-1] / (p_max * (100.0 + np.hypot(*u_inner))) - 1) < 2e-3


def test_limit_load():
    amplitude = [[0.0, 0.0], [0.3, 0.9], [1.0, 1.04]]  # fine load steps from 0.9 p_lim on
    scene = cylinder_scene(P_LIM, 30, amplitude=amplitude)
    scene["solver"] = {"max_cutbacks": 2}
    result = pfemkit.simulate(scene)
    assert not result.converged  # no solution beyond the limit load
    carried = np.interp(result.history["time"][-1], [0.0, 0.3, 1.0], [0.0, 0.9, 1.04])
    assert 0.98 <= carried < 1.04, carried  # measured: 0.987


@pytest.mark.parametrize("kind", ["mixed-up", "nodal-pressure"])
def test_stress_field_follows_hill(kind):
    """sigma_r(r), sigma_theta(r) of Hill's solution, element by element (no smoothing)."""
    import math

    from cylinder import SY, A, B
    from scipy.optimize import brentq

    p = 0.9 * P_LIM
    result = pfemkit.simulate(cylinder_scene(p, 14, kind=kind))
    assert result.converged
    k = SY / math.sqrt(3.0)
    c = brentq(lambda c: k * (1 - c**2 / B**2 + 2 * math.log(c / A)) - p, A, B)  # the plastic front
    x = result.particles.x[result.triangles].mean(axis=1)
    r = np.linalg.norm(x, axis=1)
    n = x / r[:, None]
    t = np.column_stack([-n[:, 1], n[:, 0]])
    s = result.stress[:, :2, :2]
    s_r, s_t = np.einsum("ni,nij,nj->n", n, s, n), np.einsum("ni,nij,nj->n", t, s, t)
    plastic = r <= c
    hill_r = np.where(plastic, -p + 2 * k * np.log(r / A), -k * c**2 / B**2 * (B**2 / r**2 - 1))
    hill_t = np.where(plastic, hill_r + 2 * k, k * c**2 / B**2 * (B**2 / r**2 + 1))
    err_r, err_t = np.abs(s_r - hill_r) / SY, np.abs(s_t - hill_t) / SY
    assert plastic.mean() > 0.3 and (~plastic).mean() > 0.3  # both zones hold elements
    # measured at spacing 10 mm: largest 1.4 % / 2.1 % of sigma_y, RMS 0.31 % / 0.58 %
    assert err_r.max() < 0.03 and err_t.max() < 0.04
    assert np.sqrt(np.mean(err_r**2)) < 0.006 and np.sqrt(np.mean(err_t**2)) < 0.01
