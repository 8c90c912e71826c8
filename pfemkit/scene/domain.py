"""The ``[domain]``, ``[[boundary]]`` and ``[[probe]]`` tables: the particles and what acts on them."""

import os
import re

import numpy as np

from ..errors import PfemkitError, SceneError
from ..geometry import first_self_intersection
from ..io.inputs import MAX_MESH_BYTES, checked_input
from ..mesh import generate as meshing
from ..mesh.topology import polygon_area, triangle_areas
from .model import Amplitude, Boundary, Component, Domain, Probe, Selector
from .reader import check_number, check_vector

NAME = re.compile(r"[A-Za-z][A-Za-z0-9_-]{0,63}")
"""What a scene, boundary or probe name may be (matched whole: at most 64 characters, no newline)."""


def read_domain(reader, base_dir):
    sources = [k for k in ("polygon", "rectangle", "mesh") if reader.has(k)]
    if len(sources) != 1:
        reader.fail("give exactly one of polygon, rectangle or mesh")
    source = sources[0]
    divisions = reader.raw("divisions", default=None)
    spacing = reader.number("spacing", gt=0.0, default=None)
    layout = reader.string("layout", default="unstructured", choices=["unstructured", "grid"])
    if layout == "grid" and spacing is None:
        reader.fail_key("layout", "a grid layout needs a spacing")
    if source == "mesh":
        path = reader.string("mesh")
        full = path if os.path.isabs(path) else os.path.join(base_dir, path)
        try:
            checked_input(full, "mesh file", MAX_MESH_BYTES)
        except PfemkitError as exc:
            reader.fail_key("mesh", str(exc))
        try:
            points, tris = meshing.file_mesh(full)
        except Exception as exc:  # meshio raises many kinds (read_mesh turns its exit into one)
            reader.fail_key("mesh", f"cannot read {full}: {type(exc).__name__}: {exc}")
        _check_mesh(reader, points, tris)
        if divisions is not None:
            reader.fail_key("divisions", "does not apply to a mesh file")
    else:
        vertices = _domain_vertices(reader, source)
        if divisions is not None:
            if spacing is not None:
                reader.fail("give either spacing or divisions, not both")
            if len(vertices) != 4:
                reader.fail_key("divisions", "needs a rectangle or a 4-vertex polygon")
            if not (
                isinstance(divisions, list)
                and len(divisions) == 2
                and all(isinstance(d, int) and not isinstance(d, bool) and d >= 1 for d in divisions)
            ):
                reader.fail_key("divisions", f"must be two positive integers [nx, ny], got {divisions!r}")
            count = (divisions[0] + 1) * (divisions[1] + 1)
            if count > MAX_PARTICLES:
                reader.fail_key("divisions", f"{divisions} would make {count} particles; at most {MAX_PARTICLES}")
            points, tris = meshing.structured_mesh(vertices, *divisions)
        else:
            if spacing is None:
                reader.fail_key("spacing", "is required (target particle spacing)")
            extent = np.ptp(np.asarray(vertices), axis=0).max()
            if spacing > extent:
                reader.fail_key("spacing", f"{spacing:g} is larger than the domain ({extent:g})")
            if extent / spacing > 2000:
                reader.fail_key("spacing", f"{spacing:g} would make over 2000 particles per side")
            estimate = abs(polygon_area(vertices)) / spacing**2
            if estimate > MAX_PARTICLES:
                reader.fail_key(
                    "spacing", f"{spacing:g} would make about {estimate:.3g} particles; at most {MAX_PARTICLES}"
                )
            if layout == "grid":
                if source != "rectangle":
                    reader.fail_key("layout", "a grid layout needs a rectangle")
                (x0, y0), (x1, _), (_, y1) = vertices[0], vertices[1], vertices[2]
                nx, ny = (max(1, int(round(d / spacing))) for d in (x1 - x0, y1 - y0))
                points, tris = meshing.structured_mesh(vertices, nx, ny)
            else:
                points, tris = meshing.polygon_mesh(vertices, spacing)
    if len(tris) == 0:
        reader.fail("the domain produced no elements")
    if spacing is None:
        edges = points[tris] - points[np.roll(tris, -1, axis=1)]
        spacing = float(np.mean(np.linalg.norm(edges, axis=2)))
    reader.done()
    return Domain(points, tris, spacing, source)


MAX_PARTICLES = 1_000_000
"""The largest cloud a scene may ask for: a 24 GB machine solves it (about 3 x 10^6 unknowns)."""


def _check_mesh(reader, points, tris):
    """Refuse a mesh file whose coordinates are not finite, that is too large, or has flat triangles."""
    if len(points) > MAX_PARTICLES:
        reader.fail_key("mesh", f"has {len(points)} points; at most {MAX_PARTICLES}")
    if not np.all(np.isfinite(points)):
        reader.fail_key("mesh", "has a coordinate that is not a finite number")
    if len(tris):
        extent = float(np.ptp(points, axis=0).max())
        area = triangle_areas(points, tris)
        flat = np.flatnonzero(area <= 1e-12 * extent**2)
        if len(flat):
            reader.fail_key("mesh", f"has {len(flat)} degenerate (zero-area) triangles, the first is number {flat[0]}")


def _domain_vertices(reader, source):
    if source == "rectangle":
        rect = reader.table("rectangle")
        (x0, y0), (w, h) = rect.vector("origin", 2, default=[0.0, 0.0]), rect.vector("size", 2)
        if w <= 0 or h <= 0:
            rect.fail_key("size", f"must be positive, got {[w, h]}")
        rect.done()
        return [(x0, y0), (x0 + w, y0), (x0 + w, y0 + h), (x0, y0 + h)]
    vertices = reader.points("polygon", min_count=3)
    extent = np.ptp(np.asarray(vertices), axis=0).max()
    if extent == 0 or abs(polygon_area(vertices)) <= 1e-12 * extent**2:
        reader.fail_key("polygon", "is degenerate (zero area)")
    crossing = first_self_intersection(vertices)
    if crossing is not None:
        i, j = crossing
        reader.fail_key("polygon", f"is self-intersecting: edges {i} and {j} cross")
    return vertices


def read_amplitude(value, path, t_end):
    if not isinstance(value, list) or len(value) < 2:
        raise SceneError(path, "must be a list of at least two [t, a] pairs")
    pairs = [check_vector(p, f"{path}[{i}]", 2) for i, p in enumerate(value)]
    times = [p[0] for p in pairs]
    if any(b <= a for a, b in zip(times, times[1:])):
        raise SceneError(path, "times must be strictly increasing")
    if times[0] > 0 or times[-1] < t_end:
        raise SceneError(path, f"must cover t = 0 .. {t_end:g}")
    return Amplitude(tuple(times), tuple(p[1] for p in pairs))


def _selector(reader, domain):
    tol = reader.number("tolerance", gt=0.0, default=1e-6 * domain.size)
    kinds = [k for k in ("x", "y", "box", "circle", "segment") if reader.has(k)]
    if len(kinds) != 1:
        reader.fail("give exactly one selector: x, y, box, circle or segment")
    kind = kinds[0]
    if kind in ("x", "y"):
        params = (reader.number(kind),)
    elif kind == "box":
        params = tuple(reader.vector("box", 4))
        if params[2] < params[0] or params[3] < params[1]:
            reader.fail_key("box", "must be [x0, y0, x1, y1] with x1 >= x0 and y1 >= y0")
    elif kind == "circle":
        params = tuple(reader.vector("circle", 3))
        if params[2] < 0:
            reader.fail_key("circle", "radius must be >= 0")
    else:
        pts = reader.points("segment", min_count=2)
        if len(pts) != 2:
            reader.fail_key("segment", "must be two points [[x0, y0], [x1, y1]]")
        params = (tuple(pts[0]), tuple(pts[1]))
    reader.done()
    selector = Selector(kind, params, tol)
    nodes = np.flatnonzero(selector.mask(domain.points))
    if len(nodes) == 0:
        reader.fail(f"selector {kind} = {_short(params)} matches no particle")
    return selector, nodes


def _short(params):
    return str(list(params)).replace("(", "[").replace(")", "]")


def _components(reader, key):
    value = reader.raw(key)
    path = reader.key_path(key)
    if not isinstance(value, list) or len(value) != 2:
        raise SceneError(path, f"must be two components [ux, uy], got {value!r}")
    out = []
    for i, c in enumerate(value):
        cpath = f"{path}[{i}]"
        if c == "free":
            out.append(Component("free"))
        elif isinstance(c, dict):
            if set(c) != {"affine"}:
                raise SceneError(cpath, "a table component must be { affine = [[a11, a12], [a21, a22]] }")
            rows = c["affine"]
            if not isinstance(rows, list) or len(rows) != 2:
                raise SceneError(f"{cpath}.affine", "must be a 2x2 matrix [[a11, a12], [a21, a22]]")
            matrix = [check_vector(r, f"{cpath}.affine[{k}]", 2) for k, r in enumerate(rows)]
            out.append(Component("affine", row=tuple(matrix[i])))
        elif isinstance(c, str):
            raise SceneError(cpath, f"unknown component {c!r}; allowed: a number, 'free', or {{ affine = ... }}")
        else:
            out.append(Component("value", value=check_number(c, cpath)))
    return tuple(out)


def read_boundary(reader, domain, time):
    name = reader.string("name")
    if not NAME.fullmatch(name):
        reader.fail_key("name", f"must start with a letter and use up to 64 letters, digits, '-' or '_', got {name!r}")
    selector, nodes = _selector(reader.table("select"), domain)
    kinds = [k for k in ("displacement", "velocity", "traction", "pressure") if reader.has(k)]
    if len(kinds) != 1:
        reader.fail("give exactly one of displacement, velocity, traction or pressure")
    kind = kinds[0]
    fields = {}
    if kind in ("displacement", "velocity"):
        fields["components"] = _components(reader, kind)
        if kind == "velocity" and any(c.kind == "affine" for c in fields["components"]):
            reader.fail_key(kind, "affine components apply to displacement only")
    elif kind == "traction":
        fields["traction"] = tuple(reader.vector("traction", 2))
    else:
        fields["pressure"] = reader.number("pressure")
    if kind in ("traction", "pressure") and len(nodes) < 2:
        reader.fail_key("select", f"a {kind} needs at least two boundary particles, matched {len(nodes)}")
    amplitude = None
    if reader.has("amplitude"):
        amplitude = read_amplitude(reader.raw("amplitude"), reader.key_path("amplitude"), time.t_end)
    elif kind == "velocity":  # a prescribed speed is a speed: it does not ramp with time.amplitude
        amplitude = Amplitude((0.0, time.t_end), (1.0, 1.0))
    reader.done()
    return Boundary(name, selector, kind, amplitude=amplitude, nodes=nodes, **fields)


def read_probe(reader, domain):
    name = reader.string("name")
    if not NAME.fullmatch(name):
        reader.fail_key("name", f"must start with a letter and use up to 64 letters, digits, '-' or '_', got {name!r}")
    point = tuple(reader.vector("point", 2))
    dist = np.linalg.norm(domain.points - np.asarray(point), axis=1)
    particle = int(np.argmin(dist))
    if dist[particle] > domain.spacing:
        reader.fail_key("point", f"{list(point)} is farther than one spacing from every particle")
    reader.done()
    return Probe(name, point, particle)
