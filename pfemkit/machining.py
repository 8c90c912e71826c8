"""What a machining engineer reads off a cut: chip thickness and ratio, shear angle, contact, steadiness.

Measured on the mesh of a step (current positions ``points``, triangles),
the rigid tool and the contact forces on the particles. ``t0`` is the
uncut chip thickness (the depth of cut) and ``top`` the workpiece's initial
top surface; ``g`` is the rake angle.

* **Chip thickness** ``t_c``: the width, normal to the rake face, of the
  mesh's nodes whose height is between ``top + band[0] t0`` and
  ``top + band[1] t0`` (a cross-section of the chip above the uncut
  surface) and that lie on the chip's side of the rake face within
  ``reach t0`` of it. It is the distance between the outermost node
  rows, so a chip lifted off the rake face keeps its thickness.
* **Chip thickness ratio** ``r = t0 / t_c`` and the **shear angle** of
  the thin-shear-plane model (Merchant): ``tan(phi) = r cos(g) / (1 - r sin(g))``.
* **Depth of cut taken** ``t_m``: ``top`` minus the mean height of the
  machined surface behind the edge, from ``0.5 t0`` to ``2 t0`` past the
  tool's lowest point: the mesh's upward-facing boundary edges there, below
  ``t0 / 2`` above that point (where only the workpiece under the clearance
  face can be), integrated over the window as the piecewise-linear surface
  they are. A mean and not the highest node, because a particle standing
  proud of an otherwise flat surface (docs/convergence.md) moves the highest
  node by its whole height and the mean by its area over the window's width.
  A cut whose particles separate at the edge leaves the surface at the
  particle row that passes under the edge, so ``t_m`` differs from ``t0`` by
  up to a spacing; docs/convergence.md measures what that does to the force.
* **Contact length**: along the rake face from where it meets the edge's
  arc, to the farthest particle carrying a contact force (the arc itself is
  not counted).
* **Rake-face friction ratio**: ``sum |f_t| / sum |f_n|`` over the particles
  whose closest tool point is on the rake face, with ``f_t``, ``f_n`` the
  components of their contact forces along and normal to it. Frictionless
  contact must give 0; Coulomb friction ``mu`` at most ``mu``.
* :func:`steadiness`: whether a history has reached a steady value: the
  means over the last two windows of equal length of cut differ by less
  than a tolerance (1 % by default); :func:`steady_cut` applies it to the
  cutting force over the last half of the cut after first contact, split
  into two quarters (what ``summary.json`` and ``compare`` report).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

NAN = float("nan")


@dataclass(frozen=True)
class ChipMeasures:
    """The per-step measures of a cut (``nan`` where there is nothing to measure yet)."""

    thickness: float  # mm
    ratio: float  # uncut over chip thickness
    shear_angle: float  # degrees
    contact_length: float  # mm
    rake_friction_ratio: float
    cut_depth: float = NAN  # mm, the depth of cut the machined surface shows


def chip_thickness(points, triangles, tool, *, top, t0, band=(1.0, 2.0), reach=4.0):
    """``t_c`` of the chip cross-section ``top + band t0`` above the uncut surface (``nan`` without one)."""
    _, base, up = tool.rake_face
    normal = np.array([-up[1], up[0]])  # out of the rake face, toward the chip (the material comes from -x)
    nodes = np.unique(np.asarray(triangles, dtype=np.int64))
    if len(nodes) == 0:
        return NAN
    p = np.asarray(points)[nodes]
    height = p[:, 1]
    off = (p - base) @ normal
    chosen = (height >= top + band[0] * t0) & (height <= top + band[1] * t0) & (off > -1e-9) & (off <= reach * t0)
    if np.count_nonzero(chosen) < 2:
        return NAN
    return float(off[chosen].max() - off[chosen].min())


def cut_depth(points, triangles, tool, *, top, t0):
    """``top`` minus the machined surface's mean height behind the edge (``nan`` before the cut has passed it)."""
    from .mesh.topology import boundary_edges, orient_ccw

    triangles = np.asarray(triangles, dtype=np.int64)
    if len(triangles) == 0:
        return NAN
    p = np.asarray(points, dtype=float)
    edges = boundary_edges(orient_ccw(p, triangles))
    a, b = p[edges[:, 0]], p[edges[:, 1]]
    tip = tool.lowest_point
    lo, hi = tip[0] + 0.5 * t0, tip[0] + 2.0 * t0
    upward = b[:, 0] < a[:, 0]  # outward normal (dy, -dx) points up: the material's top, traversed right to left
    a, b = b[upward], a[upward]  # now left to right
    x0, x1 = np.maximum(a[:, 0], lo), np.minimum(b[:, 0], hi)
    inside = x1 > x0
    a, b, x0, x1 = a[inside], b[inside], x0[inside], x1[inside]
    slope = (b[:, 1] - a[:, 1]) / (b[:, 0] - a[:, 0])
    y0, y1 = a[:, 1] + slope * (x0 - a[:, 0]), a[:, 1] + slope * (x1 - a[:, 0])
    below = 0.5 * (y0 + y1) < tip[1] + 0.5 * t0  # not the chip's underside, nor anything above the clearance face
    width = (x1 - x0)[below]
    if width.sum() <= 0.0:
        return NAN
    return float(top - (0.5 * (y0 + y1))[below] @ width / width.sum())


def shear_angle(ratio, rake_angle):
    """The shear angle (degrees) of the thin-shear-plane model for chip ratio ``r`` and rake angle ``g`` (degrees)."""
    if not np.isfinite(ratio) or ratio <= 0:
        return NAN
    g = math.radians(rake_angle)
    return math.degrees(math.atan2(ratio * math.cos(g), 1.0 - ratio * math.sin(g)))


def contact_length(points, forces, tool):
    """Length along the rake face, from its foot at the edge's arc, to the farthest pressing particle."""
    if forces is None:
        return NAN
    pressing = np.flatnonzero(np.any(np.asarray(forces) != 0.0, axis=1))
    if len(pressing) == 0:
        return 0.0
    _, base, up = tool.rake_face
    along = (np.asarray(points)[pressing] - base) @ up
    return float(max(0.0, along.max()))


def rake_friction_ratio(points, forces, tool):
    """``sum |f_t| / sum |f_n|`` of the contact forces of the particles against the rake face (``nan`` if none)."""
    if forces is None:
        return NAN
    f = np.asarray(forces)
    pressing = np.flatnonzero(np.any(f != 0.0, axis=1))
    if len(pressing) == 0:
        return NAN
    k, _, up = tool.rake_face
    on_rake = tool.closest(np.asarray(points)[pressing]).segment == k
    if not np.any(on_rake):
        return NAN
    f = f[pressing[on_rake]]
    normal = np.array([-up[1], up[0]])
    tangential, normal_part = np.abs(f @ up), np.abs(f @ normal)
    return float(tangential.sum() / normal_part.sum()) if normal_part.sum() > 0 else NAN


def measure(points, triangles, forces, tool, *, top, t0) -> ChipMeasures:
    """All per-step measures of a cut (see the module docstring)."""
    t_c = chip_thickness(points, triangles, tool, top=top, t0=t0)
    ratio = t0 / t_c if np.isfinite(t_c) and t_c > 0 else NAN
    return ChipMeasures(
        thickness=t_c,
        ratio=ratio,
        shear_angle=shear_angle(ratio, tool.rake_angle),
        contact_length=contact_length(points, forces, tool),
        rake_friction_ratio=rake_friction_ratio(points, forces, tool),
        cut_depth=cut_depth(points, triangles, tool, top=top, t0=t0),
    )


@dataclass(frozen=True)
class Steadiness:
    """The last two windows of a history against the length of cut."""

    mean: float  # mean over the last window
    change: float  # relative change of the mean from the window before
    window: tuple  # (start, end) of the last window, in the travel's unit
    steady: bool  # |change| < tolerance


def steadiness(travel, values, *, window, tolerance=0.01) -> Steadiness:
    """Whether ``values`` against ``travel`` is steady over the last two windows of length ``window``."""
    x, v = np.asarray(travel, dtype=float), np.asarray(values, dtype=float)
    if len(x) == 0 or window <= 0:
        return Steadiness(NAN, NAN, (NAN, NAN), False)
    end = float(x[-1])
    last = (x > end - window) & (x <= end)
    before = (x > end - 2 * window) & (x <= end - window)
    if not last.any() or not before.any() or x[0] > end - 2 * window:
        return Steadiness(float(v[last].mean()) if last.any() else NAN, NAN, (end - window, end), False)
    mean, previous = float(v[last].mean()), float(v[before].mean())
    change = (mean - previous) / abs(previous) if previous != 0 else NAN
    return Steadiness(mean, change, (end - window, end), bool(np.isfinite(change) and abs(change) < tolerance))


def cutting_speed(source: dict) -> float | None:
    """``|v|`` of the first boundary of a scene (its validated input) driven at a constant velocity, or ``None``.

    ``None`` also when the scene's load amplitude is given (it may scale the
    velocity boundaries that have no amplitude of their own).
    """
    try:
        if "amplitude" in source.get("time", {}):
            return None
        for b in source.get("boundary", []):
            if "velocity" in b and "amplitude" not in b:
                v = np.asarray(b["velocity"], dtype=float)
                speed = float(np.linalg.norm(v))
                return speed if np.isfinite(speed) and speed > 0 else None
    except (TypeError, ValueError, AttributeError):
        return None
    return None


def steady_cut(time, force, speed, *, tolerance=0.01) -> Steadiness:
    """:func:`steadiness` of ``force`` over the last half of the cut after first contact, in two quarters.

    First contact: the first step whose force exceeds 1 % of the largest.
    ``speed`` turns time into length of cut (mm).
    """
    t, f = np.asarray(time, dtype=float), np.asarray(force, dtype=float)
    if len(t) == 0 or not np.any(f > 0):
        return Steadiness(NAN, NAN, (NAN, NAN), False)
    contact = float(t[np.argmax(f > 0.01 * f.max())])
    quarter = speed * (float(t[-1]) - contact) / 4.0
    return steadiness(speed * t, f, window=quarter, tolerance=tolerance)
