"""Checkpoints: everything a run needs to continue after its last completed step.

A run's state between steps is its particle cloud (positions, velocities,
Gauss-point state, pressures, ids, reference areas), the mesh and stress of
the last step (for the summary), the history so far and the bookkeeping of
the VTK series. Strategies are stateless between steps (see
docs/plugins.md), so this is all. ``checkpoint.npz`` is written atomically
after every completed step; ``pfemkit run SCENE --out DIR --resume`` loads
it. The history is stored as JSON text: Python writes floats with ``repr``,
which round-trips exactly, so a resumed ``history.csv`` matches an
uninterrupted one digit for digit.
"""

import io
import json
import os
from dataclasses import dataclass

import numpy as np

from ..errors import PfemkitError
from ..particles import Particles
from .atomic import write_bytes
from .history import History

FILENAME = "checkpoint.npz"
_PARTICLE_FIELDS = ("ids", "X0", "x", "v", "state", "pressure", "reference_area")


@dataclass(frozen=True)
class Checkpoint:
    """The state after step ``step``."""

    step: int
    scene_hash: str
    particles: Particles
    triangles: np.ndarray
    stress: np.ndarray
    history: History
    series: dict
    wall_time: float


def _plain(value):
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def save_checkpoint(out, checkpoint):
    """Write ``checkpoint`` to ``out/checkpoint.npz`` atomically."""
    arrays = {f"particles_{k}": getattr(checkpoint.particles, k) for k in _PARTICLE_FIELDS}
    meta = {
        "step": checkpoint.step,
        "scene_hash": checkpoint.scene_hash,
        "wall_time": checkpoint.wall_time,
        "series": checkpoint.series,
        "history_columns": checkpoint.history.columns,
        "history_rows": [[_plain(v) for v in row] for row in checkpoint.history.rows],
    }
    buffer = io.BytesIO()
    np.savez(
        buffer,
        triangles=checkpoint.triangles,
        stress=checkpoint.stress,
        meta=np.frombuffer(json.dumps(meta).encode("utf-8"), dtype=np.uint8),
        **arrays,
    )
    write_bytes(os.path.join(out, FILENAME), buffer.getvalue(), sync=True)


def load_checkpoint(out):
    """The checkpoint in ``out``; a :class:`PfemkitError` if there is none or it is unreadable."""
    path = os.path.join(out, FILENAME)
    if not os.path.isfile(path):
        raise PfemkitError(f"cannot resume: {path} does not exist (no step of this run completed)")
    try:
        with np.load(path) as data:
            meta = json.loads(bytes(data["meta"]).decode("utf-8"))
            particles = Particles(**{k: data[f"particles_{k}"] for k in _PARTICLE_FIELDS})
            triangles, stress = data["triangles"], data["stress"]
    except (OSError, ValueError, KeyError) as exc:
        raise PfemkitError(f"cannot resume: {path} is not a pfemkit checkpoint ({exc})") from None
    history = History(meta["history_columns"])
    history.rows = [list(r) for r in meta["history_rows"]]
    return Checkpoint(
        step=int(meta["step"]),
        scene_hash=meta["scene_hash"],
        particles=particles,
        triangles=triangles,
        stress=stress,
        history=history,
        series=meta["series"],
        wall_time=float(meta["wall_time"]),
    )
