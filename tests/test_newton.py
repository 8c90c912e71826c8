"""Newton converges quadratically in a plastic step with the consistent tangent."""

import numpy as np
import pytest
from conftest import block_scene

import pfemkit
from pfemkit.loop.parts import Parts
from pfemkit.loop.solve_step import solve_step


@pytest.mark.parametrize("kind", ["mixed-up", "nodal-pressure", "displacement"])
def test_quadratic_convergence_in_plastic_step(steel, kind):
    scene = block_scene(steel, kind=kind, spacing=0.1, steps=1, top=-0.005)
    scene["boundary"][1]["displacement"] = [0.0, 0.0]  # rough bottom: inhomogeneous plastic flow
    parts = Parts.of(pfemkit.load_scene(scene))
    outcome = solve_step(parts, parts.initial_particles(), parts.scene.domain.triangles, 0.0, 1.0)
    alpha = outcome.particles.alpha
    assert alpha.max() > 0.01 and np.ptp(alpha) > 0.005  # plastic, and not uniformly so
    r = np.array(outcome.residuals) / outcome.residuals[0]
    useful = r[r > 1e-12]  # near 1e-13 the residual is round-off
    assert len(useful) >= 3, f"relative residuals {r}"
    # e_{k+1} ~ C e_k^2 means log e_{k+1} / log e_k -> 2
    assert np.log(useful[-1]) / np.log(useful[-2]) > 1.7, f"relative residuals {r}"
    assert useful[-1] / useful[-2] ** 2 < 100.0, f"relative residuals {r}"
