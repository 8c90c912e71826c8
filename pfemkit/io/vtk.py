"""VTK output: one ``.vtu`` per output step (meshio) and a ``.pvd`` collection.

ParaView and pyvista open the ``.pvd`` as a time series; the mesh may change
from one file to the next. Both the ``.vtu`` files and the ``.pvd`` index are
written atomically, so the series on disk is valid after every step.

A run writes three series: ``<name>.pvd`` (the FE mesh with point and
cell fields), ``<name>_particles.pvd`` (the particle cloud as vertex cells,
free particles included) and, with a tool, ``<name>_tool.pvd`` (its outline
as line cells with the contact force on each segment). docs/paraview.md
lists the fields, their units and how to open the series.

Every file holds the field data ``TimeValue`` (the time, which ParaView
shows), ``step`` and ``current_configuration`` = 1. Points are in the *current* configuration: the
``displacement`` field is the motion since t = 0, so ParaView's "Warp By
Vector" on it would count the motion twice.
"""

import os
from xml.sax.saxutils import quoteattr

import numpy as np

from .atomic import write_text, write_with


class PVDWriter:
    """Context manager writing the time series ``<directory>/<name>.pvd``."""

    def __init__(self, directory, name):
        self.directory = directory
        self.name = name
        self.path = os.path.join(directory, f"{name}.pvd")
        self.entries = []

    def __enter__(self):
        return self

    def write(self, step, time, points, triangles, point_data, cell_data):
        """Write the triangle mesh of ``step`` at ``time`` and add it to the collection."""
        return self.write_cells(step, time, points, [("triangle", triangles)], point_data, cell_data)

    def restore(self, entries):
        """Start from ``entries`` ``[(time, file)]`` of an earlier run (resume) and rewrite the index."""
        self.entries = list(entries)
        self._write_index()

    def add_existing(self, time, filename):
        """List an already written file (relative to the directory) at ``time``."""
        self.entries.append((float(time), filename))
        self._write_index()

    def write_cells(self, step, time, points, cells, point_data, cell_data=None):
        """Write ``cells`` (meshio ``[(type, array)]``) at ``time``; return the file name.

        Integer fields stay integers; everything else is written as float64.
        """
        import meshio

        filename = f"{self.name}_{step:06d}.vtu"
        pts3 = np.column_stack([points, np.zeros(len(points))])
        mesh = meshio.Mesh(
            pts3,
            [(kind, np.asarray(c, dtype=np.int64)) for kind, c in cells],
            point_data={k: _typed(v) for k, v in point_data.items()},
            cell_data={k: [_typed(v)] for k, v in (cell_data or {}).items()},
        )
        target = os.path.join(self.directory, filename)

        def write(tmp):
            meshio.write(tmp, mesh, file_format="vtu")
            _add_field_data(tmp, time, step)

        write_with(target, write)
        self.entries.append((float(time), filename))
        self._write_index()
        return filename

    def _write_index(self):
        lines = [
            '<?xml version="1.0"?>',
            "<!-- pfemkit: points in the current configuration; 'displacement' is the motion since t = 0"
            " (Warp By Vector would count it twice). Units: the scene's (mm, N, MPa, s). -->",
            '<VTKFile type="Collection" version="0.1">',
            "  <Collection>",
        ]
        for t, f in self.entries:
            lines.append(f'    <DataSet timestep="{t!r}" group="" part="0" file={quoteattr(f)}/>')
        lines += ["  </Collection>", "</VTKFile>", ""]
        write_text(self.path, "\n".join(lines))

    def __exit__(self, *exc):
        return False


def _add_field_data(path, time, step):
    """Put ``TimeValue`` and ``step`` into the file's FieldData (meshio 5 reads field data but does not write it)."""
    with open(path, encoding="ascii") as fh:
        text = fh.read()
    block = (
        "<FieldData>"
        f'<DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">{float(time)!r}</DataArray>'
        f'<DataArray type="Int64" Name="step" NumberOfTuples="1" format="ascii">{int(step)}</DataArray>'
        # 1: points in the current configuration (a number, not a VTK string array, which meshio cannot read)
        '<DataArray type="Int8" Name="current_configuration" NumberOfTuples="1" format="ascii">1</DataArray>'
        "</FieldData>"
    )
    head = "<UnstructuredGrid>"
    if head not in text:  # pragma: no cover - another meshio layout: the .pvd still carries the time
        return
    with open(path, "w", encoding="ascii") as fh:
        fh.write(text.replace(head, head + block, 1))


def _typed(values):
    a = np.asarray(values)
    return a if np.issubdtype(a.dtype, np.integer) else a.astype(float)


def read_pvd(path):
    """``[(time, absolute .vtu path)]`` of a ``.pvd`` collection written by :class:`PVDWriter`."""
    import xml.etree.ElementTree as ET

    base = os.path.dirname(os.path.abspath(path))
    root = ET.parse(path).getroot()
    return [(float(d.get("timestep")), os.path.join(base, d.get("file"))) for d in root.iter("DataSet")]
