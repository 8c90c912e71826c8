"""A run's records: the output directory, the history rows, ``summary.json``, the scene hash."""

import json
import os

import numpy as np

from .. import __version__
from ..timing import STEP_PHASES
from .atomic import write_text


def history_row(
    scene, step, t, dt, particles, mesh, outcome, cutbacks, quality, n_inserted, n_relocated, times, holes=0,
    area_before=float("nan"), n_removed=0,
):  # fmt: skip
    """One ``history.csv`` row (the wall-time columns are filled in by the caller).

    ``quality`` is the mesh's smallest angle, ``holes`` its spurious holes,
    ``area_before`` the area of the previous step's mesh at the step's start
    (the account of the area: ``volume - area_before = area_remeshed -
    area_dropped - area_detached - area_hanging_dropped + area_moved +
    area_solve``).
    """
    # free: particles of the step's cloud (before refinement) that no element of its mesh uses
    n_free = len(particles) - n_inserted - len(np.unique(mesh.triangles))
    row = {
        "step": step,
        "time": t,
        "dt": dt,
        "n_particles": len(particles),
        "n_elements": len(mesh.triangles),
        "volume": float(np.sum(outcome.areas)),
        **_area_account(mesh, float(np.sum(outcome.areas)), area_before),
        "newton_iterations": outcome.iterations,
        "newton_failed": outcome.failed_iterations,
        "cutbacks": cutbacks,
        "substeps": outcome.substeps,
        "dt_min": float(f"{outcome.dt_min:.12g}"),
        "n_free_particles": int(n_free),
        "n_dropped_elements": mesh.n_dropped,
        "n_detached_elements": mesh.n_detached,
        "n_moved_onto_tool": mesh.n_moved,
        "n_hanging_dropped": mesh.n_hanging,
        "n_inserted": n_inserted,
        "n_relocated": n_relocated,
        "n_removed": n_removed,
        "min_angle": quality,
        "spurious_holes": int(holes),
        "tool_force_x": float(outcome.contact.tool_force[0]),
        "tool_force_y": float(outcome.contact.tool_force[1]),
        "contact_particles": outcome.contact.n_active,
        "max_penetration": outcome.contact.penetration,
        "augmentations": outcome.augmentations,
        "support_work": outcome.support_work,
        "plastic_work": outcome.plastic_work,
    }
    if scene.tool is not None and scene.tool.rake_angle is not None and scene.tool.depth_of_cut is not None:
        row.update(_chip_columns(scene, particles, mesh, outcome))  # a cutting tool, not a punch
    if outcome.heat is not None:
        row.update(_heat_columns(scene, particles, mesh, outcome))
        row["time_heat"] = float(times.get("heat", 0.0))
    for phase in STEP_PHASES:
        row[f"time_{phase}"] = float(times.get(phase, 0.0))
    row["step_wall_time"] = row["wall_time"] = 0.0
    for name, (rx, ry) in outcome.reactions.items():
        row[f"reaction_{name}_x"] = float(rx)
        row[f"reaction_{name}_y"] = float(ry)
    for probe in scene.probes:
        ux, uy = particles.displacement[probe.particle]
        row[f"probe_{probe.name}_ux"] = float(ux)
        row[f"probe_{probe.name}_uy"] = float(uy)
    return row


def _heat_columns(scene, particles, mesh, outcome) -> dict:
    """The thermal columns of a step: the end temperatures and the heat account of its conduction."""
    from ..thermal.conduction import lumped_weights

    used = np.unique(mesh.triangles)
    weights = lumped_weights(particles.x, mesh.triangles, len(particles))[used]
    T = particles.temperature
    heat = outcome.heat
    return {
        "temperature_max": float(np.max(T)),
        "temperature_mean": float(np.sum(weights * T[used]) / np.sum(weights)) if len(used) else float("nan"),
        "heat_generated": heat.generated,
        "heat_content_change": heat.content_change,
        "heat_convected": heat.convected,
        "heat_through_fixed": heat.through_fixed,
        "friction_work": heat.friction_work,
        "heat_to_tool": heat.heat_to_tool,
        "elastic_energy": heat.elastic_energy,
        "elastic_energy_start": heat.elastic_energy_start,
    }


def _steady_state(history, speed) -> dict:
    """The mean cutting force over the last quarter of the cut after contact, and whether it is steady."""
    from ..machining import steady_cut

    state = steady_cut(history["time"], history["tool_force_x"], speed)
    finite = lambda v: float(f"{v:.12g}") if np.isfinite(v) else None  # noqa: E731  (JSON has no nan)
    depth = float("nan")
    if "cut_depth" in history.columns and np.isfinite(state.window[0]):
        travel = speed * np.asarray(history["time"], dtype=float)
        inside = np.asarray(history["cut_depth"], dtype=float)[(travel > state.window[0]) & (travel <= state.window[1])]
        depth = float(np.mean(inside[np.isfinite(inside)])) if np.isfinite(inside).any() else depth
    return {
        "mean": finite(state.mean),
        "change_percent": finite(100.0 * state.change),
        "window_mm": [finite(state.window[0]), finite(state.window[1])],
        "steady": state.steady,
        "cut_depth_mm": finite(depth),
        "rule": "mean over the last quarter of the cut after first contact against the quarter before: steady if < 1 %",
    }


def _area_account(mesh, volume, area_before):
    """Where the step's change of area comes from: the remesh, the elements taken out, the solve."""
    meshed = mesh.area_meshed
    if not np.isfinite(meshed):  # no remeshing (a plain updated-Lagrangian run): the previous mesh is the step's
        meshed = area_before
    kept = meshed - mesh.area_dropped - mesh.area_detached - mesh.area_hanging + mesh.area_moved
    return {
        "area_remeshed": meshed - area_before,
        "area_dropped": mesh.area_dropped,
        "area_dropped_in_tool": mesh.area_dropped_in_tool,
        "area_detached": mesh.area_detached,
        "area_moved": mesh.area_moved,
        "area_hanging_dropped": mesh.area_hanging,
        "area_solve": volume - kept,
    }


def _chip_columns(scene, particles, mesh, outcome):
    """The machining measures of the step (:mod:`pfemkit.machining`), on the mesh the step solved on."""
    from ..machining import measure

    top = float(scene.domain.points[:, 1].max())  # the surface the tool's depth of cut is measured from
    m = measure(
        particles.x, mesh.triangles, outcome.contact.particle_forces, scene.tool, top=top, t0=scene.tool.depth_of_cut
    )
    return {
        "chip_thickness": m.thickness,
        "chip_thickness_ratio": m.ratio,
        "shear_angle": m.shear_angle,
        "contact_length": m.contact_length,
        "rake_friction_ratio": m.rake_friction_ratio,
        "cut_depth": m.cut_depth,
    }


def scene_hash(scene):
    """A digest of the validated scene input and the pfemkit version (identifies a run's inputs)."""
    import hashlib

    text = json.dumps(scene.source, sort_keys=True, default=str) + __version__
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def differing_keys(a, b, prefix="") -> list[str]:
    """The dotted key paths at which two scene dicts differ (arrays compared whole)."""
    out = []
    for key in sorted(set(a) | set(b), key=str):
        path = f"{prefix}{key}"
        x, y = a.get(key), b.get(key)
        if isinstance(x, dict) and isinstance(y, dict):
            out += differing_keys(x, y, f"{path}.")
        elif x != y:
            out.append(path)
    return out


def resume_hash(scene):
    """A digest of the scene without ``[solver]`` and ``[output]``: what a resumed run must share.

    When no load depends on the end time (:func:`extendable`), the step
    count and the end time are replaced by the step length, so that a run
    can be resumed with more steps of the same length (a finished run
    extended).
    """
    import hashlib

    source = {k: v for k, v in scene.source.items() if k not in ("solver", "output")}
    if extendable(scene):
        time = {k: v for k, v in source.get("time", {}).items() if k not in ("steps", "t_end")}
        source["time"] = {**time, "step_length": f"{scene.time.dt:.12g}"}
    text = json.dumps(source, sort_keys=True, default=str) + __version__
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def extendable(scene) -> bool:
    """Whether the scene's loads are the same whatever its end time (so more steps extend the run).

    The default ``time.amplitude`` ramps to 1 at ``t_end``: a boundary that
    follows it (any but a ``velocity`` one without its own amplitude) would
    be loaded differently with another end time.
    """
    if "amplitude" in scene.source.get("time", {}):
        return True
    own = {b.get("name"): "amplitude" in b for b in scene.source.get("boundary", []) if isinstance(b, dict)}
    return all(b.kind == "velocity" or own.get(b.name, False) for b in scene.boundaries)


STATUSES = ("running", "converged", "stopped", "interrupted", "aborted")
"""A run's ``status`` in ``summary.json``: still running (or killed), done, the solver stopped at its
smallest substep (a finished run whose message says where), interrupted (SIGINT, SIGTERM), aborted
(an error). Only ``converged`` and ``stopped`` runs are finished."""

FINISHED = ("converged", "stopped")


def iteration_statistics(per_step) -> dict:
    """Mean, median, 95th percentile and largest of Newton iterations per step (``{}`` for no step)."""
    counts = np.asarray(per_step, dtype=float)
    if counts.size == 0:
        return {}
    return {
        "mean": float(counts.mean()),
        "median": float(np.median(counts)),
        "p95": float(np.percentile(counts, 95)),
        "max": int(counts.max()),
    }


def summary_header(scene) -> dict:
    """The fields of ``summary.json`` that do not change during a run (computed once per run)."""
    from ..fem.linear import solver_name
    from ..machining import cutting_speed

    return {
        "scene": scene.name,
        "scene_hash": scene_hash(scene),
        "pfemkit_version": __version__,
        "material": scene.material.name,
        "formulation": scene.formulation.name,
        "steps_requested": scene.time.steps,
        "strategies": dict(scene.strategy_names),
        # every part with its options: what a reader of the run asks (pfemkit.io.results)
        "parts": {
            key: {"name": spec.name, "distribution": spec.distribution, "options": spec.options}
            for key, spec in {"material": scene.material, "formulation": scene.formulation, **scene.strategies}.items()
        },
        "linear_solver": solver_name(scene.solver.linear),
        "cutting_speed": cutting_speed(scene.source) if scene.tool is not None else None,
        **({} if scene.thermal is None else {"thermal": scene.source["thermal"]}),
    }


def write_summary(out, header, history, particles, triangles, status, message, wall):
    """Write ``summary.json`` atomically: ``header`` (:func:`summary_header`, and the columns' ``units``
    once the history has them) and the run's progress.

    ``status`` is one of :data:`STATUSES`. The work per call does not grow with the steps, except
    the Newton histogram, which is written once the run has ended.
    """
    summary = {
        **header,
        "steps_completed": len(history),
        "status": status,
        "converged": status == "converged",
        "message": message,
        "wall_time": wall,
        "n_particles": len(particles),
        "n_elements": int(len(triangles)),
        "final_time": float(history.rows[-1][history.columns.index("time")]) if len(history) else 0.0,
    }
    if status != "running":
        # per step, the iterations of attempts that were cut back included (each one is a factorisation)
        summary["newton_iterations"] = iteration_statistics(
            history["newton_iterations"] + history["newton_failed"] if len(history) else []
        )
        speed = header.get("cutting_speed")
        if speed and len(history) and "tool_force_x" in history.columns:
            summary["cutting_force"] = _steady_state(history, speed)
    write_text(os.path.join(out, "summary.json"), json.dumps(summary, indent=2) + "\n")
