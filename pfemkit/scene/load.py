"""Build a validated :class:`~pfemkit.scene.model.Scene` from TOML or a dict.

Validation is complete before anything runs: unknown keys, wrong types,
out-of-range or non-finite values, a degenerate or self-intersecting
polygon, and selectors that match no particle all raise
:class:`~pfemkit.errors.SceneError` with the key path.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import replace

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

from .. import plugins
from ..errors import SceneError
from ..fem import DEFAULT_FORMULATION
from ..io.inputs import MAX_SCENE_BYTES, read_text
from .domain import NAME, read_amplitude, read_boundary, read_domain, read_probe
from .extends import resolve as resolve_extends
from .model import Amplitude, OutputSpec, Scene, SolverOptions, StepControl, TimeSpec
from .overrides import apply_overrides, set_keys
from .pfem import read_strategies, read_tool
from .reader import TableReader
from .thermal import read_thermal

MAX_STEPS = 1_000_000
"""The most steps a scene may ask for (a million steps of the smallest scene take days)."""

MAX_DEPTH = 16
"""How deeply tables and arrays of a scene may nest (a scene needs four levels)."""


def read_scene_file(path: str | os.PathLike) -> dict:
    """Parse a TOML scene file into a dict (a regular UTF-8 file of at most 1 MiB, nested at most 16 deep)."""
    text = read_text(path, "scene file", MAX_SCENE_BYTES)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError("", f"{path}: invalid TOML: {exc}") from None
    except RecursionError:
        raise SceneError("", f"{path}: nested too deeply") from None
    if _depth(data) > MAX_DEPTH:
        raise SceneError("", f"{path}: tables or arrays nested more than {MAX_DEPTH} deep")
    return data


def _depth(value, level=0):
    """How deeply ``value`` nests, counted without recursion (it may be a hostile file's)."""
    deepest, stack = level, [(value, level)]
    while stack:
        item, depth = stack.pop()
        deepest = max(deepest, depth)
        if deepest > MAX_DEPTH:
            break
        children = item.values() if isinstance(item, dict) else item if isinstance(item, list) else ()
        stack.extend((child, depth + 1) for child in children)
    return deepest


def load_scene(scene: str | os.PathLike | dict | Scene, overrides: Sequence[str] = ()) -> Scene:
    """Validate ``scene`` (a path to a TOML file, a dict, or a Scene) and return a Scene.

    ``overrides`` are ``"key.path=value"`` strings, as given to ``--set`` (one string is one override).
    """
    if isinstance(overrides, str):
        overrides = [overrides]
    if isinstance(scene, Scene):
        if overrides:
            return _build(apply_overrides(scene.source, overrides), scene.base_dir)
        return scene
    base_dir = "."
    if isinstance(scene, (str, os.PathLike)):
        base_dir = os.path.dirname(os.fspath(scene)) or "."
        data = resolve_extends(read_scene_file(scene), scene, read_scene_file)
    elif isinstance(scene, dict):
        if "extends" in scene:
            raise SceneError("extends", "works in scene files only (it is a path relative to the file)")
        data = scene
    else:
        raise SceneError("", f"a scene is a path or a dict, got {type(scene).__name__}")
    data = apply_overrides(data, overrides)
    return _build(data, base_dir)


def _build(data, base_dir):
    root = TableReader(data)
    name = root.string("name")
    if not NAME.fullmatch(name):
        root.fail_key("name", f"must start with a letter and use up to 64 letters, digits, '-' or '_', got {name!r}")
    if not root.has("material"):
        root.fail_key("material", "is required: add a [material] table with a model")
    material = _part(root, "material", "model", None)
    formulation = _part(root, "formulation", "kind", DEFAULT_FORMULATION)
    domain = read_domain(root.table("domain"), base_dir)
    time = _time(root.table("time", default={}))
    boundaries = tuple(read_boundary(r, domain, time) for r in root.tables("boundary"))
    names = [b.name for b in boundaries]
    for i, n in enumerate(names):
        if n in names[:i]:
            root.fail_key(f"boundary[{i}].name", f"duplicate boundary name {n!r}")
    probes = tuple(read_probe(r, domain) for r in root.tables("probe"))
    output = _output(root.table("output", default={}))
    solver = _solver(root.table("solver", default={}))
    tool = read_tool(root.table("tool"), domain) if root.has("tool") else None
    strategies = read_strategies(root.table("strategies", default={}), tool)
    thermal = read_thermal(root.table("thermal"), boundaries) if root.has("thermal") else None
    if solver.line_search == "auto":
        # contact needs a line search (an active-set change can throw the full step far off), and the
        # potential's slope lets Newton through the plastic active set's changes where the residual
        # norm holds it to short steps; nearly incompressible bulk must not be held to a decreasing residual
        solver = replace(solver, line_search="energy" if "contact" in strategies else "admissible")
    root.done()
    return Scene(
        name, material, formulation, domain, boundaries, probes, time, output, solver, data,
        strategies=strategies, tool=tool, thermal=thermal, base_dir=base_dir,
    )  # fmt: skip


def derive(scene: Scene, changes: dict) -> Scene:
    """A new scene: ``scene`` with ``changes`` applied and validated again (``scene`` is not modified).

    ``changes`` maps key paths, as ``--set`` takes them (``"strategies.boundary.kind"``,
    ``"boundary[0].velocity"``, ``"material.yield_stress"``), to Python values::

        alpha2 = pfemkit.derive(scene, {"name": "alpha2", "strategies.boundary": {"kind": "alpha-2"}})
    """
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    if not isinstance(changes, dict):
        raise SceneError("", f"changes are a dict of key paths to values, got {type(changes).__name__}")
    return _build(set_keys(scene.source, changes), scene.base_dir)


def _part(root, key, name_key, default):
    """The :class:`~pfemkit.plugins.PartSpec` of the table ``key`` (``[material]``, ``[formulation]``), validated."""
    table = root.raw(key, default={})
    if not isinstance(table, dict):
        root.fail_key(key, f"must be a table with {name_key}, got {table!r}")
    if name_key not in table and default is not None:
        table = {name_key: default, **table}
    part = plugins.spec(key, table, key, name_key=name_key)
    plugins.build(part)  # the constructor validates the options: refuse the scene now
    return part


def _time(reader):
    steps = reader.integer("steps", ge=1, le=MAX_STEPS, default=10)
    t_end = reader.number("t_end", gt=0.0, default=1.0)
    if reader.has("amplitude"):
        amplitude = read_amplitude(reader.raw("amplitude"), reader.key_path("amplitude"), t_end)
    else:
        amplitude = Amplitude((0.0, t_end), (0.0, 1.0))
    control = StepControl(reader.string("control", choices=[c.value for c in StepControl], default="fixed"))
    max_dt = easy = None
    if control is StepControl.ADAPTIVE:
        nominal = t_end / steps
        # the default lets a step grow to four times the scene's, as far as docs/formulation.md measures
        max_dt = reader.number("max_dt", ge=nominal, le=t_end, default=min(4.0 * nominal, t_end))
        easy = reader.integer("easy_iterations", ge=1, le=100, default=TimeSpec.easy_iterations)
    else:
        for key in ("max_dt", "easy_iterations"):
            if reader.has(key):
                reader.fail_key(key, 'needs time.control = "adaptive" (it is "fixed")')
    reader.done()
    return TimeSpec(steps, t_end, amplitude, control, max_dt, TimeSpec.easy_iterations if easy is None else easy)


def _output(reader):
    every = reader.integer("every", ge=1, default=1)
    vtk = reader.boolean("vtk", default=True)
    reader.done()
    return OutputSpec(every, vtk)


LINE_SEARCHES = ("auto", "admissible", "residual", "energy", "none")


def _line_search(reader, default):
    value = reader.raw("line_search", default=default)
    if value is True:
        return default
    if value is False:
        return "none"
    if value not in LINE_SEARCHES:
        reader.fail_key("line_search", f"must be one of {', '.join(LINE_SEARCHES)} (or true/false), got {value!r}")
    return value


def _linear_solver(reader, default):
    from ..fem.linear import KINDS, pardiso_available

    kind = reader.string("linear", default=default, choices=list(KINDS))
    if kind == "pardiso" and not pardiso_available():
        reader.fail_key("linear", 'needs pypardiso, which is not installed: pip install "pfemkit[fast]"')
    return kind


def _solver(reader):
    if "max_penetration" in reader.data:  # not has(): it is no longer a key of this table
        reader.fail_key(
            "max_penetration",
            'is an option of the contact model: strategies.contact = { kind = "node-to-surface", max_penetration = ... }',
        )
    d = SolverOptions()
    opts = SolverOptions(
        max_iterations=reader.integer("max_iterations", ge=1, le=1000, default=d.max_iterations),
        residual_tolerance=reader.number("residual_tolerance", gt=0.0, lt=1.0, default=d.residual_tolerance),
        increment_tolerance=reader.number("increment_tolerance", gt=0.0, lt=1.0, default=d.increment_tolerance),
        line_search=_line_search(reader, d.line_search),
        max_cutbacks=reader.integer("max_cutbacks", ge=0, le=30, default=d.max_cutbacks),
        linear=_linear_solver(reader, d.linear),
    )
    reader.done()
    return opts
