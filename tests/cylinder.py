"""Internally pressurised thick cylinder, plane strain, perfectly plastic (shared set-up).

de Souza Neto, Peric & Owen, *Computational Methods for Plasticity* (2008),
sec. 7.5.1: a = 100, b = 200 mm, E = 210 GPa, nu = 0.3, sigma_y = 0.24 GPa,
no hardening. Hill's solution with plastic front radius c:

    p   = sigma_y/sqrt(3) (1 - c^2/b^2 + 2 ln(c/a))
    u_b = 2 sigma_y c^2 (1 - nu^2) / (sqrt(3) E b)

and the limit pressure p_lim = 2 sigma_y/sqrt(3) ln(b/a) (c = b).
"""

import math

import numpy as np
from scipy.optimize import brentq

A, B, E, NU, SY = 100.0, 200.0, 210e3, 0.3, 240.0
P_LIM = 2.0 * SY / math.sqrt(3.0) * math.log(B / A)
P_ELASTIC = SY / math.sqrt(3.0) * (1.0 - A**2 / B**2)


def hill_outer_displacement(p):
    """Outer radial displacement for internal pressure ``p`` (Hill / de Souza Neto)."""
    if p <= P_ELASTIC:
        return 2.0 * p * A**2 * B * (1 - NU**2) / (E * (B**2 - A**2))
    c = brentq(lambda c: SY / math.sqrt(3) * (1 - c**2 / B**2 + 2 * math.log(c / A)) - p, A, B)
    return 2.0 * SY * c**2 * (1 - NU**2) / (math.sqrt(3.0) * E * B)


def quarter_annulus(spacing):
    n_out = max(4, int(math.ceil(math.pi / 2 * B / spacing)))
    n_in = max(4, int(math.ceil(math.pi / 2 * A / spacing)))
    outer = [(B * math.cos(t), B * math.sin(t)) for t in np.linspace(0, math.pi / 2, n_out + 1)]
    inner = [(A * math.cos(t), A * math.sin(t)) for t in np.linspace(math.pi / 2, 0, n_in + 1)]
    return [list(p) for p in outer + inner]


def cylinder_scene(p_max, steps, spacing=10.0, kind="mixed-up", amplitude=None):
    time = {"steps": steps}
    if amplitude:
        time["amplitude"] = amplitude
    return {
        "name": "thick-cylinder",
        "material": {"model": "j2", "E": E, "nu": NU, "yield_stress": SY, "hardening_modulus": 0.0},
        "formulation": {"kind": kind},
        "domain": {"polygon": quarter_annulus(spacing), "spacing": spacing},
        "boundary": [
            {"name": "symx", "select": {"x": 0.0}, "displacement": [0.0, "free"]},
            {"name": "symy", "select": {"y": 0.0}, "displacement": ["free", 0.0]},
            {"name": "inner", "select": {"circle": [0.0, 0.0, A]}, "pressure": p_max},
        ],
        "probe": [{"name": "outer", "point": [B, 0.0]}],
        "time": time,
    }
