"""Stiff and extreme cutting cases: each either converges or stops cleanly at the step floor.

Every case changes one thing of ``tests/data/small_cut.toml`` (147 particles,
2 x 0.6 mm, depth 0.3 mm, 10 steps of 0.01 mm). Run it as a script to print
the table of docs/robustness.md::

    python examples/robustness_matrix.py [--all] [--out DIR]

``tests/test_robustness.py`` imports the cases and checks each outcome.
"""

import argparse
import os
import sys

import numpy as np
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
BASE = os.path.join(HERE, "..", "tests", "data", "small_cut.toml")
STEPS = 10


def base_scene():
    """The small cutting scene, shortened to ``STEPS`` nominal steps, without VTK cadence limits."""
    with open(BASE, "rb") as fh:
        scene = tomllib.load(fh)
    scene["time"] = {"steps": STEPS, "t_end": 0.01 * STEPS}
    scene["output"] = {"every": 5}
    return scene


def _elastic(s):
    s["material"] = {"model": "neo-hookean", "E": 210000.0, "nu": 0.4999}


def _set(table, key, value):
    def change(s):
        s[table][key] = value

    return change


def _contact(key, value):
    def change(s):
        s["strategies"]["contact"][key] = value

    return change


def _negative_rake(s):
    # the rake face leans over the workpiece: start the edge 0.15 mm further out, clear of it
    s["tool"].update(rake_angle=-20.0, edge_x=2.2)


def _tiny_steps(s):
    # 30 steps of 1e-4 mm, with the tool 0.0005 mm from the workpiece so that contact starts early
    s["tool"]["edge_x"] = 2.0425
    s["time"] = {"steps": 30, "t_end": 0.003}


def _blunt_edge(s):
    # the rounded edge reaches 0.39 mm to the left of its lowest point: start it clear of the corner
    s["tool"].update(edge_radius=0.4, edge_x=2.395)


def _time(steps, t_end):
    def change(s):
        s["time"] = {"steps": steps, "t_end": t_end}

    return change


# name -> (change, slow); ``slow`` cases run only in the slow test job
CASES = {
    "nu = 0.4999, elastic": (_elastic, False),
    "perfect plasticity (K = 0)": (_set("material", "hardening_modulus", 0.0), False),
    "very high hardening (K = E/2)": (_set("material", "hardening_modulus", 105000.0), False),
    "E/sigma_Y = 1e2": (_set("material", "yield_stress", 2100.0), False),
    "E/sigma_Y = 1e6": (_set("material", "yield_stress", 0.21), False),
    "rake angle -20 deg": (_negative_rake, False),
    "rake angle +30 deg": (_set("tool", "rake_angle", 30.0), False),
    "penalty 1 x E/h": (_contact("penalty", 1.0), False),
    "penalty 1e6 x E/h": (_contact("penalty", 1e6), False),
    "dt x 100 (one step of 1 mm)": (_time(1, 1.0), True),
    "dt / 100": (_tiny_steps, False),
    "spacing x 4": (_set("domain", "spacing", 0.4), False),
    "spacing / 4": (_set("domain", "spacing", 0.025), True),
    "edge radius 0": (_set("tool", "edge_radius", 0.0), False),
    "edge radius 0.4 > depth 0.3": (_blunt_edge, False),
    "depth of cut = one spacing": (_set("tool", "depth_of_cut", 0.1), False),
}


def case_scene(name):
    """The scene dict of case ``name``."""
    change, _ = CASES[name]
    scene = base_scene()
    scene["name"] = "case"
    change(scene)
    return scene


def run_case(name, out=None):
    """Run case ``name``; return ``(result, row)`` with ``row`` the table's figures."""
    import pfemkit
    from pfemkit.mesh.topology import triangle_areas

    scene = pfemkit.load_scene(case_scene(name))
    initial_volume = float(np.sum(triangle_areas(scene.domain.points, scene.domain.triangles)))
    result = pfemkit.simulate(scene, out=out, overwrite=True)
    h = result.history
    row = {
        "case": name,
        "outcome": "converged" if result.converged else "clean stop",
        "steps": len(h),
        "cutbacks": int(h["cutbacks"].sum()) if len(h) else 0,
        "newton": int(h["newton_iterations"].sum()) if len(h) else 0,
        "newton_failed": int(h["newton_failed"].sum()) if len(h) else 0,
        "volume_drift": float(h["volume"][-1] / initial_volume - 1.0) if len(h) else float("nan"),
        "force_x": float(h["tool_force_x"][-1]) if len(h) else float("nan"),
        "message": "" if result.converged else result.message,
        "wall": result.wall_time,
    }
    return result, row


def main(argv=None):
    """Print the Markdown table of the cases (the fast ones, or ``--all``)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--all", action="store_true", help="include the slow cases")
    p.add_argument("--out", default=None, help="keep each case's results in DIR/<n>")
    args = p.parse_args(argv)
    print(
        "| case | outcome | steps | cutbacks | Newton its (in cut-back attempts) | volume drift | F_x last (N/mm) | wall (s) | stop reason |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for i, (name, (_, slow)) in enumerate(CASES.items()):
        if slow and not args.all:
            continue
        out = os.path.join(args.out, str(i)) if args.out else None
        _, r = run_case(name, out)
        print(
            f"| {name} | {r['outcome']} | {r['steps']} | {r['cutbacks']} | {r['newton']} ({r['newton_failed']}) | "
            + (f"{100 * r['volume_drift']:+.2f} % | {r['force_x']:.4g} |" if r["steps"] else "- | - |")
            + f" {r['wall']:.1f} | {r['message']} |"
        )
        sys.stdout.flush()


if __name__ == "__main__":
    main()
