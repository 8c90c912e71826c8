"""``pfemkit compare``: the paper's §4 comparison of PFEM and A-PFEM runs.

Runs each scene (or reuses a finished run of the same scene hash), then
writes the comparison table (``comparison.csv``, ``comparison.md``) and the
figures: mesh pictures with σxx at chosen steps (Figs. 5 and 6), volume
against step (Fig. 7), σxx side by side (Fig. 8), cutting force against
step and computation time (Fig. 9).
"""

import csv
import logging
import os
from dataclasses import dataclass

import numpy as np

from ..io.results import RunRecord, finished_run, resumable_run
from .defects import poor_element_share, roughness

log = logging.getLogger(__name__)

POOR_ANGLE = 20.0


@dataclass(frozen=True)
class Window:
    """The steady-state window of a run, in time."""

    start: float
    end: float


def variant_of(strategies):
    """``("A-PFEM" | "PFEM" | "FEM", boundary detector name)`` of a run's strategies.

    ``strategies`` maps strategy keys to :class:`~pfemkit.plugins.PartSpec`
    (a scene's ``strategies``, or :func:`recorded_parts` of a run).

    A run with one of pfemkit's extensions of the paper (the refiner's
    ``at_tool``, the alpha shape's ``fill_cavities``) is ``"A-PFEM, extended"``
    or ``"PFEM, extended"``: the paper's claims are checked on its own method only.
    """
    boundary, refine = strategies.get("boundary"), strategies.get("refine")
    if boundary is None:
        return "FEM", "-"
    variant = "A-PFEM" if refine is not None and refine.name == "gauss-point" else "PFEM"
    if (refine is not None and refine.option("at_tool")) or boundary.option("fill_cavities"):
        variant += ", extended"
    return variant, boundary.name


def recorded_parts(run):
    """``{strategy key: PartSpec}`` of the strategies a finished run used, from its ``summary.json``."""
    from ..plugins import PartSpec

    recorded = run.summary.get("parts", {})
    return {
        key: PartSpec(key, d["name"], d.get("options", {}), key, d.get("distribution", ""))
        for key, d in recorded.items()
        if key not in ("material", "formulation")
    }


def steady_window(history, share=0.5):
    """The last ``share`` of the time after first contact (tool force above 1 % of its peak)."""
    t, f = history["time"], history["tool_force_x"]
    if not np.any(f > 0):
        return Window(float(t[-1]), float(t[-1]))
    contact = float(t[np.argmax(f > 0.01 * f.max())])
    return Window(contact + (1.0 - share) * (float(t[-1]) - contact), float(t[-1]))


def mean_edge_length(frame):
    """Mean edge length of a frame's mesh."""
    p = frame.points[frame.triangles]
    return float(np.mean(np.linalg.norm(p - np.roll(p, -1, axis=1), axis=2)))


def free_surface_mask(frame, tool, spacing):
    """Particles *not* on the free surface above the cutting edge (excluded from the roughness)."""
    x = frame.points
    if tool is None:
        return np.zeros(len(x), dtype=bool)
    from ..tool import RigidTool

    outline = RigidTool(tool, rake_angle=None, clearance_angle=None, edge_radius=0.0, depth_of_cut=None)
    near_tool = np.abs(outline.closest(x).signed_distance) < spacing
    below_edge = x[:, 1] <= outline.lowest_point[1] + spacing
    return near_tool | below_edge


def metrics(run):
    """The comparison table's row for one run."""
    h = run.history
    first, last = run.frame(0), run.frame(-1)
    spacing = mean_edge_length(first)
    tool = run.tool_outline()
    window = steady_window(h)
    steady = (h["time"] >= window.start) & (h["time"] <= window.end)
    variant, boundary = variant_of(recorded_parts(run))
    holes = np.asarray(h["spurious_holes"], dtype=int)  # every step's end mesh, as the driver counted them
    volume0 = float(h["volume"][0])
    return {
        "scene": run.name,
        "variant": variant,
        "alpha_shape": boundary,
        "particles_initial": int(h["n_particles"][0] - h["n_inserted"][0]),  # before the first step's insertions
        "particles_final": int(h["n_particles"][-1]),
        "elements_initial": int(h["n_elements"][0]),
        "elements_final": int(h["n_elements"][-1]),
        "inserted_total": int(h["n_inserted"].sum()),
        "min_angle_final": float(h["min_angle"][-1]),
        "min_angle_run": float(np.nanmin(h["min_angle"])),
        f"poor_share_below_{POOR_ANGLE:g}deg": poor_element_share(last.points, last.triangles, threshold=POOR_ANGLE),
        "volume_drift_percent": 100.0 * (float(h["volume"][-1]) - volume0) / volume0,
        "max_volume_drift_percent": 100.0 * float(np.max(np.abs(h["volume"] - volume0))) / volume0,
        "spurious_holes_final": int(holes[-1]),
        "spurious_holes_max": int(holes.max()),
        "spurious_hole_steps": int(np.count_nonzero(holes)),
        "roughness_final": roughness(last.points, last.triangles, exclude=free_surface_mask(last, tool, spacing)),
        "wall_time_s": float(run.summary["wall_time"]),
        "cutting_force_mean": float(h["tool_force_x"][steady].mean()) if steady.any() else float("nan"),
        "thrust_force_mean": float(h["tool_force_y"][steady].mean()) if steady.any() else float("nan"),
        "force_window": f"t = {window.start:.4g} .. {window.end:.4g}",
        **_steady_and_chip(run, window, steady),
        "converged": bool(run.summary["converged"]),
    }


def _steady_and_chip(run, window, steady):
    """Whether F_c is steady and the chip's means over the steady window.

    Steady: :func:`pfemkit.machining.steady_cut` (the steady window, the last
    half of the cut after first contact, split into two quarters).
    """
    from ..machining import steady_cut

    h = run.history
    state = steady_cut(h["time"], h["tool_force_x"], 1.0)  # the windows' length in time: the speed does not matter
    out = {
        "cutting_force_steady": state.steady,
        "cutting_force_change_percent": 100.0 * state.change,
    }
    for column in ("chip_thickness_ratio", "shear_angle", "contact_length", "cut_depth"):
        values = h[column][steady] if column in h.columns and steady.any() else np.array([])
        values = values[np.isfinite(values)]
        out[f"{column}_mean"] = float(values.mean()) if len(values) else float("nan")
    return out


def claims(rows):
    """The paper's claims, checked on the table (``[(claim, verdict, evidence)]``)."""
    out = []
    p1 = [r for r in rows if (r["variant"], r["alpha_shape"]) == ("PFEM", "alpha-1")]
    a1 = [r for r in rows if (r["variant"], r["alpha_shape"]) == ("A-PFEM", "alpha-1")]
    if p1 and a1:  # every PFEM run against every A-PFEM run
        holds = min(r["roughness_final"] for r in p1) > max(r["roughness_final"] for r in a1)
        out.append(("PFEM alpha-1 has a rougher free surface than A-PFEM alpha-1", holds,
                    "PFEM " + ", ".join(f"{r['roughness_final']:.3g}" for r in p1) + " vs A-PFEM "
                    + ", ".join(f"{r['roughness_final']:.3g}" for r in a1)))  # fmt: skip
    p2 = [r for r in rows if (r["variant"], r["alpha_shape"]) == ("PFEM", "alpha-2")]
    a2 = [r for r in rows if (r["variant"], r["alpha_shape"]) == ("A-PFEM", "alpha-2")]
    if p2 and a2:
        holds = min(r["spurious_holes_max"] for r in p2) > 0 and max(r["spurious_holes_max"] for r in a2) == 0
        out.append(("PFEM alpha-2 forms a spurious hole, A-PFEM alpha-2 does not", holds,
                    "most holes in a step: PFEM " + ", ".join(str(r["spurious_holes_max"]) for r in p2)
                    + " vs A-PFEM " + ", ".join(str(r["spurious_holes_max"]) for r in a2)))  # fmt: skip
    key = f"poor_share_below_{POOR_ANGLE:g}deg"
    pf = [r for r in rows if r["variant"] == "PFEM"]
    ap = [r for r in rows if r["variant"] == "A-PFEM"]
    for boundary in sorted({r["alpha_shape"] for r in rows}):
        p = [r for r in pf if r["alpha_shape"] == boundary]
        a = [r for r in ap if r["alpha_shape"] == boundary]
        if p and a:
            holds = max(r[key] for r in a) < min(r[key] for r in p)
            out.append((f"A-PFEM has a smaller share of poor elements than PFEM ({boundary})", holds,
                        "A-PFEM " + ", ".join(f"{r[key]:.3f}" for r in a) + " vs PFEM "
                        + ", ".join(f"{r[key]:.3f}" for r in p)))  # fmt: skip
    return out


def write_table(rows, out):
    """``comparison.csv`` and ``comparison.md``."""
    import io

    from ..io.atomic import write_text

    cols = list(rows[0])
    buffer = io.StringIO()
    w = csv.DictWriter(buffer, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    write_text(os.path.join(out, "comparison.csv"), buffer.getvalue())
    fmt = lambda v: f"{v:.4g}" if isinstance(v, float) else str(v)  # noqa: E731
    lines = ["| quantity | " + " | ".join(r["scene"] for r in rows) + " |", "|---|" + "---|" * len(rows)]
    for c in cols[1:]:
        lines.append(f"| {c} | " + " | ".join(fmt(r[c]) for r in rows) + " |")
    checked = claims(rows)
    if checked:
        lines += ["", "| paper's claim | holds here? | evidence |", "|---|---|---|"]
        lines += [f"| {c} | {'yes' if ok else 'no'} | {ev} |" for c, ok, ev in checked]
    write_text(os.path.join(out, "comparison.md"), "\n".join(lines) + "\n")
    return checked


def run_scenes(scenes, out, *, rerun=False, progress_factory=None, overrides=()):
    """Run every scene into ``out/<name>`` (or reuse a finished run with the same scene hash).

    ``scenes`` are paths, dicts or :class:`~pfemkit.scene.Scene` objects,
    each validated (with ``overrides``) before any of them runs; their
    names must differ, as each names its folder.
    """
    from ..errors import SceneError
    from ..io.records import scene_hash
    from ..loop import simulate
    from ..scene import load_scene

    loaded = [load_scene(s, list(overrides)) for s in scenes]
    names = [s.name for s in loaded]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise SceneError("name", f"two scenes of the comparison are named {name!r}; give each its own name")
    records = []
    for scene in loaded:
        target = os.path.join(out, scene.name)
        if not rerun and finished_run(target, scene_hash(scene)):
            log.info("reusing the finished run of %s in %s", scene.name, target)
            records.append(RunRecord.read(target))
            continue
        progress = progress_factory(scene.name) if progress_factory else None
        resume = not rerun and resumable_run(target, scene)  # an interrupted comparison goes on where it stopped
        if resume:
            log.info("resuming the run of %s in %s from its checkpoint", scene.name, target)
        simulate(scene, target, overwrite=True, progress=progress, resume=resume)
        records.append(RunRecord.read(target))
    return records


@dataclass(frozen=True)
class Comparison:
    """What :func:`compare` returns: the table, the paper's claims checked, and where the files are."""

    rows: list  # one dict per scene: the columns of comparison.csv
    claims: list  # (claim, holds, evidence) of the paper's section 4
    table: str  # path of comparison.md
    figures: list  # paths of the PNG figures
    runs: list  # the runs' folders, in the order of the scenes

    def __iter__(self):  # ``rows, claims = compare(...)`` as before
        return iter((self.rows, self.claims))


def compare(scenes, out, *, rerun=False, picture_steps=None, progress_factory=None, overrides=()) -> Comparison:
    """Run ``scenes`` (paths, dicts or Scenes) and write the comparison into ``out``.

    Each scene runs in ``out/<name>`` (a finished run of the same scene hash
    is reused unless ``rerun``); ``overrides`` (``"key=value"`` strings) apply
    to every scene; ``picture_steps`` chooses the steps of the mesh pictures.
    Writes ``comparison.csv``, ``comparison.md`` and the figures; returns a
    :class:`Comparison`::

        result = pfemkit.compare([pfem, apfem], "out/compare")
        result.rows[0]["cutting_force_mean"], result.figures
    """
    from ..plots.backend import require_matplotlib

    require_matplotlib()  # the figures need it: say so before any scene runs
    os.makedirs(out, exist_ok=True)
    records = run_scenes(scenes, out, rerun=rerun, progress_factory=progress_factory, overrides=overrides)
    rows = [metrics(r) for r in records]
    checked = write_table(rows, out)
    from .figures import write_figures

    figures = write_figures(records, out, picture_steps=picture_steps)
    return Comparison(rows, checked, os.path.join(out, "comparison.md"), figures, [r.directory for r in records])
