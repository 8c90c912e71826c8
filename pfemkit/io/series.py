"""The VTK output of a run: point and cell fields of the mesh, the particle cloud, the tool."""

import numpy as np

from ..transfer import element_to_particles, to_elements
from .vtk import PVDWriter


class OutputSeries:
    """The three VTK series of a run: mesh, particle cloud, tool outline (see :mod:`pfemkit.io.vtk`)."""

    def __init__(self, out, scene):
        self.mesh = PVDWriter(out, scene.name)
        self.cloud = PVDWriter(out, f"{scene.name}_particles")
        self.tool = PVDWriter(out, f"{scene.name}_tool") if scene.tool is not None else None
        self.tool_file = None
        self.scene = scene

    def state(self):
        """The series' bookkeeping (JSON-ready), for a checkpoint."""
        writers = {"mesh": self.mesh, "cloud": self.cloud, "tool": self.tool}
        return {
            "entries": {k: [list(e) for e in w.entries] for k, w in writers.items() if w is not None},
            "tool_file": self.tool_file,
        }

    def restore(self, state):
        """Continue the series recorded in ``state`` (see :meth:`state`), rewriting the indices."""
        writers = {"mesh": self.mesh, "cloud": self.cloud, "tool": self.tool}
        for key, entries in state.get("entries", {}).items():
            if writers.get(key) is not None:
                writers[key].restore([(float(t), f) for t, f in entries])
        self.tool_file = state.get("tool_file")

    def write(self, step, t, particles, triangles, outcome, n_inserted=0):
        """Write one output step: the mesh with its fields, the cloud, the tool."""
        areas = outcome.areas
        alpha_e = to_elements(triangles, particles.state)[:, 5]
        self.mesh.write(
            step,
            t,
            particles.x,
            triangles,
            _point_data(particles, triangles, outcome.stress, areas),
            _cell_data(outcome.stress, alpha_e),
        )
        in_mesh = np.zeros(len(particles), dtype=bool)
        in_mesh[triangles] = True
        in_mesh[len(particles) - n_inserted :] = True  # just inserted inside an element
        pad = lambda a: np.column_stack([a, np.zeros(len(a))])  # noqa: E731
        self.cloud.write_cells(
            step,
            t,
            particles.x,
            [("vertex", np.arange(len(particles))[:, None])],
            {
                "id": particles.ids.astype(float),
                "displacement": pad(particles.displacement),
                "velocity": pad(particles.v),
                "eq_plastic_strain": particles.alpha,
                "pressure": -particles.pressure,
                "free": (~in_mesh).astype(float),
            },
        )
        if self.tool is not None:
            if self.tool_file is None:
                v = self.scene.tool.vertices
                loop = np.column_stack([np.arange(len(v)), np.roll(np.arange(len(v)), -1)])
                self.tool_file = self.tool.write_cells(step, t, v, [("line", loop)], {})
            else:
                self.tool.add_existing(t, self.tool_file)


def _point_data(particles, triangles, stress, areas):
    s = stress
    nodal = element_to_particles(
        triangles,
        areas,
        np.column_stack([s[:, 0, 0], s[:, 1, 1], s[:, 0, 1], s[:, 2, 2], von_mises(s)]),
        len(particles),
    )
    pad = lambda a: np.column_stack([a, np.zeros(len(a))])  # noqa: E731  (ParaView wants 3-vectors)
    return {
        "displacement": pad(particles.displacement),
        "velocity": pad(particles.v),
        "sigma_xx": nodal[:, 0],
        "sigma_yy": nodal[:, 1],
        "sigma_xy": nodal[:, 2],
        "sigma_zz": nodal[:, 3],
        "von_mises": nodal[:, 4],
        "pressure": -particles.pressure,
        "eq_plastic_strain": particles.alpha,
    }


def _cell_data(stress, alpha):
    return {
        "sigma_xx": stress[:, 0, 0],
        "sigma_yy": stress[:, 1, 1],
        "sigma_xy": stress[:, 0, 1],
        "sigma_zz": stress[:, 2, 2],
        "von_mises": von_mises(stress),
        "pressure": -np.trace(stress, axis1=1, axis2=2) / 3.0,
        "eq_plastic_strain": alpha,
    }


def von_mises(stress):
    """Von Mises equivalent of Cauchy stresses ``(M, 3, 3)``."""
    dev = stress - np.trace(stress, axis1=1, axis2=2)[:, None, None] / 3.0 * np.eye(3)
    return np.sqrt(1.5 * np.einsum("nij,nij->n", dev, dev))
