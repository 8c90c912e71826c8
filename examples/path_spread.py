"""How far apart are equivalent runs of one study member? The same cut on other solver paths.

A cut's force moves from cloud to cloud by about as much as it converges
(docs/convergence.md), so before reading a grid study's trend one wants to
know how much one run scatters. This runs a scene (with ``--set`` overrides,
for instance one study member's spacing) on several paths that leave the
physics and the resolution alone, and prints the study's figures for each
(the same as ``pfemkit study``'s row: means over the steady window) and
their mean and spread::

    python examples/path_spread.py SCENE [--set KEY=VALUE ...] [--paths as-is,cloud,tight]
        [--workers 2] [--out DIR]

The paths:

* ``as-is``: the scene itself;
* ``cloud``: a grid cloud shifted left by half a column (the same rectangle,
  half a column further from the tool, so the columns meet the edge half a
  column from where they did; the rows, and with them the depth the cut
  takes, stay; the cut starts half a column later);
* ``tight``: the Newton tolerances a hundred times tighter
  (``solver.residual_tolerance``, ``solver.increment_tolerance``);
* ``tool``: the tool 10^-7 mm to the right.

Each path is a member run of ``pfemkit study`` (``pfemkit.studies.work_precision.run_member``)
into ``DIR/<path>``; a finished run there is reused.
"""

import argparse
import json
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np

PATHS = ("as-is", "cloud", "tight", "tool")
FIGURES = ("cutting_force", "thrust_force", "cut_depth", "specific_cutting_force", "chip_thickness", "shear_angle")
TIGHTER = 0.01  # of each Newton tolerance, for the `tight` path


def path_overrides(scene, path):
    """The ``--set`` overrides that put ``scene`` (a loaded Scene) on ``path``; raise ValueError where it cannot."""
    source = scene.source
    if path == "as-is":
        return []
    if path == "tool":
        return [f"tool.edge_x={source['tool']['edge_x'] + 1e-7!r}"]
    if path == "tight":
        solver = scene.solver
        return [
            f"solver.residual_tolerance={solver.residual_tolerance * TIGHTER!r}",
            f"solver.increment_tolerance={solver.increment_tolerance * TIGHTER!r}",
        ]
    if path == "cloud":
        domain = source.get("domain", {})
        if domain.get("layout") != "grid" or "rectangle" not in domain:
            raise ValueError('the `cloud` path needs a rectangle with layout = "grid"')
        (x0, y0), width = domain["rectangle"]["origin"], domain["rectangle"]["size"][0]
        half = 0.5 * width / max(1, int(round(width / domain["spacing"])))  # the grid's own column width
        return [f"domain.rectangle.origin=[{x0 - half!r}, {y0!r}]"]
    raise ValueError(f"unknown path {path!r}; allowed: {', '.join(PATHS)}")


def run_path(args):
    """``(scene file, overrides, path, directory) -> the study's row for that path``."""
    from pfemkit import load_scene
    from pfemkit.studies.work_precision import run_member

    scene_file, overrides, path, directory = args
    base = load_scene(scene_file, list(overrides))
    scene = load_scene(scene_file, [*overrides, *path_overrides(base, path)])
    return {"path": path, **run_member(scene.source, directory)}


def spread(rows):
    """``{figure: (mean, standard deviation, half range over |mean| in per cent)}`` over the rows that finished."""
    done = [r for r in rows if r.get("converged")]
    out = {}
    for name in FIGURES:
        values = np.array([r[name] for r in done if np.isfinite(r.get(name, np.nan))])
        if len(values) == 0:
            continue
        mean = float(values.mean())
        std = float(values.std(ddof=1)) if len(values) > 1 else float("nan")
        half = 50.0 * float(np.ptp(values)) / abs(mean) if mean != 0.0 else float("nan")
        out[name] = (mean, std, half)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--paths", default="as-is,cloud,tight")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default="path_spread")
    args = parser.parse_args(argv)
    from pfemkit import load_scene

    paths = [p.strip() for p in args.paths.split(",") if p.strip()]
    try:
        scene = load_scene(args.scene, args.overrides)
        for path in paths:
            path_overrides(scene, path)
    except Exception as exc:
        parser.error(str(exc))
    cases = [(args.scene, tuple(args.overrides), p, os.path.join(args.out, p)) for p in paths]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(run_path, cases))
    for r in rows:
        figures = "  ".join(f"{name} {r[name]:.6g}" for name in FIGURES if name in r)
        print(f"{r['path']:>6}: {figures}  {r.get('message', '')}")
    finished = sum(bool(r.get("converged")) for r in rows)
    for name, (mean, std, half) in spread(rows).items():
        if finished < 2:
            print(f"{name}: {mean:.6g} (one path finished: no spread)")
        else:
            print(f"{name}: mean {mean:.6g}, standard deviation {std:.3g}, half range {half:.2f} % of the mean")
    with open(os.path.join(args.out, "path_spread.json"), "w") as f:
        json.dump({"rows": rows, "spread": spread(rows)}, f, indent=1, default=str)


if __name__ == "__main__":
    main()
