"""The figures of ``pfemkit bench``: per-scene means, the scaling exponent, the printed tables."""

import numpy as np

from ..io.records import iteration_statistics
from ..timing import STEP_PHASES

# every phase but the whole solve, which its parts subdivide
PHASES = tuple(p for p in STEP_PHASES if p != "solve")


def summarize(result):
    """Per-scene means over the measured steps (the first step, which meets the tool, included)."""
    rows = result["steps"]
    mean = lambda key: float(np.mean([r[key] for r in rows])) if rows else float("nan")  # noqa: E731
    phases = {p: float(np.mean([r["phases"][p] for r in rows])) for p in PHASES} if rows else {}
    step_time = mean("step_time")
    phases["other"] = step_time - sum(phases.values())
    # the first step meets the tool: its Newton struggles most, and more so on finer clouds
    later = [r["step_time"] for r in rows[1:]]
    return {
        "scene": result["scene"],
        "notes": result["notes"],
        "n_particles": rows[-1]["n_particles"] if rows else 0,
        "n_elements": rows[-1]["n_elements"] if rows else 0,
        "steps": len(rows),
        "step_time": step_time,
        "step_time_after_first": float(np.mean(later)) if later else None,
        "newton_per_step": mean("newton_iterations"),
        "newton_failed_per_step": mean("newton_failed"),
        "newton_histogram": iteration_statistics([r["newton_iterations"] for r in rows]),
        "floor": mean("floor"),
        "delaunay": mean("delaunay"),
        "factor_solve": mean("factor_solve"),
        "heat": float(np.mean([r.get("heat", 0.0) for r in rows])) if rows else 0.0,  # a thermal run's conduction
        "ratio": step_time / mean("floor") if rows else float("nan"),
        # against what a consistent Newton from a good start needs at the least: one Delaunay and one
        # factorisation a step, so that this ratio also counts the iterations
        "ratio_to_one": step_time / (mean("delaunay") + mean("factor_solve")) if rows else float("nan"),
        "phases": phases,
        "peak_memory_mb": result["peak_memory_mb"],
        "error": result.get("error", ""),
    }


def format_summary(s):
    """A scene's table as text."""
    if s["error"]:
        return f"  {s['scene']}: FAILED: {s['error']}"
    ms = lambda v: f"{1e3 * v:9.1f}"  # noqa: E731
    lines = [
        f"  {s['scene']}: {s['n_particles']} particles, {s['n_elements']} elements, {s['steps']} steps, "
        f"{s['newton_per_step']:.1f} Newton iterations per step ({s['newton_failed_per_step']:.1f} of them in "
        f"attempts cut back), peak memory {s['peak_memory_mb']:.0f} MB",
        "    Newton iterations per step: median {median:.0f}, 95th percentile {p95:.0f}, max {max}".format(
            **(s["newton_histogram"] or {"median": 0, "p95": 0, "max": 0})
        ),
        "    phase            ms/step",
    ]
    for p, v in s["phases"].items():
        lines.append(f"    {p:<14}{ms(v)}")
    lines += [
        f"    {'step':<14}{ms(s['step_time'])}",
        f"    {'floor':<14}{ms(s['floor'])}   (Delaunay {1e3 * s['delaunay']:.1f} ms + "
        f"{s['newton_per_step']:.1f} x factorise-and-solve {1e3 * s['factor_solve']:.1f} ms)",
        f"    step / floor  {s['ratio']:9.2f}",
        f"    step / (Delaunay + one factorise-and-solve) {s['ratio_to_one']:6.2f}",
    ]
    return "\n".join(lines)


def markdown_table(document):
    """The benchmark document as two Markdown tables (totals, then the phases in ms per step)."""
    scenes = [s for s in document["scenes"] if not s["error"]]
    head = (
        "| scene | particles | steps | Newton its/step (cut back) | median / p95 / max | step (ms) | floor (ms) "
        "| step / floor | step / (Delaunay + one factorisation) | peak memory (MB) |"
    )
    lines = [head, "|---|---|---|---|---|---|---|---|---|---|"]
    for s in scenes:
        hist = s.get("newton_histogram") or {"median": 0, "p95": 0, "max": 0}
        lines.append(
            f"| {s['scene']} | {s['n_particles']} | {s['steps']} | {s['newton_per_step']:.1f} "
            f"({s['newton_failed_per_step']:.1f}) | {hist['median']:.0f} / {hist['p95']:.0f} / {hist['max']} "
            f"| {1e3 * s['step_time']:.0f} | {1e3 * s['floor']:.0f} | {s['ratio']:.2f} | {s.get('ratio_to_one', float('nan')):.2f} | {s['peak_memory_mb']:.0f} |"
        )
    phases = list(scenes[0]["phases"]) if scenes else []
    lines += ["", "| ms per step | " + " | ".join(s["scene"] for s in scenes) + " |"]
    lines.append("|---|" + "---|" * len(scenes))
    for p in phases:
        lines.append(f"| {p} | " + " | ".join(f"{1e3 * s['phases'][p]:.1f}" for s in scenes) + " |")
    lines.append("| Delaunay (floor) | " + " | ".join(f"{1e3 * s['delaunay']:.1f}" for s in scenes) + " |")
    lines.append(
        "| factorise + solve (floor, each) | " + " | ".join(f"{1e3 * s['factor_solve']:.1f}" for s in scenes) + " |"
    )
    if document.get("scaling_exponent") is not None:
        lines += [
            "",
            f"Over the large family, step time ~ N^{document['scaling_exponent']:.2f} over all steps and "
            f"N^{document['scaling_exponent_after_first_step']:.2f} without the first step. "
            f"Solver: {document['linear_solver']}.",
        ]
    return "\n".join(lines)
