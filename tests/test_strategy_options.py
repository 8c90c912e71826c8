"""Every built-in strategy's options: the documented defaults, and each bound refused in one message naming it.

The defaults are those of docs/scene-format.md and docs/pfem.md; a refused
value must raise ``ValueError`` starting with the option's name, which is how
the loader points the error at the option's scene key.
"""

import math

import pytest

from pfemkit.strategies.alpha_shape_1 import AlphaShape1
from pfemkit.strategies.alpha_shape_2 import AlphaShape2
from pfemkit.strategies.gauss_point import GaussPointInsertion
from pfemkit.strategies.node_to_surface import NodeToSurface

DEFAULTS = [
    (AlphaShape1, {"alpha": 1.3, "fill_cavities": 0.0}),
    (AlphaShape2, {"alpha": 1.3, "fill_cavities": 0.0}),
    (
        GaussPointInsertion,
        {"mu": 1.03, "min_distance": 0.4, "max_particles": None, "at_tool": False, "tool_min_distance": 0.25},
    ),
    (
        NodeToSurface,
        {
            "method": "penalty",
            "penalty": 10.0,
            "friction": 0.0,
            "penetration_tolerance": 0.01,
            "max_augmentations": 10,
            "slip_regularization": 1e-3,
            "max_penetration": 0.25,
        },
    ),
]


@pytest.mark.parametrize("cls, defaults", DEFAULTS, ids=lambda v: getattr(v, "__name__", ""))
def test_documented_defaults(cls, defaults):
    built = cls()
    for name, value in defaults.items():
        assert getattr(built, name) == value, name


# (class, option, a value at the edge that is accepted, values that are refused)
BOUNDS = [
    (AlphaShape1, "alpha", 1e-9, [0.0, -1.0, math.inf, math.nan, "1", True]),
    (AlphaShape1, "fill_cavities", 0.0, [-1e-9, math.inf, None]),
    (AlphaShape2, "alpha", 1e-9, [0.0, -1.0, math.nan, "a"]),
    (AlphaShape2, "fill_cavities", 0.0, [-1e-9, math.inf]),
    (GaussPointInsertion, "mu", 1.0 + 1e-12, [1.0, 0.5, math.inf, "1.03"]),
    (GaussPointInsertion, "min_distance", 0.0, [-1e-9, 2.0, math.nan]),
    (GaussPointInsertion, "min_distance", 1.999, []),
    (GaussPointInsertion, "tool_min_distance", 0.0, [-0.1, 2.0]),
    (GaussPointInsertion, "max_particles", 1, [0, -5, 2.5, True]),
    (GaussPointInsertion, "at_tool", True, [1, "yes", None]),
    (NodeToSurface, "method", "augmented-lagrangian", ["lagrange", 1, None]),
    (NodeToSurface, "penalty", 1e-9, [0.0, -1.0, math.inf]),
    (NodeToSurface, "friction", 0.0, [-1e-9, math.nan]),
    (NodeToSurface, "penetration_tolerance", 1e-12, [0.0, -1.0]),
    (NodeToSurface, "max_augmentations", 0, [-1, 1.5]),
    (NodeToSurface, "slip_regularization", 1e-12, [0.0, math.inf]),
    (NodeToSurface, "max_penetration", 1e-12, [0.0, -0.25]),
]


@pytest.mark.parametrize("cls, option, edge, refused", BOUNDS, ids=lambda v: getattr(v, "__name__", str(v)))
def test_option_bounds(cls, option, edge, refused):
    assert getattr(cls(**{option: edge}), option) == edge
    for value in refused:
        with pytest.raises(ValueError) as info:
            cls(**{option: value})
        assert str(info.value).startswith(f"{option} "), info.value
