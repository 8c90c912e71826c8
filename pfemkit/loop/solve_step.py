"""Step 4 of the loop: one (sub)step's nonlinear solve with contact against the tool.

The solve runs on the particles that belong to an element. Its start is a
predictor (:func:`pfemkit.fem.newton.predict`) from the particles' last
velocity, kept out of the tool; Newton then solves the step, as many times
as the contact model asks (:meth:`~pfemkit.strategies.ContactStep.converge`).
Steps 5 and 6 (move the particles, carry the state) follow in
:mod:`pfemkit.loop.update`.
"""

from __future__ import annotations

import logging
import time as clock
from dataclasses import dataclass, replace

import numpy as np

from ..energy import elastic_energy, element_plastic_work, support_work
from ..errors import StepFailed
from ..fem import newton
from ..fem.forms import Bases
from ..fem.problem import StepProblem
from ..materials.state import MaterialState
from ..mesh.topology import boundary_nodes
from ..particles import Particles
from ..strategies.base import ContactReport
from ..timing import phase
from ..transfer import state_to_elements
from .conditions import BoundaryConditions
from .heat_step import HeatAccount, heat_step
from .parts import Parts
from .update import moved_particles

log = logging.getLogger(__name__)

NO_CONTACT = ContactReport(tool_force=np.zeros(2), n_active=0, penetration=0.0)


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
    contact: ContactReport
    augmentations: int
    times: dict
    substeps: int = 1
    dt_min: float = 0.0  # the shortest substep (0: the whole step)
    failed_iterations: int = 0  # Newton iterations of attempts that were cut back
    plastic_work: float = 0.0  # N mm / mm over the (sub)step (pfemkit.energy)
    support_work: float = 0.0  # N mm / mm over the (sub)step
    heat: HeatAccount | None = None  # a thermal run's conduction over the (sub)step


def solve_step(
    parts: Parts, particles: Particles, triangles: np.ndarray, t0: float, t1: float, *, classical: bool = False
) -> StepOutcome:
    """Advance ``particles`` from ``t0`` to ``t1`` on ``triangles``, or raise :class:`StepFailed`.

    ``classical`` solves with the classical Newton of :func:`pfemkit.fem.newton.solve` (the substep
    controller's second attempt at a substep, :mod:`pfemkit.loop.substeps`).
    """
    start = clock.perf_counter()
    scene = parts.scene
    active = np.unique(triangles)
    local = np.full(len(particles), -1, dtype=np.int64)
    local[active] = np.arange(len(active))
    tri = local[triangles]
    x_n, X0 = particles.x[active], particles.X0[active]
    nodal_state = particles.state[active]
    bases = Bases.build(x_n, tri)
    element_cols = state_to_elements(tri, nodal_state)
    material = _step_material(parts, particles, active, tri, t1 - t0)
    system = parts.formulation.system(
        bases, material, MaterialState.from_columns(element_cols), nodal_Je=nodal_state[:, 4]
    )
    bc = BoundaryConditions(scene, X0, tri, local)
    dofs, values = bc.prescribed(t0, t1, x_n, X0)
    velocity, dt = particles.v[active], t1 - t0
    loads = (bc.dead_load(t1), bc.follower_loads(t1, tri))
    tally = {"iterations": 0, "residuals": []}

    def solve_with(contact, previous):
        problem = StepProblem(system, x_n, dofs, values, *loads, scene.domain.size, parts.force_floor, contact)
        if previous is not None:  # a repeated solve (updated contact multipliers) starts where the last ended
            guess = previous[1].z
        else:
            start_guess = system.initial_guess(particles.pressure[active])
            extrapolated = _extrapolated(parts, start_guess, x_n, velocity, dt)
            guess = newton.predict(
                problem,
                start_guess,
                extrapolated,
                scene.solver.linear,
                project=_out_of_tool(parts, x_n),
                classical=classical,
            )
        result = newton.solve(problem, problem.start(guess), scene.solver, classical=classical)
        tally["iterations"] += result.iterations
        tally["residuals"] += result.residuals
        log.info(
            "t=%.6g..%.6g newton %s in %d iterations, |R|: %s",
            t0, t1, "converged" if result.converged else "FAILED", result.iterations,
            " ".join(f"{r:.2e}" for r in result.residuals),
        )  # fmt: skip
        if not result.converged:
            worst = _worst(problem, result)
            where = (
                "" if worst is None else f"; largest residual at particle ({x_n[worst, 0]:.6g}, {x_n[worst, 1]:.6g})"
            )
            raise StepFailed(
                result.reason + where, tally["iterations"], particle=None if worst is None else int(active[worst])
            )
        return (problem, result), x_n + result.z[: system.n_u].reshape(-1, 2)

    if parts.contact is None:
        contact, rounds = None, [solve_with(None, None)[0]]
    else:
        motion = max(float(np.max(np.abs(values), initial=0.0)), float(np.max(np.abs(velocity * dt), initial=0.0)))
        contact = parts.contact.begin_step(
            parts.tool, x_n, boundary_nodes(tri), motion=motion, scale=parts.scale, modulus=parts.young
        )
        contact, rounds = contact.converge(solve_with)
    problem, result = rounds[-1]
    solved = clock.perf_counter()
    ev, z = result.evaluation, result.z
    x1_local = x_n + z[: system.n_u].reshape(-1, 2)
    report = NO_CONTACT
    if contact is not None:
        with phase("contact"):
            report = contact.finish(x1_local)
    local_report = report  # its per-particle forces on the solve's particles (the heat step reads them)
    if contact is not None:
        report = _on_all_particles(report, active, len(particles))
    moved = moved_particles(parts, particles, active, tri, bases, element_cols, ev, z, x1_local, dt)
    residual = problem.residual(ev, z)
    end_cols = ev.state.to_columns()
    work_e = element_plastic_work(material, element_cols[:, 5], end_cols[:, 5], bases.areas * ev.j / end_cols[:, 4])
    heat = None
    if parts.scene.thermal is not None:
        with phase("heat"):
            volumes = (bases.areas / element_cols[:, 4], bases.areas * ev.j / end_cols[:, 4])
            pressures = (particles.pressure[active], moved.pressure[active])
            stored = stored_energies(parts, system, material, tri, (element_cols, end_cols), volumes, pressures)
            moved, heat = heat_step(
                parts, moved, active, local, tri, (x_n, x1_local), local_report, work_e, stored, dt
            )  # fmt: skip
    supports = support_work(residual[problem.fixed], problem.fixed_values)
    done = clock.perf_counter()
    return StepOutcome(
        moved,
        ev.stress,
        bases.areas * ev.j,
        bases.areas.copy(),
        end_cols,
        tally["iterations"],
        tally["residuals"],
        bc.reactions(residual[: system.n_u]),
        report,
        len(rounds) - 1,
        {"solve": solved - start, "transfer": done - solved},
        plastic_work=float(np.sum(work_e)),
        support_work=supports,
        heat=heat,
    )


def _step_material(parts: Parts, particles: Particles, active, tri, dt):
    """The material of this (sub)step: a rate- or temperature-dependent one learns ``dt`` and the temperature.

    The temperature of an element is the mean of its particles' at the step's
    start (the isothermal split: docs/thermal.md); without ``[thermal]`` it is
    the material's own (room) temperature.
    """
    at_step = getattr(parts.material, "at_step", None)
    if at_step is None:
        return parts.material
    temperature = None
    if particles.temperature is not None:
        temperature = particles.temperature[active][tri].mean(axis=1)
    return at_step(dt=dt, temperature=temperature)


def stored_energies(parts: Parts, system, material, tri, columns, volumes, pressures) -> tuple[float, float]:
    """The elastic energy stored at a (sub)step's start and end, on its mesh (:func:`pfemkit.energy.elastic_energy`).

    ``columns``, ``volumes`` and ``pressures`` are the element states, their
    reference volumes and the particles' pressures at the start and the end.
    The volumetric part is the formulation's: mixed u-p's own functional
    (:meth:`~pfemkit.fem.mixed_up.MixedUPSystem.volumetric_energy`); for the
    nodal pressure formulation, whose volume lives on the particles,
    ``U(J(p))`` at the elements' corners (also for a formulation with a
    pressure field but no functional of its own); otherwise (the displacement
    formulation, whose particle pressure is a smoothed element stress) ``U``
    of each element's own ``Je``.
    """
    own = getattr(system, "volumetric_energy", None)
    formulation = parts.formulation  # a plugin's with a pressure but no functional of its own: U(J(p)) too
    from_pressure = formulation.has_pressure or getattr(formulation, "nodal_volume", False)
    energies = []
    for cols, volume, pressure in zip(columns, volumes, pressures, strict=True):
        if own is not None:
            energies.append(elastic_energy(material, cols, volume, volumetric=own(pressure, cols[:, 4], volume)))
        else:
            energies.append(
                elastic_energy(material, cols, volume, corner_pressure=pressure[tri] if from_pressure else None)
            )
    return energies[0], energies[1]


def _on_all_particles(report: ContactReport, active: np.ndarray, n: int) -> ContactReport:
    """``report`` with its per-particle forces on the whole cloud (zero off the step's mesh)."""
    local = report.particle_forces
    if local is None or np.shape(local) != (len(active), 2):
        return replace(report, particle_forces=None)  # a plugin's report without them
    forces = np.zeros((n, 2))
    forces[active] = local
    return replace(report, particle_forces=forces)


def _out_of_tool(parts: Parts, x_n: np.ndarray):
    """``z -> z`` with the displacement increments of particles inside the tool cut back to its outline."""
    if parts.tool is None:
        return None

    def project(z):
        out = z.copy()
        x = x_n + z[: 2 * len(x_n)].reshape(-1, 2)
        out[: 2 * len(x_n)] = (parts.tool.pushed_out(x) - x_n).ravel()
        return out

    return project


def _extrapolated(
    parts: Parts, start_guess: np.ndarray, x_n: np.ndarray, velocity: np.ndarray, dt: float
) -> np.ndarray:
    """The increment at the particles' last velocity, kept out of the tool.

    In steady cutting consecutive steps are nearly alike, so this guess is
    often within a few Newton iterations of the solution. A particle that
    would cross the tool is put back on its outline, where the step's
    contact leaves it. One that the tool already presses at the start is
    held at that depth under the outline, wherever its velocity would take it
    (:meth:`~pfemkit.tool.RigidTool.held_at_depth`): its contact is taken to
    persist with the penalty force it carries. Put on the outline it would
    carry none, and the guess's residual would hold the whole contact force at
    each such particle (docs/formulation.md, "Predictor").
    """
    guess = start_guess.copy()
    x = x_n + velocity * dt
    if parts.tool is not None:
        depth = np.maximum(-parts.tool.contact_closest(x_n)[0].signed_distance, 0.0)
        x = parts.tool.held_at_depth(x, depth)
    guess[: len(x_n) * 2] = (x - x_n).ravel()
    return guess


def _worst(problem: StepProblem, result) -> int | None:
    """Where a failed solve is worst: the (local) particle with the largest residual, if there is one."""
    if result.evaluation is None:
        return None
    r = problem.residual(result.evaluation, result.z)
    r[problem.fixed] = 0.0
    force = np.linalg.norm(r[: problem.n_u].reshape(-1, 2), axis=1)
    if not np.any(np.isfinite(force)):
        return None
    return int(np.nanargmax(force))
