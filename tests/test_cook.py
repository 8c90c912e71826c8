"""Cook's membrane, nearly incompressible neo-Hookean, plane strain.

Set-up: vertices (0,0), (48,44), (48,60), (0,44); left edge clamped; total
vertical shear force 100 on the right edge; mu = 80.1938, kappa = 40.0942e4.
Reference: top-right corner vertical displacement 6.9083 (T. Elguedj,
Y. Bazilevs, V. M. Calo, T. J. R. Hughes, "B-bar and F-bar projection methods
for nearly incompressible linear and non-linear elasticity and plasticity
using higher-order NURBS elements", Comput. Methods Appl. Mech. Engrg. 197
(2008) 2732-2762; 128x128 mesh). At 32 elements per side the locking-free formulations
must be within 2 %; plain P1 locks and must fall far short.
"""

import os

import pytest

import pfemkit

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "examples", "cook_membrane.toml")
REFERENCE = 6.9083


def tip(kind):
    result = pfemkit.simulate(pfemkit.load_scene(EXAMPLE, [f'formulation.kind="{kind}"']))
    assert result.converged
    assert abs(result.history["reaction_clamp_y"][-1] + 100.0) < 1e-6  # equilibrium with the load
    return result.history["probe_tip_uy"][-1]


@pytest.mark.parametrize("kind", ["mixed-up", "nodal-pressure"])
def test_locking_free_within_two_percent(kind):
    assert abs(tip(kind) / REFERENCE - 1.0) < 0.02


def test_plain_p1_locks():
    # measured: 2.91, i.e. 42 % of the reference (docs/verification.md)
    assert tip("displacement") < 0.5 * REFERENCE
