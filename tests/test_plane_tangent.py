"""The closed-form consistent tangent of the plane-strain J2 update against the complex-step tangent.

The complex step differentiates the same algorithm to round-off (Squire & Trapp 1998), so the two
must agree to about 1e-10 relative on every point, elastic or plastic, for linear and saturating
hardening, for the Johnson-Cook flow stress (with and without its rate term, cold and at a
temperature per point) and the thermally softened paper steel, and for the neo-Hookean solid.
"""

import numpy as np
import pytest

from pfemkit.fem import mixed_up
from pfemkit.fem.tangent import evaluate
from pfemkit.materials.j2 import J2Plasticity
from pfemkit.materials.johnson_cook import JohnsonCook, SoftenedJ2
from pfemkit.materials.neo_hookean import NeoHookean
from pfemkit.materials.plane_tangent import mixed_piola
from pfemkit.materials.state import MaterialState

MATERIALS = {
    "linear": J2Plasticity(bulk_modulus=175000.0, shear_modulus=80769.0, yield_stress=450.0, hardening_modulus=129.0),
    "perfect": J2Plasticity(bulk_modulus=175000.0, shear_modulus=80769.0, yield_stress=450.0),
    "saturating": J2Plasticity(
        bulk_modulus=164206.0,
        shear_modulus=80193.8,
        yield_stress=450.0,
        hardening_modulus=129.24,
        saturation_stress=715.0,
        saturation_exponent=16.93,
    ),  # fmt: skip
    "neo-hookean": NeoHookean(bulk_modulus=175000.0, shear_modulus=80769.0),
}
# AISI 1045, Jaspers & Dautzenberg's constants (as examples/cutting_jc_steel_thermal.toml)
AISI_1045 = JohnsonCook(bulk_modulus=175000.0, shear_modulus=80769.0, A=553.1, B=600.8, n=0.234, C=0.0134, m=1.0)
HOT = np.random.default_rng(7).uniform(293.15, 1500.0, size=400)  # one temperature per point of _points()
WARM = np.random.default_rng(8).uniform(293.15, 900.0, size=400)  # (hotter, nearly every point of it yields)
MATERIALS |= {
    "johnson-cook, quasi-static, cold": AISI_1045,
    # dt 1e-5 s: the steps' rates are 1e2 to 1e3 /s, above the reference rate at most plastic points
    "johnson-cook, rate, hot": AISI_1045.at_step(dt=1e-5, temperature=HOT),
    "johnson-cook, rate, one temperature": AISI_1045.at_step(dt=1e-5, temperature=900.0),
    "softened j2, warm": SoftenedJ2(
        bulk_modulus=175000.0,
        shear_modulus=80769.0,
        A=450.0,
        B=0.0,
        n=1.0,
        hardening_modulus=129.0,
    ).at_step(dt=1e-5, temperature=WARM),  # fmt: skip
}


def _points(n=400, seed=1):
    """Relative deformation gradients of a few per cent and prior states with plastic history."""
    rng = np.random.default_rng(seed)
    f2 = np.eye(2) + rng.normal(scale=0.01, size=(n, 2, 2))
    f2[: n // 4] = np.eye(2) + rng.normal(scale=1e-5, size=(n // 4, 2, 2))  # elastic steps
    prior = np.eye(2) + rng.normal(scale=0.001, size=(n, 2, 2))  # below yield: the small steps stay elastic
    state = MaterialState.virgin(n).to_columns()
    state[:, 0] = prior[:, 0, 0] ** 2 + prior[:, 0, 1] ** 2
    state[:, 1] = prior[:, 1, 0] ** 2 + prior[:, 1, 1] ** 2
    state[:, 3] = prior[:, 0, 0] * prior[:, 1, 0] + prior[:, 0, 1] * prior[:, 1, 1]
    state[:, 2] = 1.0 / (state[:, 0] * state[:, 1] - state[:, 3] ** 2)  # det bbar = 1
    state[:, 4] = 1.0 + rng.normal(scale=1e-3, size=n)
    state[:, 5] = rng.uniform(0.0, 0.8, size=n)
    pressure = rng.normal(scale=300.0, size=n)
    return f2, state, pressure


@pytest.mark.parametrize("name", MATERIALS)
def test_closed_form_tangent_equals_the_complex_step(name):
    material = MATERIALS[name]
    f2, state, p = _points()
    system = mixed_up.MixedUPSystem.__new__(mixed_up.MixedUPSystem)
    system.material = material  # only _piola_plane's material is used
    _, (A_cs, C_cs), _ = evaluate(system._piola_plane, f2, state, p, tangent=True)
    (P, g), (A, C), (sig, cols) = mixed_piola(material, f2, state, p)
    # the values are the real update's, to the last bit (a line search's trials use that one)
    (P_real, g_real), (sig_real, cols_real) = system._piola_plane(f2, state, p)
    np.testing.assert_array_equal(P, P_real)
    np.testing.assert_array_equal(g, g_real)
    np.testing.assert_array_equal(cols, cols_real)
    np.testing.assert_array_equal(np.array(sig), np.array(sig_real))
    scale_A, scale_C = np.abs(A_cs).max(), np.abs(C_cs).max()
    assert np.abs(A - A_cs).max() < 1e-10 * scale_A
    assert np.abs(C - C_cs).max() < 1e-10 * scale_C
    if name != "neo-hookean":
        yielded = cols[:, 5] > state[:, 5]
        assert 0.2 < yielded.mean() < 0.9  # both branches are exercised


def test_the_closed_form_changes_no_solve():
    """One plastic cutting step with either tangent: the same iterations and the same forces."""
    import pfemkit
    from pfemkit.loop.parts import Parts
    from pfemkit.loop.solve_step import solve_step

    scene = pfemkit.load_scene("examples/cutting_pfem_alpha1.toml")
    parts = Parts.of(scene)
    particles = parts.initial_particles()
    triangles = scene.domain.triangles
    closed = solve_step(parts, particles, triangles, 0.0, 0.01)
    mixed_up.CLOSED_FORM_TANGENT = False
    try:
        parts = Parts.of(scene)
        complex_step = solve_step(parts, particles, triangles, 0.0, 0.01)
    finally:
        mixed_up.CLOSED_FORM_TANGENT = True
    assert closed.iterations == complex_step.iterations
    np.testing.assert_allclose(closed.contact.tool_force, complex_step.contact.tool_force, rtol=1e-9)
