"""How robust is A-PFEM's volume drift? The same runs on slightly different solver paths.

The remeshing turns differences at the level of the Newton tolerance into
different meshes within a few steps, so one run's drift is one sample. This
script runs each A-PFEM example with and without the refiner's ``at_tool``
insertion (docs/pfem.md), each with the tool where the scene puts it and
shifted by 1e-7 mm to either side (the same physics, different paths: a
different Newton tolerance does not change the path, the converged
iterates are the same), and prints the final volume drift, the most
spurious holes in any step, the steps with a hole, the inserted particles
and the mean steady cutting force (over the window ``pfemkit compare``
uses)::

    python examples/volume_ensemble.py [--workers 2] [--fill-cavities 5.3]
        [--scenes cutting_apfem_alpha2.toml,...] [--at-tool both|on|off|keep]

``--fill-cavities C`` runs every case with the alpha shape's cavity filling
(``strategies.boundary.fill_cavities``, docs/pfem.md; default 0, off).
``--at-tool keep`` runs the scenes as they are (for PFEM scenes, which have
no refiner). The default takes about 11 minutes on two cores.
docs/comparison.md has the tables.
"""

import argparse
import os
from concurrent.futures import ProcessPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
SCENES = ("cutting_apfem_alpha1.toml", "cutting_apfem_alpha2.toml")
SHIFTS = (0.0, 1e-7, -1e-7)  # of the tool, in mm
AT_TOOL = {"both": (False, True), "on": (True,), "off": (False,), "keep": (None,)}


def run_case(case, extra=()):
    """``(scene file, at_tool or None, tool shift, fill_cavities) -> dict`` of the run's figures.

    ``extra``: further ``--set`` overrides (a test shortens the run with them).
    """
    from pfemkit import load_scene, simulate
    from pfemkit.studies.compare import steady_window

    name, at_tool, shift, fill = case
    path = os.path.join(HERE, name)
    edge_x = load_scene(path).source["tool"]["edge_x"]
    overrides = [f"tool.edge_x={edge_x + shift!r}", *extra]
    if at_tool is not None:
        overrides.append(f"strategies.refine.at_tool={'true' if at_tool else 'false'}")
    if fill > 0.0:
        overrides.append(f"strategies.boundary.fill_cavities={fill!r}")
    scene = load_scene(path, overrides)
    h = simulate(scene).history
    window = steady_window(h)
    steady = (h["time"] >= window.start) & (h["time"] <= window.end)
    return {
        "scene": scene.name,
        "at_tool": at_tool,
        "shift": shift,
        "drift_percent": 100.0 * (h["volume"][-1] / h["volume"][0] - 1.0),
        "holes_max": int(h["spurious_holes"].max()),
        "steps_with_hole": int((h["spurious_holes"] > 0).sum()),
        "inserted": int(h["n_inserted"].sum()),
        "cutting_force": float(h["tool_force_x"][steady].mean()),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--fill-cavities", type=float, default=0.0, metavar="C")
    parser.add_argument("--scenes", default=",".join(SCENES), help="comma-separated scene files in examples/")
    parser.add_argument("--at-tool", choices=sorted(AT_TOOL), default="both")
    args = parser.parse_args(argv)
    scenes = [s.strip() for s in args.scenes.split(",") if s.strip()]
    missing = [s for s in scenes if not os.path.exists(os.path.join(HERE, s))]
    if missing:
        parser.error(f"--scenes: no such scene in examples/: {', '.join(missing)}")
    cases = [(s, a, d, args.fill_cavities) for s in scenes for a in AT_TOOL[args.at_tool] for d in SHIFTS]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(run_case, cases))
    print(
        "| scene | at_tool | tool shift (mm) | volume drift | most holes in a step | steps with a hole | inserted | F_c (N/mm) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        at_tool = "as in the scene" if r["at_tool"] is None else ("yes" if r["at_tool"] else "no")
        print(
            f"| {r['scene']} | {at_tool} | {r['shift']:+g} | {r['drift_percent']:+.2f} % "
            f"| {r['holes_max']} | {r['steps_with_hole']} | {r['inserted']} | {r['cutting_force']:.1f} |"
        )


if __name__ == "__main__":
    main()
