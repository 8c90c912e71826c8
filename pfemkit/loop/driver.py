"""The time loop: the paper's Fig. 1, one updated-Lagrangian solve per step.

Per step, each in its own module:

1. detect the boundary of the particle cloud (the scene's ``BoundaryDetector``),
2. remesh the detected shape (``Remesher``),
3. drop the paper's bad elements at the tool (§2.2)          -- :mod:`.mesh_step`;
4. solve the step with Newton and the ``ContactModel``,
   halving it when it fails                                   -- :mod:`.solve_step`, :mod:`.substeps`
   (and where no substep converges, dropping the elements that hang by one edge there -- :mod:`.rescue`);
   in a thermal run, then conduct the heat it released        -- :mod:`.heat_step`;
5. move the particles (free ones keep their velocity),
6. carry the Gauss-point state back to them by increments    -- :mod:`.update`;
7. refine the cloud (``Refiner``; A-PFEM inserts particles)   -- :mod:`.refine_step`
   (a refiner may also remove particles it inserted, at the start of the next step);
8. record the step (history, VTK, checkpoint)                -- :class:`pfemkit.io.run.RunOutput`.

A scene without ``[strategies]`` skips 1-3 and 7 and keeps its initial mesh.
The steps are ``t_end / steps`` long, or with ``[time] control = "adaptive"``
as long as :mod:`.step_control` makes them.
"""

from __future__ import annotations

import logging
import time as clock
from dataclasses import dataclass
from functools import partial

import numpy as np

from ..errors import StepFailed
from ..io.history import History
from ..io.records import history_row
from ..io.run import RunOutput, RunState
from ..mesh.quality import HOLE_MIN_AREA, min_angle, spurious_holes
from ..mesh.topology import triangle_areas
from ..particles import Particles
from ..scene import Scene, load_scene
from .mesh_step import build_mesh
from .parts import Parts
from .refine_step import coarsen, refine
from .rescue import advance_or_rescue
from .solve_step import solve_step
from .step_control import expected_steps, step_end, step_start

log = logging.getLogger(__name__)


@dataclass
class SimulationResult:
    """What :func:`simulate` returns: the history and the final state."""

    scene: Scene
    history: History
    particles: Particles
    triangles: np.ndarray
    stress: np.ndarray
    converged: bool
    message: str
    wall_time: float


def simulate(scene, out=None, *, overwrite: bool = False, resume: bool = False, progress=None) -> SimulationResult:
    """Run ``scene`` (a path, a dict or a :class:`~pfemkit.scene.Scene`).

    With ``out`` a directory, write ``history.csv``, ``summary.json``, the
    VTK series (see :mod:`pfemkit.io.vtk`) and, after every step, a
    checkpoint (:mod:`pfemkit.io.checkpoint`). A non-empty ``out`` is
    refused unless ``overwrite`` (start again) or ``resume`` (continue after
    the checkpoint's step; the scene may differ only in ``[solver]`` and
    ``[output]``). ``progress(step, steps, time, row)`` is called after
    every step. Returns a :class:`SimulationResult`; a solver failure ends
    the run early with ``converged = False`` and everything up to the last
    completed step kept. An interruption (``KeyboardInterrupt``, which the
    CLI also raises for SIGTERM) is recorded in the summary and re-raised.
    """
    scene = load_scene(scene)
    parts = Parts.of(scene)
    solve = partial(solve_step, parts)
    with RunOutput(scene, out, overwrite=overwrite, resume=resume) as run:
        initial = parts.initial_particles()
        state = run.begin(RunState(initial, scene.domain.triangles, np.zeros((len(scene.domain.triangles), 3, 3))))
        log.info("strategies: %s", ", ".join(f"{k} = {v}" for k, v in scene.strategy_names.items()) or "none")
        step = run.first_step
        last = run.last_row()  # the step length of an adaptive run follows from the last step's row
        t0 = step_start(scene.time, step, last)
        while not scene.time.finished(step - 1, t0):
            t1 = step_end(scene.time, step, t0, last)
            started = clock.perf_counter()
            particles = state.particles
            # the previous step's mesh at the particles' positions: the area this step starts from
            area_before = float(triangle_areas(particles.x, state.triangles).sum())
            body = (particles.x, state.triangles)  # what a detector with keep_body keeps
            coarsening = clock.perf_counter()
            particles, n_removed = coarsen(parts, particles, state.triangles)
            coarsened = clock.perf_counter() - coarsening  # the refiner's time too: its guard remeshes patches
            try:
                mesh = build_mesh(parts, particles, body)  # 1-3
                if mesh.points is not None:  # the bad-element rule moved material onto the tool
                    particles = particles.updated(x=mesh.points)
                outcome, cutbacks, mesh = advance_or_rescue(solve, particles, mesh, t0, t1, scene.solver)  # 4-6
            except StepFailed as exc:
                run.stop(f"step {step} (t = {t1:.6g}) failed: {exc}")
                break
            moved = outcome.particles.updated(v=(outcome.particles.x - particles.x) / (t1 - t0))
            refined, refinement = refine(parts, particles, moved, mesh, outcome)  # 7
            bad = _non_finite(refined, outcome)
            if bad:
                run.stop(f"step {step} (t = {t1:.6g}) produced non-finite {bad}; it was not written")
                break
            quality = min_angle(particles.x, mesh.triangles)
            # holes at the end of the step, in the mesh the VTK output shows
            holes = spurious_holes(moved.x, mesh.triangles, min_area=HOLE_MIN_AREA * parts.scale.h_mean**2).count
            state = RunState(refined, mesh.triangles, outcome.stress)
            t_output = run.write_frame(
                step, t1, state, outcome, refinement.n_inserted, last=scene.time.finished(step, t1)
            )  # 8
            times = {**mesh.times, **outcome.times, "refine": refinement.seconds + coarsened, "output": t_output}
            row = history_row(
                scene, step, t1, float(f"{t1 - t0:.12g}"), refined, mesh, outcome, cutbacks, quality,
                refinement.n_inserted, refinement.n_relocated, times, holes=holes, area_before=area_before,
                n_removed=n_removed,
            )  # fmt: skip
            run.record(step, state, row, started)
            if progress:
                progress(step, expected_steps(scene.time, step, t1, row), t1, row)
            step, t0, last = step + 1, t1, row
        else:
            run.finish()
    final = run.state
    return SimulationResult(
        scene, run.history, final.particles, final.triangles, final.stress, run.converged, run.message, run.wall_time
    )


def _non_finite(particles: Particles, outcome) -> str:
    """What of a step's results is not finite (empty if all is): such a step is never recorded."""
    for name, value in (("positions", particles.x), ("material state", particles.state), ("stresses", outcome.stress)):
        if not np.all(np.isfinite(value)):
            return name
    return ""
