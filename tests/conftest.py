"""Shared scene builders for the tests. Units: mm, N, MPa."""

import numpy as np
import pytest
from scipy.optimize import brentq

STEEL = {"model": "j2", "E": 210e3, "nu": 0.3, "yield_stress": 450.0, "hardening_modulus": 129.0}


# Newton's tolerances for the tests that compare against an independent computation to 1e-8 or so:
# the defaults (1e-5 of the reference force, docs/formulation.md) are an engineering accuracy, and
# the algebraic error must lie far below what such a test asserts
TIGHT_SOLVER = {"residual_tolerance": 1e-9, "increment_tolerance": 1e-10}
TIGHT_SOLVER_OVERRIDES = [f"solver.{key}={value}" for key, value in TIGHT_SOLVER.items()]


def block_scene(material, *, kind="mixed-up", size=(1.0, 1.0), spacing=0.25, steps=10, top=-0.1, **extra):
    """Unit block on frictionless supports (left ux=0, bottom uy=0), top pulled/pushed to ``top``.

    Newton runs to :data:`TIGHT_SOLVER` unless ``extra`` names a ``solver`` table.
    """
    w, h = size
    scene = {
        "name": "block",
        "material": dict(material),
        "formulation": {"kind": kind},
        "domain": {"rectangle": {"origin": [0.0, 0.0], "size": [w, h]}, "spacing": spacing},
        "boundary": [
            {"name": "left", "select": {"x": 0.0}, "displacement": [0.0, "free"]},
            {"name": "bottom", "select": {"y": 0.0}, "displacement": ["free", 0.0]},
            {"name": "top", "select": {"y": h}, "displacement": ["free", top]},
        ],
        "probe": [{"name": "corner", "point": [w, h]}],
        "time": {"steps": steps},
        "solver": dict(TIGHT_SOLVER),
    }
    scene.update(extra)
    return scene


@pytest.fixture
def steel():
    """The seed paper's steel (mm-N-MPa)."""
    return dict(STEEL)


def rng(seed=0):
    """Deterministic generator."""
    return np.random.default_rng(seed)


def central_differences(forces, x, eps):
    """``d forces / d x`` by central differences: ``forces(x (n, 2)) -> (2n,)``, returned ``(2n, 2n)``."""
    m = x.size
    out = np.zeros((m, m))
    for k in range(m):
        dx = np.zeros(m)
        dx[k] = eps
        out[:, k] = (forces(x + dx.reshape(x.shape)) - forces(x - dx.reshape(x.shape))) / (2 * eps)
    return out


def unimodular(d):
    """Principal values ``d_i + I`` of ``bbar_e`` with the spherical part ``I`` that makes their product 1.

    The model's ``bbar_e`` is unimodular (plastic flow is isochoric). The product rises
    from 0 to infinity as ``I`` goes from ``-min(d)`` up, so the root is bracketed there.
    """
    low = -min(d)
    spherical = brentq(lambda x: (d[0] + x) * (d[1] + x) * (d[2] + x) - 1.0, low, low + 10.0, xtol=1e-16, rtol=1e-15)
    return [di + spherical for di in d]
