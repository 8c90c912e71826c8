"""A run's output folder as one object: history, VTK series, checkpoints, resume and the summary.

:class:`RunOutput` is a context manager around the time loop. Entering it
prepares the folder (refusing a non-empty one unless overwriting or
resuming), writes ``scene.json`` and, on resume, restores the state of the
last completed step from ``checkpoint.npz``; a new run removes the files of
the run it replaces. :meth:`RunOutput.record` adds one completed step (the
VTK frame on output steps, the ``history.csv`` row, the checkpoint, and
``summary.json`` with status ``running``); leaving it writes the final
summary (``converged``, ``stopped``, ``interrupted`` or ``aborted``),
whatever ended the run.
It also writes ``run.log`` (:mod:`pfemkit.io.runlog`) while the run lasts.
Without a folder (``out=None``) it only keeps the history in memory.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import time as clock
from dataclasses import dataclass

import numpy as np

from ..errors import PfemkitError
from ..particles import Particles
from .atomic import write_text
from .checkpoint import FILENAME as CHECKPOINT
from .checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from .columns import unit_of
from .folder import clear_previous_run, prepare_output
from .history import History, HistoryWriter
from .records import differing_keys, extendable, resume_hash, summary_header, write_summary
from .runlog import run_log
from .series import OutputSeries

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RunState:
    """What the loop carries from one step to the next (and a checkpoint holds)."""

    particles: Particles
    triangles: np.ndarray
    stress: np.ndarray


class RunOutput:
    """Context manager for the output of one run of ``scene`` into ``out`` (or nowhere, for ``None``)."""

    def __init__(self, scene, out=None, *, overwrite: bool = False, resume: bool = False):
        if resume and out is None:
            raise PfemkitError("resume needs an output directory")
        self.scene = scene
        self.out = prepare_output(out, overwrite or resume)
        self.resume = resume
        self.history = History()
        self.first_step, self.earlier_wall = 1, 0.0
        self.status, self.message = "running", ""
        self._resume_hash = resume_hash(scene)  # both constant over the run: not recomputed per step
        self._header = summary_header(scene) if self.out else None
        self.series = OutputSeries(self.out, scene) if (self.out and scene.output.vtk) else None
        self._writer = HistoryWriter(os.path.join(self.out, "history.csv"), self.history) if self.out else None
        self._start = clock.perf_counter()
        self.state: RunState | None = None
        self._log = contextlib.ExitStack()

    def __enter__(self) -> RunOutput:
        return self

    def begin(self, initial: RunState) -> RunState:
        """The state to start from: ``initial``, or the checkpoint's on resume."""
        scene, out = self.scene, self.out
        if self.resume:
            saved = load_checkpoint(out, steps=scene.time.steps)
            if saved.scene_hash != self._resume_hash:
                raise PfemkitError(f"cannot resume in {out}: {what_differs(scene, out)}")
            self._log.enter_context(run_log(out, append=True))
            initial = RunState(saved.particles, saved.triangles, saved.stress)
            self.history.columns, self.history.rows = saved.history.columns, saved.history.rows
            self.first_step, self.earlier_wall = saved.step + 1, saved.wall_time
            if self.series:
                self.series.restore(saved.series)
            if self._writer and len(self.history):  # history.csv back to exactly the checkpoint's rows
                self._writer.flush()
            log.info("resuming after step %d of %d", saved.step, scene.time.steps)
        elif out:  # the replaced run's files, its checkpoint first: never resume into it
            if os.path.lexists(os.path.join(out, CHECKPOINT)):
                os.unlink(os.path.join(out, CHECKPOINT))
            clear_previous_run(out, [scene.name])
            self._log.enter_context(run_log(out))
        self.state = initial  # from here on, the summary reports this run
        if out:  # the validated input beside the results: a run can be reproduced and recognised
            text = json.dumps(scene.source, indent=2, sort_keys=True, default=str) + "\n"
            write_text(os.path.join(out, "scene.json"), text)
            if not self.resume:
                if self.series:
                    self.series.write_initial(initial.particles, initial.triangles)
                self._checkpoint(0, 0.0)  # so that even a run stopped in its first step can be resumed
            self._summary()
        return self.state

    def last_row(self) -> dict | None:
        """The last recorded step's history row as a dict (``None`` before the first step)."""
        if not len(self.history):
            return None
        return dict(zip(self.history.columns, self.history.rows[-1]))

    @property
    def converged(self) -> bool:
        """Whether the run completed every step."""
        return self.status == "converged"

    @property
    def wall_time(self) -> float:
        """Seconds of this run so far, resumed parts included."""
        return self.earlier_wall + clock.perf_counter() - self._start

    def write_frame(self, step: int, t: float, state: RunState, outcome, n_inserted: int, *, last=False) -> float:
        """Write the VTK frame of ``step`` if it is an output step or the ``last``; return the seconds it took."""
        start = clock.perf_counter()
        every, steps = self.scene.output.every, self.scene.time.steps
        if self.series and (step % every == 0 or step == steps or last):
            self.series.write(step, t, state.particles, state.triangles, outcome, n_inserted)
        return clock.perf_counter() - start

    def record(self, step: int, state: RunState, row: dict, step_start: float) -> dict:
        """Add the completed ``step``: its history ``row`` (wall times filled in here) and the checkpoint."""
        now = clock.perf_counter()
        row["step_wall_time"], row["wall_time"] = now - step_start, self.earlier_wall + now - self._start
        self.state = state
        self.history.append(row)
        if self._writer:
            self._writer.flush()
            self._checkpoint(step, row["wall_time"])
            self._summary()
        return row

    def finish(self) -> None:
        """The loop ran every step."""
        if self.status == "running":
            self.status, self.message = "converged", "completed"

    def stop(self, message: str) -> None:
        """End the run early (the solver stopped): the message goes to the log and the summary."""
        self.status, self.message = "stopped", message
        log.error(message)

    def _summary(self) -> None:
        s = self.state
        if "units" not in self._header and self.history.columns:  # the columns are fixed by the first row
            self._header = {**self._header, "units": {c: unit_of(c) for c in self.history.columns}}
        write_summary(
            self.out, self._header, self.history, s.particles, s.triangles, self.status, self.message, self.wall_time
        )

    def _checkpoint(self, step: int, wall_time: float) -> None:
        state = self.state
        saved = Checkpoint(
            step=step,
            scene_hash=self._resume_hash,
            particles=state.particles,
            triangles=state.triangles,
            stress=state.stress,
            history=self.history,
            series=self.series.state() if self.series else {},
            wall_time=wall_time,
        )
        save_checkpoint(self.out, saved, self._writer.digest if self._writer and len(self.history) else None)

    def __exit__(self, kind, exc, traceback) -> bool:
        if exc is not None:  # interrupted or crashed: say so in the summary, keep the files
            if isinstance(exc, KeyboardInterrupt):
                self.status = "interrupted"
                self.message = f"interrupted ({exc})" if str(exc) else "interrupted"
            else:
                self.status, self.message = "aborted", f"aborted: {type(exc).__name__}: {exc}"
        try:
            if self.out and self.state is not None:
                try:
                    self._summary()
                except OSError as failure:  # the disk that failed the run fails this too: report the first cause
                    if exc is None:
                        raise
                    log.error("could not write summary.json: %s", failure)
        finally:
            self._log.close()
        return False


def what_differs(scene, out) -> str:
    """Which keys of ``scene`` differ from the earlier run's in ``out`` (its ``scene.json``), for a refused resume."""
    from .inputs import MAX_SCENE_BYTES, InputError, read_text

    try:
        before = json.loads(read_text(os.path.join(out, "scene.json"), "scene record", 16 * MAX_SCENE_BYTES))
    except (InputError, ValueError, RecursionError):
        before = None
    if not isinstance(before, dict):
        return "the scene differs from the checkpoint's beyond [solver] and [output]"
    keep = lambda d: {k: v for k, v in d.items() if k not in ("solver", "output")}  # noqa: E731
    keys = differing_keys(keep(before), keep(scene.source))
    if not keys:  # the same input: another pfemkit version wrote the checkpoint
        return "the checkpoint was written by another pfemkit version"
    shown = ", ".join(keys[:8]) + (f" and {len(keys) - 8} more" if len(keys) > 8 else "")
    allowed = "[solver] and [output] may change"
    if extendable(scene):
        allowed += ", and time.steps with time.t_end if the step length stays the same"
    return f"the scene differs from the earlier run's in {shown} (only {allowed})"
