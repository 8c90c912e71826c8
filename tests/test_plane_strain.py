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


@pytest.mark.parametrize(
    "material",
    [
        J2Plasticity(175000.0, 80769.0, 450.0, 129.0),
        pytest.param("johnson-cook", id="johnson-cook"),
    ],
    ids=["j2", "johnson-cook"],
)
@pytest.mark.parametrize("increment", [0.002, 0.05])
def test_plastic_flow_keeps_bbar_e_unimodular(material, increment):
    """Simple shear to an equivalent plastic strain of about 1.15: det(bbar_e) stays 1 to round-off.

    With the spherical part of Simo's update kept at the trial's tr/3 it drifts by 1.9e-2
    (increments of 0.002) and 0.12 (0.05); the plane kernel and the 3x3 update must agree.
    """
    if material == "johnson-cook":
        from pfemkit.materials.johnson_cook import JohnsonCook

        material = JohnsonCook(bulk_modulus=175000.0, shear_modulus=80769.0, A=553.1, B=600.8, n=0.234, C=0.0134)
        material = material.at_step(dt=1e-5, temperature=600.0)
    columns, state = MaterialState.virgin(1).to_columns(), MaterialState.virgin(1)
    shear2, shear3 = (
        np.array([[[1.0, increment], [0.0, 1.0]]]),
        embed_plane_strain(np.array([[[1.0, increment], [0.0, 1.0]]])),
    )
    for _ in range(int(round(2.0 / increment))):
        _, columns = material.update_plane(shear2, columns)
        _, state = material.update(shear3, state)
    assert columns[0, 5] > 1.0  # a large plastic flow
    det = columns[0, 2] * (columns[0, 0] * columns[0, 1] - columns[0, 3] ** 2)
    assert abs(det - 1.0) < 1e-13
    assert abs(np.linalg.det(state.bbar_e[0]) - 1.0) < 1e-13
    np.testing.assert_allclose(MaterialState.from_columns(columns).bbar_e, state.bbar_e, rtol=0, atol=1e-12)
