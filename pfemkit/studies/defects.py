"""Mesh defects, measured: spurious holes, free-surface roughness, poor elements.

All functions take current positions ``points (N, 2)`` and counter-clockwise
``triangles (M, 3)``; particles outside every element are ignored.

* :func:`boundary_loops` traces the mesh boundary into closed loops. With
  the material on the left of every boundary edge, the outer boundary of a
  piece runs counter-clockwise (positive signed area) and the boundary of a
  hole clockwise (negative).
* :func:`spurious_holes`: the cutting workpiece has no holes, so every hole
  loop is spurious (the paper's Fig. 5b). Reported with its area.
* :func:`roughness`: the sawtooth of the paper's Fig. 5a is a zig-zag at the
  particle scale. Along the outer loops, the second difference
  ``x_{i-1} - 2 x_i + x_{i+1}`` of consecutive boundary particles is ``h^2/R``
  on a smooth curve of radius ``R`` and about ``4a`` on a zig-zag of
  amplitude ``a``. The measure is the RMS of its component normal to the
  chord ``x_{i+1} - x_{i-1}``, divided by the mean edge length: 0 on a
  straight edge, ``h/R`` on a smooth arc, ``4a/h`` on a sawtooth. The
  workpiece's corners add a fixed amount for a given resolution.
* :func:`poor_element_share`: the share of elements with a minimum angle
  below a threshold (20° by default).
"""

import numpy as np

from ..mesh.quality import Holes, interior_angles, spurious_holes
from ..mesh.topology import boundary_loops, loop_area

__all__ = ["Holes", "boundary_loops", "loop_area", "poor_element_share", "roughness", "spurious_holes"]


def roughness(points, triangles, *, exclude=None):
    """RMS normal second difference along the outer boundary, over the mean edge length.

    ``exclude``: a boolean mask of particles whose boundary vertices are left
    out (for example those in contact with the tool or on a prescribed boundary).
    """
    values, lengths = [], []
    for lp in boundary_loops(triangles):
        if len(lp) < 5 or loop_area(points, lp) <= 0:
            continue
        p = points[lp]
        prev, nxt = np.roll(p, 1, axis=0), np.roll(p, -1, axis=0)
        second = prev - 2.0 * p + nxt
        chord = nxt - prev
        normal = np.column_stack([-chord[:, 1], chord[:, 0]]) / np.linalg.norm(chord, axis=1)[:, None]
        keep = np.ones(len(lp), dtype=bool) if exclude is None else ~exclude[lp]
        values.append(np.einsum("ij,ij->i", second, normal)[keep])
        lengths.append(np.linalg.norm(nxt - p, axis=1))
    if not values:
        return float("nan")
    v = np.concatenate(values)
    return float(np.sqrt(np.mean(v**2)) / np.mean(np.concatenate(lengths)))


def poor_element_share(points, triangles, *, threshold=20.0):
    """Share of elements whose smallest angle is below ``threshold`` degrees."""
    if len(triangles) == 0:
        return float("nan")
    return float(np.mean(interior_angles(points, triangles).min(axis=1) < threshold))
