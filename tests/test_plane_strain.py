"""The plane-strain component kernels reproduce the 3x3 material updates."""

import numpy as np
import pytest

from pfemkit.fem.kinematics import embed_plane_strain
from pfemkit.fem.tangent import perturbed
from pfemkit.materials import J2Plasticity, MaterialState, NeoHookean
from pfemkit.materials.state import VOIGT


def random_state(rng, n):
    """Admissible plane-strain states: bbar from a random in-plane stretch history, some plastic strain."""
    f = np.eye(2) + 2e-3 * rng.standard_normal((n, 2, 2))  # near the yield surface (sigma_Y / mu ~ 5e-3)
    f[np.linalg.det(f) <= 0.2] = np.eye(2)
    b2 = f @ np.swapaxes(f, 1, 2)
    b = np.zeros((n, 3, 3))
    b[:, :2, :2] = b2
    b[:, 2, 2] = 1.0 + 2e-3 * rng.standard_normal(n)
    b /= np.cbrt(np.linalg.det(b))[:, None, None]
    return MaterialState(b, 1.0 + 0.01 * rng.standard_normal(n), np.abs(0.1 * rng.standard_normal(n)))


MATERIALS = [
    NeoHookean(175000.0, 80769.0),
    J2Plasticity(175000.0, 80769.0, 450.0, 129.0),
    J2Plasticity(175000.0, 80769.0, 450.0, 0.0),
    J2Plasticity(175000.0, 80769.0, 300.0, 50.0, saturation_stress=600.0, saturation_exponent=15.0),
]


@pytest.mark.parametrize("material", MATERIALS, ids=lambda m: f"{m.name}-{getattr(m, 'hardening_modulus', '')}")
@pytest.mark.parametrize("complex_step", [False, True])
def test_plane_update_matches_the_3d_update(material, complex_step):
    rng = np.random.default_rng(5)
    n = 400
    state = random_state(rng, n)
    f2 = np.eye(2) + 3e-3 * rng.standard_normal((n, 2, 2))  # a mix of elastic and plastic points
    if complex_step:
        f2, state = perturbed(f2), state.repeat(4)
    s3, new3 = material.update(embed_plane_strain(f2), state)
    s, cols = material.update_plane(f2, state.to_columns())
    scale = np.abs(s3).max()
    for k, (i, j) in enumerate(VOIGT):
        np.testing.assert_allclose(s[k].real, s3[:, i, j].real, atol=1e-12 * scale)
        np.testing.assert_allclose(s[k].imag, s3[:, i, j].imag, atol=1e-12 * np.abs(s3.imag).max() + 1e-300)
    ref = new3.to_columns() if not complex_step else None
    if ref is not None:
        np.testing.assert_allclose(cols, ref, rtol=1e-13, atol=1e-15)
    if isinstance(material, J2Plasticity):
        plastic = (cols[:, 5].real - state.alpha.real) > 0
        assert 0 < plastic.sum() < len(plastic)  # both branches were exercised
