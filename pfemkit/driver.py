"""The time loop: one updated-Lagrangian solve per step, particles carry the state.

Per step (the paper's Fig. 1 without remeshing, which arrives with the PFEM
strategies): build the mesh on the particles' current positions, interpolate
their state to the element centroids, solve the step with Newton (cutting the
step in halves when it fails), move the particles, and carry the centroid
state back to them by increments. Then record history and output.
"""

import json
import logging
import os
import time as clock
from dataclasses import dataclass

import numpy as np

from . import __version__
from .boundary import BoundaryConditions
from .errors import PfemkitError
from .fem import newton
from .fem.forms import Bases
from .fem.problem import StepProblem
from .io.atomic import write_text
from .io.history import History, HistoryWriter
from .io.vtk import PVDWriter
from .materials.state import MaterialState
from .particles import Particles
from .scene import load_scene
from .transfer import element_to_particles, increments_to_particles, to_elements

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class StepOutcome:
    """Result of advancing the particles over one (sub)step."""

    particles: Particles
    stress: np.ndarray  # element Cauchy stress (M, 3, 3)
    areas: np.ndarray  # element areas at the end of the step
    iterations: int
    residuals: list
    reactions: dict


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


class StepFailed(Exception):
    """A step could not be solved even with the smallest allowed substep."""


class Simulation:
    """The state machine behind :func:`simulate` (one instance per run)."""

    def __init__(self, scene):
        self.scene = scene
        self.material = scene.material
        self.formulation = scene.formulation
        self.triangles = scene.domain.triangles
        self.particles = Particles.at_rest(scene.domain.points)
        self.bc = BoundaryConditions(scene, self.particles.X0, self.triangles)
        self.length = scene.domain.size
        self.force_floor = 1e-5 * max(self.material.bulk_modulus, self.material.shear_modulus) * self.length

    # -- one solve ------------------------------------------------------------
    def solve(self, particles, t0, t1):
        """Advance ``particles`` from ``t0`` to ``t1`` in one Newton solve, or raise."""
        tri = self.triangles
        bases = Bases.build(particles.x, tri)
        element_cols = to_elements(tri, particles.state)
        system = self.formulation.system(
            bases, self.material, MaterialState.from_columns(element_cols), nodal_Je=particles.state[:, 4]
        )
        dofs, values = self.bc.prescribed(t0, t1, particles.x, particles.X0)
        problem = StepProblem(
            system,
            particles.x,
            dofs,
            values,
            self.bc.dead_load(t1),
            self.bc.follower_loads(t1, tri),
            self.length,
            self.force_floor,
        )
        result = newton.solve(problem, newton.predict(problem, system.initial_guess(particles.pressure)), self.scene.solver)
        log.info(
            "t=%.6g..%.6g newton %s in %d iterations, |R|: %s",
            t0,
            t1,
            "converged" if result.converged else "FAILED",
            result.iterations,
            " ".join(f"{r:.2e}" for r in result.residuals),
        )
        if not result.converged:
            raise StepFailed(result.reason)
        ev, z = result.evaluation, result.z
        n_u = system.n_u
        x1 = particles.x + z[:n_u].reshape(-1, 2)
        areas = bases.areas * ev.j
        increments = ev.state.to_columns() - element_cols
        state1 = particles.state + increments_to_particles(tri, areas, increments, len(particles))
        if ev.nodal_Je is not None:
            state1[:, 4] = ev.nodal_Je  # volume measured on the particles themselves: no transfer
        if ev.nodal_pressure is not None:
            pressure1 = ev.nodal_pressure.copy()
        elif self.formulation.has_pressure:
            pressure1 = z[n_u:].copy()
        else:
            mean = np.trace(ev.stress, axis1=1, axis2=2)[:, None] / 3.0
            pressure1 = element_to_particles(tri, areas, mean, len(particles))[:, 0]
        reactions = self.bc.reactions(problem.residual(ev, z)[:n_u])
        moved = particles.updated(x=x1, state=state1, pressure=pressure1)
        return StepOutcome(moved, ev.stress, areas, result.iterations, result.residuals, reactions)

    def advance(self, particles, t0, t1, depth=0):
        """Advance over ``[t0, t1]``, halving the step on failure; return ``(outcome, cutbacks)``."""
        try:
            return self.solve(particles, t0, t1), 0
        except StepFailed as exc:
            if depth >= self.scene.solver.max_cutbacks:
                raise StepFailed(
                    f"{exc} in substep t = {t0:.6g} .. {t1:.6g} (after {depth} cutbacks)"
                ) from None
            log.warning("t=%.6g: %s; cutting the step in half", t0, exc)
        mid = 0.5 * (t0 + t1)
        first, c1 = self.advance(particles, t0, mid, depth + 1)
        second, c2 = self.advance(first.particles, mid, t1, depth + 1)
        return (
            StepOutcome(
                second.particles,
                second.stress,
                second.areas,
                first.iterations + second.iterations,
                first.residuals + second.residuals,
                second.reactions,
            ),
            1 + c1 + c2,
        )


def _point_data(particles, triangles, stress, areas):
    s = stress
    nodal = element_to_particles(
        triangles, areas, np.column_stack([s[:, 0, 0], s[:, 1, 1], s[:, 0, 1], s[:, 2, 2], von_mises(s)]), len(particles)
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


def _prepare_output(out, overwrite):
    if out is None:
        return None
    out = os.fspath(out)
    if os.path.exists(out) and not os.path.isdir(out):
        raise PfemkitError(f"output path {out} exists and is not a directory")
    if os.path.isdir(out) and os.listdir(out) and not overwrite:
        raise PfemkitError(f"output directory {out} is not empty; pass --overwrite to replace its results")
    os.makedirs(out, exist_ok=True)
    return out


def simulate(scene, out=None, *, overwrite=False, progress=None):
    """Run ``scene`` (a path, a dict or a :class:`~pfemkit.scene.Scene`).

    With ``out`` a directory, write ``history.csv``, ``summary.json`` and the
    VTK series there. ``progress(step, steps, time, row)`` is called after
    every step. Returns a :class:`SimulationResult`; a solver failure ends the
    run early with ``converged = False`` and everything up to that step kept.
    """
    scene = load_scene(scene)
    out = _prepare_output(out, overwrite)
    sim = Simulation(scene)
    history = History()
    start = clock.perf_counter()
    particles, stress, areas = sim.particles, np.zeros((len(sim.triangles), 3, 3)), None
    converged, message = True, "completed"
    steps, dt = scene.time.steps, scene.time.dt
    pvd = PVDWriter(out, scene.name) if (out and scene.output.vtk) else None
    writer = HistoryWriter(os.path.join(out, "history.csv"), history) if out else None
    try:
        for step in range(1, steps + 1):
            t0, t1 = (step - 1) * dt, step * dt
            step_start = clock.perf_counter()
            try:
                outcome, cutbacks = sim.advance(particles, t0, t1)
            except StepFailed as exc:
                converged, message = False, f"step {step} (t = {t1:.6g}) failed: {exc}"
                log.error(message)
                break
            velocity = (outcome.particles.x - particles.x) / (t1 - t0)
            particles = outcome.particles.updated(v=velocity)
            stress, areas = outcome.stress, outcome.areas
            row = _history_row(scene, sim, step, t1, t1 - t0, particles, outcome, cutbacks, start, step_start)
            history.append(row)
            if writer:
                writer.flush()
            if pvd and (step % scene.output.every == 0 or step == steps):
                alpha_e = to_elements(sim.triangles, particles.state)[:, 5]
                pvd.write(
                    step,
                    t1,
                    particles.x,
                    sim.triangles,
                    _point_data(particles, sim.triangles, stress, areas),
                    _cell_data(stress, alpha_e),
                )
            if progress:
                progress(step, steps, t1, row)
    except BaseException as exc:  # interrupted or crashed: say so in the summary, keep the files
        converged = False
        message = "interrupted" if isinstance(exc, KeyboardInterrupt) else f"aborted: {type(exc).__name__}: {exc}"
        raise
    finally:
        wall = clock.perf_counter() - start
        if out:
            _write_summary(out, scene, history, particles, sim, converged, message, wall)
    return SimulationResult(scene, history, particles, sim.triangles, stress, converged, message, wall)


def _history_row(scene, sim, step, t, dt, particles, outcome, cutbacks, start, step_start):
    now = clock.perf_counter()
    row = {
        "step": step,
        "time": t,
        "dt": dt,
        "n_particles": len(particles),
        "n_elements": len(sim.triangles),
        "volume": float(np.sum(outcome.areas)),
        "newton_iterations": outcome.iterations,
        "cutbacks": cutbacks,
        "step_wall_time": now - step_start,
        "wall_time": now - start,
    }
    for name, (rx, ry) in outcome.reactions.items():
        row[f"reaction_{name}_x"] = float(rx)
        row[f"reaction_{name}_y"] = float(ry)
    for probe in scene.probes:
        ux, uy = particles.displacement[probe.particle]
        row[f"probe_{probe.name}_ux"] = float(ux)
        row[f"probe_{probe.name}_uy"] = float(uy)
    return row


def _write_summary(out, scene, history, particles, sim, converged, message, wall):
    summary = {
        "scene": scene.name,
        "pfemkit_version": __version__,
        "material": scene.material.name,
        "formulation": scene.formulation.name,
        "steps_requested": scene.time.steps,
        "steps_completed": len(history),
        "converged": converged,
        "message": message,
        "wall_time": wall,
        "n_particles": len(particles),
        "n_elements": int(len(sim.triangles)),
        "final_time": float(history["time"][-1]) if len(history) else 0.0,
    }
    write_text(os.path.join(out, "summary.json"), json.dumps(summary, indent=2) + "\n")
