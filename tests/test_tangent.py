"""The assembled tangent is the derivative of the assembled residual.

Central finite differences of the internal force, column by column, against
the consistent (complex-step) tangent, in an elastic and in a plastic state.
"""

import numpy as np
import pytest

from pfemkit.fem import DisplacementFormulation, MixedUPFormulation, NodalPressureFormulation
from pfemkit.fem.forms import Bases
from pfemkit.materials import J2Plasticity, MaterialState
from pfemkit.materials.moduli import from_young_poisson
from pfemkit.mesh.generate import polygon_mesh


def _fd_error(system, z, scale):
    K = system.evaluate(z).tangent.toarray()
    Kfd = np.empty_like(K)
    for i in range(len(z)):
        h = 1e-6 * scale[i]
        e = np.zeros_like(z)
        e[i] = h
        Kfd[:, i] = (system.evaluate(z + e, False).force - system.evaluate(z - e, False).force) / (2 * h)
    # each block (uu, up, pu, pp) against its own scale: a wrong K_pp must not hide behind a large K_uu
    n_u = system.n_u
    blocks = [(slice(0, n_u), slice(0, n_u))]
    if K.shape[0] > n_u:
        rest = slice(n_u, None)
        blocks += [(slice(0, n_u), rest), (rest, slice(0, n_u)), (rest, rest)]
    errors = []
    for rows, cols in blocks:
        exact, approx = K[rows, cols], Kfd[rows, cols]
        size = max(np.max(np.abs(exact)), np.max(np.abs(approx)))
        if size > 0:
            errors.append(np.max(np.abs(exact - approx)) / size)
    return max(errors)


@pytest.mark.parametrize(
    "formulation",
    [DisplacementFormulation(), MixedUPFormulation(), NodalPressureFormulation()],
    ids=lambda f: f.name,
)
@pytest.mark.parametrize("regime", ["elastic", "plastic"])
def test_tangent_matches_finite_differences(formulation, regime):
    points, tris = polygon_mesh([[0, 0], [1.0, 0], [1.2, 0.7], [0.1, 0.8]], 0.25)
    bulk, shear = from_young_poisson(210e3, 0.3)
    material = J2Plasticity(bulk, shear, 450.0, 129.0, saturation_stress=700.0, saturation_exponent=16.0)
    rng = np.random.default_rng(3)
    # a pre-deformed, pre-yielded start state makes the check less special
    state = MaterialState.virgin(len(tris))
    if regime == "plastic":
        state = MaterialState(state.bbar_e, state.Je, np.full(len(tris), 0.05))
    nodal_Je = 1.0 + 0.01 * rng.random(len(points))  # a particle state off the reference
    system = formulation.system(Bases.build(points, tris), material, state, nodal_Je=nodal_Je)
    amplitude = 1e-4 if regime == "elastic" else 2e-2
    z = system.initial_guess(np.zeros(len(points)))
    z[: system.n_u] = amplitude * rng.standard_normal(system.n_u)
    scale = np.full(len(z), amplitude)
    if formulation.has_pressure:
        z[system.n_u :] = 200.0 * rng.standard_normal(len(points))
        scale[system.n_u :] = 200.0
    ev = system.evaluate(z)
    yielded = np.mean(ev.state.alpha > state.alpha + 1e-12)
    if regime == "elastic":
        assert yielded == 0.0
    else:
        assert yielded > 0.5
    assert _fd_error(system, z, scale) < 1e-6
