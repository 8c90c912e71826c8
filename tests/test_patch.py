"""Patch test: a linear (affine) displacement field is reproduced exactly.

Every boundary particle of an unstructured mesh is moved by u = A X; the
interior particles are free. For any formulation that passes the patch test
the discrete solution is u = A X everywhere, to round-off.
"""

import numpy as np
import pytest

import pfemkit

A_FINITE = [[0.12, 0.05], [-0.03, -0.08]]  # finite strain, no element inverts


def patch_scene(material, kind, A):
    affine = {"affine": A}
    return {
        "name": "patch",
        "material": material,
        "formulation": {"kind": kind},
        "domain": {"polygon": [[0, 0], [2.0, 0.0], [2.3, 1.4], [0.4, 1.1]], "spacing": 0.2},
        "boundary": [
            {"name": f"edge{i}", "select": {"segment": seg}, "displacement": [affine, affine]}
            for i, seg in enumerate(
                [[[0, 0], [2, 0]], [[2, 0], [2.3, 1.4]], [[2.3, 1.4], [0.4, 1.1]], [[0.4, 1.1], [0, 0]]]
            )
        ],
        "time": {"steps": 2},
    }


@pytest.mark.parametrize("kind", ["displacement", "mixed-up", "nodal-pressure"])
@pytest.mark.parametrize(
    "material",
    [
        {"model": "neo-hookean", "E": 1000.0, "nu": 0.3},
        {"model": "neo-hookean", "bulk_modulus": 4e5, "shear_modulus": 80.0},
        {"model": "j2", "E": 210e3, "nu": 0.3, "yield_stress": 450.0, "hardening_modulus": 129.0},
    ],
    ids=["neo-hookean", "near-incompressible", "j2-plastic"],
)
def test_affine_field_is_reproduced(kind, material):
    result = pfemkit.simulate(patch_scene(material, kind, A_FINITE))
    assert result.converged
    p = result.particles
    interior = np.ones(len(p), dtype=bool)
    for b in result.scene.boundaries:
        interior[b.nodes] = False
    assert interior.sum() > 20
    expected = p.X0 @ np.asarray(A_FINITE).T
    assert np.max(np.abs(p.displacement - expected)) < 1e-10
    if material["model"] == "j2":
        # the field is strong enough to yield, so the plastic update is covered too
        assert p.alpha.min() > 0.01
        assert np.ptp(p.alpha) < 1e-10
