"""A field of one output frame drawn on its mesh, with the tool, axes in mm and a labelled colour bar."""

import numpy as np

from ..io.series import FIELD_UNITS

DIVERGING = ("sigma", "pressure")  # signed fields: a colour scale symmetric about zero


def field_values(frame, field):
    """``(values, on_cells)`` of ``field`` in ``frame`` (a cell field, or a point field), or ``KeyError``."""
    if field in frame.cell_data:
        return np.asarray(frame.cell_data[field]), True
    if f"element_{field}" in frame.cell_data:
        return np.asarray(frame.cell_data[f"element_{field}"]), True
    if field in frame.point_data and np.ndim(frame.point_data[field]) == 1:
        return np.asarray(frame.point_data[field]), False
    raise KeyError(field)


def scalar_fields(frame):
    """The names :func:`draw_field` accepts for ``frame``."""
    names = {k for k in frame.cell_data} | {k for k, v in frame.point_data.items() if np.ndim(v) == 1}
    return sorted(names)


def colour_range(values, field):
    """Limits that show the data: the 0.5-99.5 percentiles; symmetric about 0 for signed fields."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return -1.0, 1.0
    if any(word in field for word in DIVERGING):
        top = float(np.percentile(np.abs(v), 99.5)) or 1.0
        return -top, top
    low, high = (float(x) for x in np.percentile(v, [0.5, 99.5]))
    return (low, high) if high > low else (low - 0.5, low + 0.5)


def draw_field(ax, frame, field, tool=None, *, limits=None, window=None, edges=True, colorbar=True):
    """Draw ``field`` of ``frame`` on ``ax``; return the mappable.

    ``tool`` is the outline ``(V, 2)`` (drawn filled), ``limits`` the colour
    range (default :func:`colour_range`), ``window`` ``(xmin, xmax, ymin,
    ymax)`` in mm (default: around the tool's edge, or the whole mesh).
    """
    import matplotlib.tri as mtri

    values, on_cells = field_values(frame, field)
    name = field.removeprefix("element_")
    low, high = limits or colour_range(values, name)
    cmap = "coolwarm" if any(word in name for word in DIVERGING) else "viridis"
    mesh = mtri.Triangulation(frame.points[:, 0], frame.points[:, 1], frame.triangles)
    if on_cells:
        art = ax.tripcolor(mesh, facecolors=values, cmap=cmap, vmin=low, vmax=high)
    else:
        art = ax.tripcolor(mesh, values, cmap=cmap, vmin=low, vmax=high, shading="gouraud")
    if edges:
        ax.triplot(mesh, color="black", linewidth=0.2, alpha=0.5)
    if tool is not None:
        ax.fill(tool[:, 0], tool[:, 1], color="0.55", edgecolor="0.2", linewidth=1.0, zorder=3)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    xmin, xmax, ymin, ymax = window or default_window(frame, tool)
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    if colorbar:
        unit = FIELD_UNITS.get(field, FIELD_UNITS.get(name, ""))
        label = name.replace("_", " ") + (f" [{unit}]" if unit and unit != "1" else "")
        ax.figure.colorbar(art, ax=ax, label=label, shrink=0.85, pad=0.02)
    return art


def default_window(frame, tool):
    """The cutting zone (1.6 x 1.3 mm about the tool's lowest point), or the whole mesh without a tool."""
    if tool is None:
        low, high = frame.points.min(axis=0), frame.points.max(axis=0)
        pad = 0.05 * float(np.max(high - low))
        return low[0] - pad, high[0] + pad, low[1] - pad, high[1] + pad
    tip = tool[np.argmin(tool[:, 1])]
    bottom = float(frame.points[:, 1].min())
    return tip[0] - 1.3, tip[0] + 0.5, max(bottom, tip[1] - 0.6) - 0.05, tip[1] + 1.0
