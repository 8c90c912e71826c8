"""The time loop: the paper's Fig. 1, one updated-Lagrangian solve per step.

Per step (:meth:`Simulation.step`):

1. detect the boundary of the particle cloud (the scene's ``BoundaryDetector``);
2. remesh the detected shape (``Remesher``);
3. drop the paper's bad elements: two nodes on the tool boundary and the
   centroid inside the tool (§2.2);
4. solve the step with Newton on the particles that belong to an element,
   with contact against the tool, halving the step when it fails;
5. move the particles (free ones, outside every element, keep their velocity);
6. carry the Gauss-point state back to the particles by increments;
7. refine the cloud (``Refiner``).

A scene without ``[strategies]`` skips 1-3 and 7 and keeps its initial mesh.
"""

import json
import logging
import os
import time as clock
from dataclasses import dataclass, field

import numpy as np

from .boundary import BoundaryConditions
from .errors import PfemkitError
from .fem import newton
from .fem.forms import Bases
from .fem.loads import boundary_edges
from .fem.problem import StepProblem
from .io.atomic import write_text
from .io.history import History, HistoryWriter
from .io.checkpoint import FILENAME as CHECKPOINT
from .io.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from .io.records import history_row, prepare_output, resume_hash, write_summary
from .io.series import OutputSeries
from .materials.state import MaterialState
from .mesh_quality import HOLE_MIN_AREA, min_angle, spurious_holes
from .particles import Particles
from .scene import load_scene
from . import stepping
from .strategies.base import CloudScale, StepMesh
from .stepping import StepFailed
from .timing import probe_points
from .transfer import element_to_particles, increments_to_particles, to_elements

log = logging.getLogger(__name__)

@dataclass(frozen=True)
class MeshStep:
    """The mesh of one step: triangles over the cloud and what building it did."""

    triangles: np.ndarray
    n_dropped: int = 0
    n_detached: int = 0
    times: dict = field(default_factory=dict)


@dataclass(frozen=True)
class StepOutcome:
    """Result of advancing the particles over one (sub)step."""

    particles: Particles
    stress: np.ndarray  # element Cauchy stress (M, 3, 3)
    areas: np.ndarray  # element areas at the end of the step
    areas_start: np.ndarray
    element_state: np.ndarray  # (M, 6) Gauss-point state at the end of the step
    iterations: int
    residuals: list
    reactions: dict
    tool_force: np.ndarray  # (2,) force the workpiece exerts on the tool
    contact_particles: int
    penetration: float
    augmentations: int
    times: dict
    substeps: int = 1
    dt_min: float = 0.0  # the shortest substep (0: the whole step)
    failed_iterations: int = 0  # Newton iterations of attempts that were cut back


@dataclass
class SimulationResult:
    """What :func:`simulate` returns: the history and the final state."""

    scene: object
    history: History
    particles: Particles
    triangles: np.ndarray
    stress: np.ndarray
    converged: bool
    message: str
    wall_time: float


def young_modulus(material):
    """Young's modulus from the material's bulk and shear moduli."""
    k, g = material.bulk_modulus, material.shear_modulus
    return 9.0 * k * g / (3.0 * k + g)


class Simulation:
    """The state machine behind :func:`simulate` (one instance per run)."""

    def __init__(self, scene):
        self.scene = scene
        self.material = scene.material
        self.formulation = scene.formulation
        self.strategies = scene.strategies
        self.tool = scene.tool
        self.contact = scene.contact
        self.initial_triangles = scene.domain.triangles
        self.particles = Particles.at_rest(scene.domain.points, scene.domain.triangles)
        # measured once, on the initial cloud (alpha-1 keeps h_min from the first step)
        self.scale = CloudScale.of(scene.domain.points)
        self.length = scene.domain.size
        self.young = young_modulus(self.material)
        # particles with a prescribed motion: a mesh piece without one is not solved
        dirichlet = [b.nodes for b in scene.boundaries if b.is_dirichlet]
        self._anchors = np.unique(np.concatenate(dirichlet)) if dirichlet else np.zeros(0, dtype=np.int64)
        # round-off floor of the residual (see pfemkit.fem.newton)
        self.force_floor = 1e-5 * max(self.material.bulk_modulus, self.material.shear_modulus) * self.length
        # a node within this distance of the tool outline counts as on it (bad elements, §2.2)
        self.on_tool_tolerance = 0.1 * self.scale.spacing

    # -- steps 1-3 --------------------------------------------------------------
    def build_mesh(self, particles):
        """The step's mesh over ``particles`` (detect, remesh, drop bad elements)."""
        if self.strategies is None:
            return MeshStep(self.initial_triangles)
        x = particles.x
        probe_points(x)
        t0 = clock.perf_counter()
        shape = self.strategies.boundary.detect(x, self.scale)
        t1 = clock.perf_counter()
        triangles = np.asarray(self.strategies.remesh.remesh(x, shape), dtype=np.int64).reshape(-1, 3)
        _check_triangles(triangles, len(particles), self.scene.strategy_names.get("remesh"))
        n_dropped = 0
        if self.tool is not None and len(triangles):
            bad = self.tool.overlapping_elements(x, triangles, self.on_tool_tolerance)
            n_dropped = int(bad.sum())
            triangles = triangles[~bad]
        triangles, n_detached = self._anchored(triangles, len(particles))
        t2 = clock.perf_counter()
        if len(triangles) == 0:
            raise StepFailed("the boundary detection left no element")
        return MeshStep(triangles, n_dropped, n_detached, {"detect": t1 - t0, "remesh": t2 - t1})

    def _anchored(self, triangles, n):
        """Keep the mesh's connected pieces that hold a prescribed particle.

        A piece the detection cut loose from every Dirichlet boundary (a chip
        fragment) has rigid-body modes and would make the tangent singular.
        Its particles become free for the step instead: kept, counted, not solved.
        """
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        if len(triangles) == 0 or not self._anchors.size:
            return triangles, 0
        rows = triangles[:, [0, 1, 2]].ravel()
        cols = triangles[:, [1, 2, 0]].ravel()
        graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
        _, label = connected_components(graph, directed=False)
        held = np.zeros(label.max() + 1, dtype=bool)
        anchors = self._anchors[self._anchors < n]
        used = np.zeros(n, dtype=bool)
        used[triangles] = True
        held[label[anchors[used[anchors]]]] = True
        keep = held[label[triangles[:, 0]]]
        n_detached = int((~keep).sum())
        if n_detached:
            log.warning("%d elements detached from every prescribed boundary; their particles are free", n_detached)
        return triangles[keep], n_detached

    # -- steps 4-6 ----------------------------------------------------------------
    def solve(self, particles, triangles, t0, t1):
        """Advance ``particles`` from ``t0`` to ``t1`` on ``triangles`` in one Newton solve, or raise."""
        start = clock.perf_counter()
        n = len(particles)
        active = np.unique(triangles)
        local = np.full(n, -1, dtype=np.int64)
        local[active] = np.arange(len(active))
        tri = local[triangles]
        x_n, X0 = particles.x[active], particles.X0[active]
        nodal_state = particles.state[active]
        bases = Bases.build(x_n, tri)
        element_cols = to_elements(tri, nodal_state)
        system = self.formulation.system(
            bases, self.material, MaterialState.from_columns(element_cols), nodal_Je=nodal_state[:, 4]
        )
        bc = BoundaryConditions(self.scene, X0, tri, local)
        dofs, values = bc.prescribed(t0, t1, x_n, X0)
        contact = None
        if self.contact is not None:
            candidates = self._contact_candidates(tri, x_n, values, particles.v[active] * (t1 - t0))
            contact = self.contact.begin_step(
                self.tool, x_n, candidates, spacing=self.scale.spacing, modulus=self.young
            )
        guess = None
        iterations, residuals, augmentations = 0, [], 0
        while True:
            problem = StepProblem(
                system,
                x_n,
                dofs,
                values,
                bc.dead_load(t1),
                bc.follower_loads(t1, tri),
                self.length,
                self.force_floor,
                contact,
            )
            if guess is None:
                start_guess = system.initial_guess(particles.pressure[active])
                extrapolated = self._extrapolated(start_guess, x_n, particles.v[active], t1 - t0)
                guess = newton.predict(
                    problem, start_guess, extrapolated, self.scene.solver.linear, project=self._out_of_tool(x_n)
                )
            result = newton.solve(problem, problem.start(guess), self.scene.solver)
            iterations += result.iterations
            residuals += result.residuals
            log.info(
                "t=%.6g..%.6g newton %s in %d iterations, |R|: %s",
                t0,
                t1,
                "converged" if result.converged else "FAILED",
                result.iterations,
                " ".join(f"{r:.2e}" for r in result.residuals),
            )
            if not result.converged:
                raise StepFailed(result.reason + _where(problem, result, x_n), iterations)
            if contact is None:
                break
            x_trial = x_n + result.z[: system.n_u].reshape(-1, 2)
            following = contact.augmented(x_trial)
            if following is None:
                break
            contact, guess, augmentations = following, result.z, augmentations + 1
        solved = clock.perf_counter()
        ev, z = result.evaluation, result.z
        n_u = system.n_u
        x1_local = x_n + z[:n_u].reshape(-1, 2)
        areas = bases.areas * ev.j
        increments = ev.state.to_columns() - element_cols
        state1 = particles.state.copy()
        state1[active] += increments_to_particles(tri, areas, increments, len(active))
        if ev.nodal_Je is not None:
            state1[active, 4] = ev.nodal_Je  # volume measured on the particles themselves: no transfer
        pressure1 = particles.pressure.copy()
        if ev.nodal_pressure is not None:
            pressure1[active] = ev.nodal_pressure
        elif self.formulation.has_pressure:
            pressure1[active] = z[n_u:]
        else:
            mean = np.trace(ev.stress, axis1=1, axis2=2)[:, None] / 3.0
            pressure1[active] = element_to_particles(tri, areas, mean, len(active))[:, 0]
        x1 = particles.x + particles.v * (t1 - t0)  # free particles keep their velocity
        x1[active] = x1_local
        if self.tool is not None and len(active) < n:
            free = np.setdiff1d(np.arange(n), active)
            x1[free] = self.tool.pushed_out(x1[free], clearance=0.01 * self.scale.spacing)
        reactions = bc.reactions(problem.residual(ev, z)[:n_u])
        tool_force = np.zeros(2)
        contact_particles, penetration = 0, 0.0
        if contact is not None:
            fc = problem.contact_force(z).reshape(-1, 2)
            tool_force = -fc.sum(axis=0)
            contact_particles = int(np.count_nonzero(np.any(fc != 0.0, axis=1)))
            penetration = contact.penetration(x1_local)
            limit = self.scene.solver.max_penetration * self.scale.spacing
            if penetration > limit:
                deepest = x1_local[np.argmin(self.tool.closest(x1_local).signed_distance)]
                raise StepFailed(
                    f"contact penetration {penetration:.3g} exceeds solver.max_penetration "
                    f"({limit:.3g}) at ({deepest[0]:.6g}, {deepest[1]:.6g})"
                )
        moved = particles.updated(x=x1, state=state1, pressure=pressure1)
        done = clock.perf_counter()
        return StepOutcome(
            moved,
            ev.stress,
            areas,
            bases.areas.copy(),
            ev.state.to_columns(),
            iterations,
            residuals,
            reactions,
            tool_force,
            contact_particles,
            penetration,
            augmentations,
            {"solve": solved - start, "transfer": done - solved},
        )

    def _contact_candidates(self, tri, x_n, prescribed, extrapolated):
        """Boundary particles that can reach the tool in this step (the broad phase of contact).

        A particle stays a candidate unless it is farther from the tool than
        two spacings plus twice the largest motion the step can impose (the
        prescribed increments) or continue (the last velocity), so the search
        in each Newton iteration covers the few particles near the tool.
        """
        nodes = np.unique(boundary_edges(tri))
        motion = max(float(np.max(np.abs(prescribed), initial=0.0)), float(np.max(np.abs(extrapolated), initial=0.0)))
        reach = 2.0 * self.scale.spacing + 2.0 * motion
        distance = self.tool.closest(x_n[nodes]).signed_distance if len(nodes) else np.zeros(0)
        return nodes[distance < reach]

    def _out_of_tool(self, x_n):
        """``z -> z`` with the displacement increments of particles inside the tool cut back to its outline."""
        if self.tool is None:
            return None

        def project(z):
            out = z.copy()
            x = x_n + z[: 2 * len(x_n)].reshape(-1, 2)
            out[: 2 * len(x_n)] = (self.tool.pushed_out(x) - x_n).ravel()
            return out

        return project

    def _extrapolated(self, start_guess, x_n, velocity, dt):
        """The increment at the particles' last velocity, kept out of the tool.

        In steady cutting consecutive steps are nearly alike, so this guess is
        often within a few Newton iterations of the solution; a particle that
        would cross the tool is put back on its outline, where the step's
        contact leaves it.
        """
        guess = start_guess.copy()
        x = x_n + velocity * dt
        if self.tool is not None:
            x = self.tool.pushed_out(x)
        guess[: len(x_n) * 2] = (x - x_n).ravel()
        return guess

    def advance(self, particles, triangles, t0, t1):
        """Advance over ``[t0, t1]`` in adaptive substeps (:func:`pfemkit.stepping.advance`)."""
        return stepping.advance(self.solve, particles, triangles, t0, t1, self.scene.solver)

    # -- step 7 -----------------------------------------------------------------------
    def refine(self, before, after, mesh, outcome):
        """Apply the refiner; return ``(particles, n_inserted, n_relocated, seconds)``."""
        refiner = self.strategies.refine if self.strategies is not None else None
        if refiner is None:
            return after, 0, 0, 0.0
        start = clock.perf_counter()
        view = StepMesh(
            points_start=before.x,
            points_end=after.x,
            triangles=mesh.triangles,
            areas_start=outcome.areas_start,
            areas_end=outcome.areas,
            element_state=outcome.element_state,
            boundary_nodes=np.unique(boundary_edges(mesh.triangles)),
            scale=self.scale,
            tool=self.tool,
        )
        refined = refiner.refine(after, view)
        name = self.scene.strategy_names.get("refine", "refiner")
        n = len(after)
        if not isinstance(refined, Particles) or len(refined) < n or not np.array_equal(refined.ids[:n], after.ids):
            raise PfemkitError(f"refiner {name} broke its contract: it must keep every particle, in order")
        if not np.all(np.isfinite(refined.x)):
            raise PfemkitError(f"refiner {name} returned non-finite particle positions")
        relocated = int(np.count_nonzero(np.any(refined.x[:n] != after.x, axis=1)))
        return refined, len(refined) - n, relocated, clock.perf_counter() - start


def _where(problem, result, x_n):
    """Where a failed solve is worst: the particle with the largest residual, if there is one."""
    if result.evaluation is None:
        return ""
    r = problem.residual(result.evaluation, result.z)
    r[problem.fixed] = 0.0
    force = np.linalg.norm(r[: problem.n_u].reshape(-1, 2), axis=1)
    if not np.any(np.isfinite(force)):
        return ""
    x = x_n[int(np.nanargmax(force))]
    return f"; largest residual at particle ({x[0]:.6g}, {x[1]:.6g})"


def _check_triangles(triangles, n, name):
    if len(triangles) and (triangles.min() < 0 or triangles.max() >= n):
        raise PfemkitError(f"remesher {name} returned node indices outside the particle cloud")


def simulate(scene, out=None, *, overwrite=False, resume=False, progress=None):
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
    if resume and out is None:
        raise PfemkitError("resume needs an output directory")
    out = prepare_output(out, overwrite or resume)
    sim = Simulation(scene)
    history = History()
    start = clock.perf_counter()
    particles = sim.particles
    triangles, stress = sim.initial_triangles, np.zeros((len(sim.initial_triangles), 3, 3))
    converged, message = True, "completed"
    steps, dt = scene.time.steps, scene.time.dt
    first_step, earlier_wall = 1, 0.0
    series = OutputSeries(out, scene) if (out and scene.output.vtk) else None
    if resume:
        saved = load_checkpoint(out)
        if saved.scene_hash != resume_hash(scene):
            raise PfemkitError(
                f"cannot resume in {out}: the scene differs from the checkpoint's beyond [solver] and [output]"
            )
        particles, triangles, stress, history = saved.particles, saved.triangles, saved.stress, saved.history
        first_step, earlier_wall = saved.step + 1, saved.wall_time
        if series:
            series.restore(saved.series)
        log.info("resuming after step %d of %d", saved.step, steps)
    elif out and os.path.exists(os.path.join(out, CHECKPOINT)):
        os.unlink(os.path.join(out, CHECKPOINT))  # an overwritten run's: never resume into it
    if out:  # the validated input beside the results: a run can be reproduced and recognised
        write_text(os.path.join(out, "scene.json"), json.dumps(scene.source, indent=2, sort_keys=True, default=str) + "\n")
    writer = HistoryWriter(os.path.join(out, "history.csv"), history) if out else None

    def checkpoint(step, wall_time):
        state = Checkpoint(
            step=step,
            scene_hash=resume_hash(scene),
            particles=particles,
            triangles=triangles,
            stress=stress,
            history=history,
            series=series.state() if series else {},
            wall_time=wall_time,
        )
        save_checkpoint(out, state)

    if out and not resume:
        checkpoint(0, 0.0)  # so that even a run stopped in its first step can be resumed
    log.info("strategies: %s", ", ".join(f"{k} = {v}" for k, v in scene.strategy_names.items()) or "none")
    try:
        for step in range(first_step, steps + 1):
            t0, t1 = (step - 1) * dt, step * dt
            step_start = clock.perf_counter()
            try:
                mesh = sim.build_mesh(particles)
                outcome, cutbacks = sim.advance(particles, mesh.triangles, t0, t1)
            except StepFailed as exc:
                converged, message = False, f"step {step} (t = {t1:.6g}) failed: {exc}"
                log.error(message)
                break
            velocity = (outcome.particles.x - particles.x) / (t1 - t0)
            moved = outcome.particles.updated(v=velocity)
            refined, n_inserted, n_relocated, t_refine = sim.refine(particles, moved, mesh, outcome)
            quality = min_angle(particles.x, mesh.triangles)
            # holes at the end of the step, in the mesh the VTK output shows
            holes = spurious_holes(moved.x, mesh.triangles, min_area=HOLE_MIN_AREA * sim.scale.spacing**2).count
            bad = _non_finite(refined, outcome)
            if bad:
                converged, message = False, f"step {step} (t = {t1:.6g}) produced non-finite {bad}; it was not written"
                log.error(message)
                break
            particles, triangles, stress = refined, mesh.triangles, outcome.stress
            output_start = clock.perf_counter()
            if series and (step % scene.output.every == 0 or step == steps):
                series.write(step, t1, particles, triangles, outcome, n_inserted)
            times = {**mesh.times, **outcome.times, "refine": t_refine, "output": clock.perf_counter() - output_start}
            row = history_row(
                scene, step, t1, t1 - t0, particles, mesh, outcome, cutbacks, quality, n_inserted, n_relocated, times,
                holes=holes,
            )
            now = clock.perf_counter()
            row["step_wall_time"], row["wall_time"] = now - step_start, earlier_wall + now - start
            history.append(row)
            if writer:
                writer.flush()
                checkpoint(step, row["wall_time"])
            if progress:
                progress(step, steps, t1, row)
    except BaseException as exc:  # interrupted or crashed: say so in the summary, keep the files
        converged = False
        if isinstance(exc, KeyboardInterrupt):
            message = f"interrupted ({exc})" if str(exc) else "interrupted"
        else:
            message = f"aborted: {type(exc).__name__}: {exc}"
        raise
    finally:
        wall = earlier_wall + clock.perf_counter() - start
        if out:
            write_summary(out, scene, history, particles, triangles, converged, message, wall)
    return SimulationResult(scene, history, particles, triangles, stress, converged, message, wall)


def _non_finite(particles, outcome):
    """What of a step's results is not finite (empty if all is): such a step is never recorded."""
    for name, value in (("positions", particles.x), ("material state", particles.state), ("stresses", outcome.stress)):
        if not np.all(np.isfinite(value)):
            return name
    return ""
