"""Property-based scene checks: any mutated scene either loads or fails with a SceneError naming its key."""

import copy
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pfemkit
from pfemkit.errors import SceneError

CUTTING = {
    "name": "fuzz",
    "material": {"model": "j2", "E": 210000.0, "nu": 0.3, "yield_stress": 450.0, "hardening_modulus": 129.0},
    "domain": {"rectangle": {"origin": [0.0, 0.0], "size": [1.0, 0.4]}, "spacing": 0.1, "layout": "grid"},
    "tool": {"rake_angle": 10.0, "clearance_angle": 7.0, "edge_radius": 0.02, "depth_of_cut": 0.2, "edge_x": 1.05},
    "strategies": {
        "boundary": {"kind": "alpha-2", "alpha": 1.2},
        "remesh": "delaunay",
        "refine": {"kind": "gauss-point", "mu": 1.03},
        "contact": {"kind": "node-to-surface", "method": "penalty", "penalty": 10.0},
    },
    "boundary": [{"name": "base", "select": {"y": 0.0}, "velocity": [1.0, 0.0]}],
    "time": {"steps": 3, "t_end": 0.03},
    "solver": {"max_iterations": 25, "max_cutbacks": 4},
    "output": {"every": 1},
}


def leaves(d, prefix=""):
    """Key paths (as the loader spells them) and their containers, for every scalar or array leaf."""
    items = d.items() if isinstance(d, dict) else enumerate(d)
    for k, v in items:
        path = f"{prefix}.{k}" if isinstance(d, dict) and prefix else (k if isinstance(d, dict) else f"{prefix}[{k}]")
        if isinstance(v, dict) or (isinstance(v, list) and v and isinstance(v[0], dict)):
            yield from leaves(v, path)
        else:
            yield path, d, k


PATHS = [p for p, _, _ in leaves(CUTTING)]
BAD_VALUES = st.one_of(
    st.just(math.nan),
    st.just(math.inf),
    st.just(-math.inf),
    st.floats(allow_nan=False, allow_infinity=False, min_value=-1e12, max_value=1e12),
    st.integers(min_value=-(10**6), max_value=10**6),
    st.text(max_size=6),
    st.booleans(),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=3),
    st.just({"surprise": 1}),
)


def mutated(path, value):
    scene = copy.deepcopy(CUTTING)
    for p, container, key in leaves(scene):
        if p == path:
            container[key] = value
            return scene
    raise AssertionError(path)


def names_key(error, path):
    """The error names the mutated key, one of its parents, or (for a whole-scene check) a related key."""
    return error.key is not None and (path.startswith(error.key) or error.key.startswith(path.split("[")[0]))


def wrong_kind(value):
    """Not a finite number nor a list of them: no key expecting a number or a point may accept it."""
    finite = lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)  # noqa: E731
    if isinstance(value, list):
        return not all(finite(v) for v in value)
    return not finite(value) and not isinstance(value, str)


def test_the_fuzz_base_scene_is_valid():
    pfemkit.load_scene(CUTTING)


@settings(max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(path=st.sampled_from(PATHS), value=BAD_VALUES)
def test_mutated_scene_loads_or_names_the_key(path, value):
    scene = mutated(path, value)
    try:
        pfemkit.load_scene(scene)
    except SceneError as exc:
        assert exc.key, f"{path}={value!r}: error without a key: {exc}"
        assert "\n" not in str(exc)
        if wrong_kind(value):
            # a value of the wrong kind is blamed on its own key (or the table holding it); a
            # plausible one may instead make a related check fail (a moved domain, a selector)
            assert names_key(exc, path), f"{path}={value!r}: {exc}"
    # anything else (TypeError, KeyError, ...) escapes and fails the test


@settings(max_examples=100, deadline=None, derandomize=True)
@given(path=st.sampled_from([p for p in PATHS if p != "name"]), value=st.sampled_from([math.nan, math.inf, -math.inf]))
def test_non_finite_number_anywhere_is_refused(path, value):
    with pytest.raises(SceneError) as info:
        pfemkit.load_scene(mutated(path, value))
    assert names_key(info.value, path), str(info.value)


@settings(max_examples=50, deadline=None, derandomize=True)
@given(path=st.sampled_from(PATHS))
def test_a_missing_key_loads_with_its_default_or_is_named(path):
    scene = copy.deepcopy(CUTTING)
    for p, container, key in leaves(scene):
        if p == path:
            if isinstance(container, dict):
                del container[key]
            break
    try:
        pfemkit.load_scene(scene)
    except SceneError as exc:
        assert exc.key, str(exc)


def test_tool_deeper_than_the_depth_of_cut_is_refused():
    scene = copy.deepcopy(CUTTING)
    scene["tool"]["edge_x"] = 0.8  # the edge starts 0.2 mm inside the workpiece
    with pytest.raises(SceneError) as info:
        pfemkit.load_scene(scene)
    assert info.value.key.startswith("tool") and "inside" in str(info.value)


def test_self_intersecting_tool_polygon_is_refused():
    scene = copy.deepcopy(CUTTING)
    scene["tool"] = {"polygon": [[1.1, 0.2], [1.5, 0.6], [1.5, 0.2], [1.1, 0.6]]}
    with pytest.raises(SceneError) as info:
        pfemkit.load_scene(scene)
    assert info.value.key == "tool.polygon" and "self-intersecting" in str(info.value)


def test_unknown_strategy_lists_the_registered_names():
    scene = copy.deepcopy(CUTTING)
    scene["strategies"]["boundary"] = {"kind": "alpha-7"}
    with pytest.raises(SceneError) as info:
        pfemkit.load_scene(scene)
    assert info.value.key == "strategies.boundary.kind" or info.value.key == "strategies.boundary"
    for name in ("alpha-1", "alpha-2"):
        assert name in str(info.value)
