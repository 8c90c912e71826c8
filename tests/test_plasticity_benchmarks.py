"""Elastoplastic benchmarks with closed-form answers: the thick cylinder (tests/cylinder.py).

1. Perfect plasticity, elastic-plastic expansion: the outer radial
   displacement follows Hill's solution as the plastic front crosses the wall.
2. Near the limit load: the structure carries 98 % of p_lim, and the
   load-controlled run stops (cleanly, converged = False) before 1.04 p_lim.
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
