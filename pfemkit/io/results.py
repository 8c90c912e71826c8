"""A finished run read back from its output directory."""

import json
import os
from dataclasses import dataclass

import numpy as np

from ..mesh.generate import read_mesh
from .history import History
from .vtk import read_pvd


def finished_run(directory: str, scene_hash: str) -> bool:
    """Whether ``directory`` holds a finished run of the scene with ``scene_hash`` whose files agree.

    Finished: ``summary.json`` says ``converged`` or ``stopped`` (the solver
    stopped at its smallest substep, which a rerun repeats), for this scene
    hash, and ``history.csv`` has exactly the rows it counts. A run that is
    running, was killed, interrupted or aborted, or was written by a pfemkit
    that did not record these, is not.
    """
    from .records import FINISHED

    try:
        with open(os.path.join(directory, "summary.json"), encoding="utf-8") as fh:
            summary = json.loads(fh.read(1 << 20))
        if not isinstance(summary, dict) or summary.get("scene_hash") != scene_hash or "parts" not in summary:
            return False
        if summary.get("status") not in FINISHED:
            return False
        rows = History.read_csv(os.path.join(directory, "history.csv"))
        return len(rows) == summary.get("steps_completed") and "spurious_holes" in rows.columns
    except (OSError, ValueError, StopIteration, RecursionError):
        return False


def resumable_run(directory: str, scene) -> bool:
    """Whether ``directory`` holds an unfinished run of ``scene`` that its checkpoint can continue.

    The checkpoint must be sound and written for what a resumed run must
    share with ``scene`` (:func:`~pfemkit.io.records.resume_hash`: all but
    ``[solver]`` and ``[output]``, and the step count where more steps of the
    same length extend the run).
    """
    from .checkpoint import load_checkpoint
    from .inputs import InputError
    from .records import resume_hash

    try:
        saved = load_checkpoint(directory, steps=scene.time.steps)
    except InputError:
        return False
    return saved.scene_hash == resume_hash(scene)


@dataclass(frozen=True)
class Frame:
    """One output step: the mesh and its fields."""

    time: float
    points: np.ndarray
    triangles: np.ndarray
    cell_data: dict
    point_data: dict


@dataclass(frozen=True)
class RunRecord:
    """``history.csv``, ``summary.json`` and the VTK series of one run."""

    directory: str
    history: History
    summary: dict

    @classmethod
    def read(cls, directory):
        """Load the run in ``directory``."""
        from ..errors import PfemkitError

        with open(os.path.join(directory, "summary.json"), encoding="utf-8") as fh:
            summary = json.load(fh)
        if not os.path.isfile(os.path.join(directory, "history.csv")):
            raise PfemkitError(f"the run in {directory} completed no step: {summary.get('message', '')}")
        return cls(directory, History.read_csv(os.path.join(directory, "history.csv")), summary)

    @property
    def name(self):
        """The scene's name."""
        return self.summary["scene"]

    def frames(self):
        """``[(time, vtu path)]`` of the mesh series."""
        return read_pvd(os.path.join(self.directory, f"{self.name}.pvd"))

    def frame(self, index=-1):
        """The mesh frame at position ``index`` of the series."""
        t, path = self.frames()[index]
        m = read_mesh(path)
        tri = m.cells_dict["triangle"]
        cells = {k: np.asarray(v[0]) for k, v in m.cell_data.items()}
        return Frame(t, m.points[:, :2], tri, cells, {k: np.asarray(v) for k, v in m.point_data.items()})

    def tool_outline(self):
        """The tool's vertices ``(V, 2)``, or ``None``."""
        path = os.path.join(self.directory, f"{self.name}_tool.pvd")
        if not os.path.exists(path):
            return None
        return read_mesh(read_pvd(path)[0][1]).points[:, :2]
