"""How robust is A-PFEM's volume drift? The same runs on slightly different solver paths.

The remeshing turns differences at the level of the Newton tolerance into
different meshes within a few steps, so one run's drift is one sample. This
script runs each A-PFEM example with and without the refiner's ``at_tool``
insertion (docs/pfem.md), each with the tool where the scene puts it and
shifted by 1e-7 mm to either side (the same physics, different paths: a
different Newton tolerance does not change the path, the converged
iterates are the same), and prints the final volume drift, the most
spurious holes in any step, the steps with a hole and the inserted
particles::

    python examples/volume_ensemble.py [--workers 2] [--fill-cavities 5.3]

``--fill-cavities C`` runs every case with the alpha shape's cavity filling
(``strategies.boundary.fill_cavities``, docs/pfem.md; default 0, off).
It takes about 11 minutes on two cores. docs/comparison.md has the tables.
"""

import argparse
import os
from concurrent.futures import ProcessPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
SCENES = ("cutting_apfem_alpha1.toml", "cutting_apfem_alpha2.toml")
SHIFTS = (0.0, 1e-7, -1e-7)  # of the tool, in mm


def run_case(case):
    """``(scene file, at_tool, tool shift, fill_cavities) -> dict`` of the run's figures."""
    from pfemkit import load_scene, simulate

    name, at_tool, shift, fill = case
    path = os.path.join(HERE, name)
    edge_x = load_scene(path).source["tool"]["edge_x"]
    overrides = [f"strategies.refine.at_tool={'true' if at_tool else 'false'}", f"tool.edge_x={edge_x + shift!r}"]
    if fill > 0.0:
        overrides.append(f"strategies.boundary.fill_cavities={fill!r}")
    scene = load_scene(path, overrides)
    h = simulate(scene).history
    return {
        "scene": scene.name,
        "at_tool": at_tool,
        "shift": shift,
        "drift_percent": 100.0 * (h["volume"][-1] / h["volume"][0] - 1.0),
        "holes_max": int(h["spurious_holes"].max()),
        "steps_with_hole": int((h["spurious_holes"] > 0).sum()),
        "inserted": int(h["n_inserted"].sum()),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--fill-cavities", type=float, default=0.0, metavar="C")
    args = parser.parse_args(argv)
    cases = [(s, a, d, args.fill_cavities) for s in SCENES for a in (False, True) for d in SHIFTS]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(run_case, cases))
    print("| scene | at_tool | tool shift (mm) | volume drift | most holes in a step | steps with a hole | inserted |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['scene']} | {'yes' if r['at_tool'] else 'no'} | {r['shift']:+g} | {r['drift_percent']:+.2f} % "
            f"| {r['holes_max']} | {r['steps_with_hole']} | {r['inserted']} |"
        )


if __name__ == "__main__":
    main()
