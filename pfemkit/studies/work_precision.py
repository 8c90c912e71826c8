"""``pfemkit study``: error against run time over a family of spacings, PFEM and A-PFEM, on Dask.

Each run of the family is one Dask task: a :class:`~distributed.LocalCluster`
on this machine by default, or an existing cluster given by its scheduler
address. A task runs its scene into ``<out>/runs/<scene hash>`` unless a
finished run of the same hash is already there (the cache), and returns
the figures the study needs. A failed run is a row with its message; it
does not stop the others.

Per variant with three or more finished runs, ``convergence.json`` gives
the observed order, the Richardson-extrapolated value and the grid
convergence index (:mod:`pfemkit.studies.convergence`) of the steady
cutting and thrust forces, chip thickness and shear angle. Errors are
measured

* for the mean steady cutting force (the last half of the cut): against the
  extrapolated value of the variant whose force converges monotonically,
  at a plausible order, with the smallest index, or, when none does, against the finest run of
  the PFEM variant (or of the only variant given); the reference says which;
* for σxx at fixed sample points around the cutting edge (in the tool's
  frame, which is fixed): against the finest run of that variant, RMS over
  the points relative to the reference's RMS.
"""

import json
import logging
import os
from dataclasses import dataclass

import numpy as np

from ..mesh.interpolation import p1_interpolate
from .cluster import check_cluster, client_for
from .reference import add_errors, convergence, unequal_cut_depths, unsteady_runs

log = logging.getLogger(__name__)

VARIANTS = {
    "pfem": "none",
    "apfem": "gauss-point",
    # the edge at a quarter of the cloud's element size, so the edge is refined with the spacing
    "adaptive": {"kind": "size-field", "edge_fraction": 0.25},
}
"""The study's variants: the refiner each sets (a scene that already uses that kind keeps its options)."""


@dataclass(frozen=True)
class StudyRun:
    """One member of the family: which variant, which value, and its scene dict."""

    variant: str
    value: float
    source: dict


def family(scene_path, key, values, variants):
    """The scene dicts of the study: every value of ``key`` for every variant.

    ``scene_path`` is a scene file, dict or Scene.
    """
    from ..scene import load_scene

    scene = load_scene(scene_path)
    base = scene.source  # the input the members are derived from
    current = scene.strategies.get("refine")
    current_kind = current.name if current is not None else None
    runs = []
    for variant in variants:
        if variant not in VARIANTS:
            from ..errors import PfemkitError

            raise PfemkitError(f"unknown variant {variant!r}; allowed: {', '.join(VARIANTS)}")
        for value in values:
            data = json.loads(json.dumps(base))
            strategies = data.setdefault("strategies", {})
            wanted = VARIANTS[variant]
            if current_kind != (wanted["kind"] if isinstance(wanted, dict) else wanted):
                strategies["refine"] = json.loads(json.dumps(wanted))
            node = data
            parts = key.split(".")
            for part in parts[:-1]:
                node = node.setdefault(part, {})
            node[parts[-1]] = value
            data["name"] = f"{data['name']}-{variant}-{value:g}".replace(".", "p")
            runs.append(StudyRun(variant, float(value), data))
    return runs


def sample_points(tool_vertices):
    """Six points around the cutting edge: ahead of it, above and below the cut line."""
    low = tool_vertices[np.argmin(tool_vertices[:, 1])]
    return np.array([[low[0] - dx, low[1] + dy] for dx in (0.3, 0.6, 0.9) for dy in (-0.15, 0.15)])


def interpolate(points, triangles, values, queries):
    """P1 interpolation of nodal ``values`` at ``queries``; ``nan`` outside the mesh (:mod:`pfemkit.mesh.interpolation`)."""
    return p1_interpolate(points, triangles, values, queries, outside="nan")


def run_member(source, directory, rerun=False):
    """Run (or reuse) one scene into ``directory``; return the study's figures as a dict.

    Executed on a Dask worker: it only takes and returns plain data.
    """
    from ..io.records import scene_hash
    from ..io.results import RunRecord, finished_run, resumable_run
    from ..loop import simulate
    from ..scene import load_scene
    from .compare import steady_window

    row = {"directory": directory, "converged": False, "message": "", "reused": False, "resumed": False}
    try:
        scene = load_scene(source)
        row["scene_hash"] = scene_hash(scene)
        if not rerun and finished_run(directory, row["scene_hash"]):
            row["reused"] = True
        else:
            # a member interrupted with the study (Ctrl-C, a lost worker) goes on from its checkpoint
            row["resumed"] = not rerun and resumable_run(directory, scene)
            simulate(scene, directory, overwrite=True, resume=row["resumed"])
        run = RunRecord.read(directory)
        h = run.history
        window = steady_window(h)
        steady = h["time"] >= window.start
        last = run.frame(-1)
        queries = sample_points(run.tool_outline())
        row.update(
            converged=bool(run.summary["converged"]),
            message=run.summary["message"],
            n_particles=int(h["n_particles"][0]),
            n_particles_final=int(h["n_particles"][-1]),
            wall_time=float(run.summary["wall_time"]),
            cutting_force=float(h["tool_force_x"][steady].mean()),
            thrust_force=float(h["tool_force_y"][steady].mean()),
            **{name: _finite_mean(h, name, steady) for name in ("chip_thickness", "shear_angle", "cut_depth")},
            nominal_depth=float("nan")
            if scene.tool is None or scene.tool.depth_of_cut is None
            else scene.tool.depth_of_cut,
            **_steadiness(run.summary),
        )
        row.update(
            specific_cutting_force=row["cutting_force"] / row["cut_depth"] if row["cut_depth"] > 0 else float("nan"),
            sigma_xx=interpolate(last.points, last.triangles, last.point_data["sigma_xx"], queries).tolist(),
        )
    except Exception as exc:  # a failed run is reported, not raised: the study goes on
        row["message"] = f"{type(exc).__name__}: {exc}"
    return row


def _steadiness(summary) -> dict:
    """Whether the run's cutting force was steady (``summary.json``: the last quarter of the cut against the one before)."""
    state = summary.get("cutting_force") or {}
    change = state.get("change_percent")
    return {
        "steady": bool(state.get("steady", False)),
        "steady_change_percent": float("nan") if change is None else float(change),
    }


def _finite_mean(history, column, rows):
    """The mean of a history column over ``rows`` where it is defined (nan without one)."""
    if column not in history.columns:
        return float("nan")
    values = np.asarray(history[column][rows], dtype=float)
    return float(values[np.isfinite(values)].mean()) if np.isfinite(values).any() else float("nan")


def execute(members, out, *, scheduler=None, workers=None, rerun=False):
    """Run the members on Dask; returns the rows in the members' order (``rerun``: reuse no cached run)."""
    try:
        import distributed  # noqa: F401
    except ImportError as exc:
        from ..errors import PfemkitError

        raise PfemkitError("the study needs Dask distributed: pip install 'pfemkit[study]'") from exc
    from ..io.records import scene_hash
    from ..scene import load_scene

    os.makedirs(os.path.join(out, "runs"), exist_ok=True)
    dirs = [os.path.join(out, "runs", _run_key(m.source, scene_hash, load_scene)) for m in members]
    client, cluster = client_for(scheduler, workers, len(members))
    try:
        futures = [client.submit(run_member, m.source, d, rerun, pure=False) for m, d in zip(members, dirs)]
        rows = []
        for member, directory, future in zip(members, dirs, futures):
            try:
                row = future.result()
            except Exception as exc:  # the worker itself died
                row = {"directory": directory, "converged": False, "message": f"{type(exc).__name__}: {exc}"}
            rows.append({"variant": member.variant, "value": member.value, "scene": member.source["name"], **row})
            log.info("study: %s %g done (%s)", member.variant, member.value, row.get("message"))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return rows


def _run_key(source, scene_hash, load_scene):
    """The cache directory name of a member: its scene hash (an invalid scene still gets one)."""
    import hashlib

    from ..errors import PfemkitError

    try:
        return scene_hash(load_scene(source))
    except PfemkitError:  # reported by the task itself
        return "invalid-" + hashlib.sha256(json.dumps(source, sort_keys=True).encode()).hexdigest()[:12]


def write_study(rows, ref, out, key, grids=None):
    """``study.csv``, ``convergence.json`` and the work-precision PNG."""
    import csv

    cols = ["variant", key, "n_particles", "n_particles_final", "wall_time", "cutting_force", "thrust_force",
            "chip_thickness", "shear_angle", "cut_depth", "specific_cutting_force", "steady", "steady_change_percent", "force_error", "sigma_error", "converged", "reused", "resumed", "message",
            "directory"]  # fmt: skip
    import io

    from ..io.atomic import write_text

    buffer = io.StringIO()
    w = csv.writer(buffer, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([r.get("value") if c == key else r.get(c, "") for c in cols])
    write_text(os.path.join(out, "study.csv"), buffer.getvalue())
    grids = convergence(rows) if grids is None else grids
    report = {
        "key": key,
        "reference": None
        if ref is None
        else {k: ref[k] for k in ("variant", "value", "cutting_force", "force_reference")},
        "variants": {v: {q: g.as_dict() for q, g in per.items()} for v, per in grids.items()},
    }
    write_text(os.path.join(out, "convergence.json"), json.dumps(report, indent=1, allow_nan=False) + "\n")
    from ..plots.work_precision import draw_work_precision

    draw_work_precision(rows, ref, key, os.path.join(out, "work_precision.png"))


@dataclass(frozen=True)
class Study:
    """What :func:`study` returns: one row per member, the reference row, and where the files are."""

    rows: list  # per member: variant, value, converged, wall_time, force, errors, ...
    reference: dict | None  # the member the errors are measured against
    table: str  # path of study.csv
    figure: str  # path of work_precision.png
    convergence: dict | None = None  # {variant: {quantity: GridConvergence}}, also in convergence.json

    def __iter__(self):  # ``rows, reference = study(...)`` as before
        return iter((self.rows, self.reference))


def study(
    scene, key, values, variants=("pfem", "apfem"), out="study", *, scheduler=None, workers=None, rerun=False
) -> Study:
    """Run the family of ``scene`` over ``values`` of ``key`` for each variant, on Dask; write and return it.

    ``scene`` is a scene file, dict or Scene; ``key`` a key path such as
    ``"domain.spacing"``; ``variants`` any of ``"pfem"`` and ``"apfem"``.
    Members run in ``out/runs/<scene hash>`` (finished ones are reused
    unless ``rerun``), on a LocalCluster of ``workers`` or the cluster at
    ``scheduler``. Writes ``study.csv``, ``convergence.json`` and ``work_precision.png``::

        s = pfemkit.study("examples/cutting_pfem_alpha1.toml", "domain.spacing", [0.15, 0.1], out="out/study")
        [(r["variant"], r["value"], r["force_error"]) for r in s.rows]
    """
    from ..plots.backend import require_matplotlib

    require_matplotlib()
    check_cluster(scheduler, workers)
    members = family(scene, key, values, variants)
    rows = execute(members, out, scheduler=scheduler, workers=workers, rerun=rerun)
    unequal = unequal_cut_depths(rows)
    if unequal:
        log.warning("study: %s", unequal)
    rising = unsteady_runs(rows)
    if rising:
        log.warning("study: %s", rising)
    grids = convergence(rows)
    ref = add_errors(rows, grids)
    write_study(rows, ref, out, key, grids)
    return Study(rows, ref, os.path.join(out, "study.csv"), os.path.join(out, "work_precision.png"), grids)
