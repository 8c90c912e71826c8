"""VTK output: one ``.vtu`` per output step (meshio) and a ``.pvd`` collection.

ParaView and pyvista open the ``.pvd`` as a time series; the mesh may change
from one file to the next. Both the ``.vtu`` files and the ``.pvd`` index are
written atomically, so the series on disk is valid after every step.

A run writes three series: ``<name>.pvd`` (the FE mesh with point and
cell fields), ``<name>_particles.pvd`` (the particle cloud as vertex cells,
free particles included) and, with a tool, ``<name>_tool.pvd`` (its outline
as line cells; the tool is fixed, so every entry points to one file).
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
        """Write ``cells`` (meshio ``[(type, array)]``) at ``time``; return the file name."""
        import meshio

        filename = f"{self.name}_{step:06d}.vtu"
        pts3 = np.column_stack([points, np.zeros(len(points))])
        mesh = meshio.Mesh(
            pts3,
            [(kind, np.asarray(c, dtype=np.int64)) for kind, c in cells],
            point_data={k: np.asarray(v, dtype=float) for k, v in point_data.items()},
            cell_data={k: [np.asarray(v, dtype=float)] for k, v in (cell_data or {}).items()},
        )
        target = os.path.join(self.directory, filename)
        write_with(target, lambda tmp: meshio.write(tmp, mesh, file_format="vtu"))
        self.entries.append((float(time), filename))
        self._write_index()
        return filename

    def _write_index(self):
        lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1">', "  <Collection>"]
        for t, f in self.entries:
            lines.append(f'    <DataSet timestep="{t!r}" group="" part="0" file={quoteattr(f)}/>')
        lines += ["  </Collection>", "</VTKFile>", ""]
        write_text(self.path, "\n".join(lines))

    def __exit__(self, *exc):
        return False


def read_pvd(path):
    """``[(time, absolute .vtu path)]`` of a ``.pvd`` collection written by :class:`PVDWriter`."""
    import xml.etree.ElementTree as ET

    base = os.path.dirname(os.path.abspath(path))
    root = ET.parse(path).getroot()
    return [(float(d.get("timestep")), os.path.join(base, d.get("file"))) for d in root.iter("DataSet")]
