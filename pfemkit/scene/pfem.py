"""The PFEM parts of a scene: the ``[strategies]`` and ``[tool]`` tables."""

import numpy as np

from .. import plugins
from ..geometry import first_self_intersection
from ..mesh.topology import polygon_area
from ..tool import RigidTool
from .model import STRATEGY_KEYS

DEFAULT_REMESHER = "delaunay"
DEFAULT_CONTACT = "node-to-surface"


def read_strategies(reader, tool):
    """``{key: PartSpec}`` of the ``[strategies]`` table, defaults filled in, each validated by building it.

    A strategy with a ``check_tool(tool)`` method is also checked against the scene's ``tool``
    (``None`` without one, :func:`pfemkit.plugins.check_tool`).
    """
    has_tool = tool is not None
    given = {key: reader.raw(key) for key in STRATEGY_KEYS if reader.has(key)}
    reader.done()
    if "contact" in given and not has_tool:
        reader.fail_key("contact", "a contact model needs a [tool] table")
    if "boundary" not in given:
        for key in ("remesh", "refine"):
            if key in given:
                reader.fail_key(key, "needs a boundary detector: add strategies.boundary (e.g. 'alpha-2')")
    else:
        given.setdefault("remesh", DEFAULT_REMESHER)
    if has_tool:
        given.setdefault("contact", DEFAULT_CONTACT)
    specs = {}
    for key in STRATEGY_KEYS:
        if key in given:
            specs[key] = plugins.spec(key, given[key], reader.key_path(key))
            built = plugins.build(specs[key])  # the constructor validates the options: refuse the scene now
            plugins.check_tool(specs[key], built, tool)
    return specs


def read_tool(reader, domain):
    """The rigid tool of the ``[tool]`` table, checked against the initial particles."""
    if reader.has("polygon"):
        vertices = reader.points("polygon", min_count=3)
        for key in ("rake_angle", "clearance_angle", "edge_radius", "depth_of_cut", "edge_x", "height"):
            if reader.has(key):
                reader.fail_key(key, "does not apply to a polygon tool")
        if first_self_intersection(vertices) is not None:
            reader.fail_key("polygon", "is self-intersecting")
        if abs(polygon_area(vertices)) <= 1e-12 * np.ptp(np.asarray(vertices), axis=0).max() ** 2:
            reader.fail_key("polygon", "is degenerate (zero area)")
        v = np.asarray(vertices, dtype=float)
        if polygon_area(vertices) < 0:
            v = v[::-1]
        bad_elements = reader.string("bad_elements", default="drop", choices=RigidTool.BAD_ELEMENTS)
        try:
            tool = RigidTool(
                v, rake_angle=None, clearance_angle=None, edge_radius=0.0, depth_of_cut=None, bad_elements=bad_elements
            )
        except ValueError as exc:
            reader.fail_key("polygon", str(exc))
    else:
        top = float(domain.points[:, 1].max())
        depth = reader.number("depth_of_cut", gt=0.0)
        height_span = float(np.ptp(domain.points[:, 1]))
        if depth >= height_span:
            reader.fail_key("depth_of_cut", f"{depth:g} is not less than the workpiece height {height_span:g}")
        rake = reader.number("rake_angle", gt=-60.0, lt=80.0)
        clearance = reader.number("clearance_angle", ge=0.0, lt=60.0)
        radius = reader.number("edge_radius", ge=0.0, default=0.0)
        height = reader.number("height", gt=0.0, default=6.0 * depth)
        flank = reader.number("flank_length", gt=0.0, default=3.0 * depth)
        segments = reader.integer("arc_segments", ge=1, le=200, default=8)
        edge_contact = reader.string("edge_contact", default="chords", choices=RigidTool.EDGE_CONTACTS)
        bad_elements = reader.string("bad_elements", default="drop", choices=RigidTool.BAD_ELEMENTS)
        edge_x = reader.number("edge_x")
        if radius >= min(height, flank):
            reader.fail_key("edge_radius", f"{radius:g} must be smaller than the rake height and the flank length")
        try:
            tool = RigidTool.from_geometry(
                rake_angle=rake,
                clearance_angle=clearance,
                edge_radius=radius,
                depth_of_cut=depth,
                edge_x=edge_x,
                top=top,
                height=height,
                flank_length=flank,
                arc_segments=segments,
                edge_contact=edge_contact,
                bad_elements=bad_elements,
            )
        except ValueError as exc:
            if str(exc).startswith("edge_radius"):
                reader.fail_key("edge_radius", str(exc))
            reader.fail(str(exc))
    reader.done()
    inside = np.flatnonzero(tool.contains(domain.points))
    if len(inside):
        p = domain.points[inside[0]]
        reader.fail(
            f"the tool starts inside the workpiece: {len(inside)} particles are inside it "
            f"(the first at [{p[0]:g}, {p[1]:g}]); move it clear of the material"
        )
    return tool
