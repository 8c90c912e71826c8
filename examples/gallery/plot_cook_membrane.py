"""
Cook's membrane: the solver against a published benchmark
=========================================================

Before it cuts, pfemkit's finite-strain solver is checked on Cook's membrane (a tapered
panel clamped on the left, sheared on the right), a standard test of volumetric locking.
The tip's vertical displacement of the nearly incompressible neo-Hookean panel approaches
the reference 6.9083 of Elguedj et al. (2008) as the mesh is refined (docs/verification.md
lists the tolerances the tests use; the problem's units are those of the benchmark).
"""

import os

import matplotlib.pyplot as plt

import pfemkit

# the example scenes, one folder up (the documentation build runs this from its own folder)
HERE = os.path.dirname(os.path.abspath(globals().get("__file__", "plot.py")))
EXAMPLES = next(
    p for p in (os.path.join(HERE, ".."), "examples") if os.path.isfile(os.path.join(p, "cook_membrane.toml"))
)

divisions, tip = [4, 8, 16], []
for n in divisions:
    scene = pfemkit.load_scene(os.path.join(EXAMPLES, "cook_membrane.toml"), [f"domain.divisions=[{n},{n}]"])
    tip.append(pfemkit.simulate(scene).history["probe_tip_uy"][-1])
    print(f"{n:>3} x {n:<3} elements per side: tip displacement {tip[-1]:.4f}")

fig, ax = plt.subplots(figsize=(5.5, 3.6))
ax.plot(divisions, tip, "o-", label="pfemkit, mixed u-p P1-P1")
ax.axhline(6.9083, color="0.4", linestyle="--", label="Elguedj et al. (2008)")
ax.legend(fontsize=8)
ax.set_xscale("log", base=2)
ax.set_xlabel("elements per side")
ax.set_ylabel("tip displacement u_y")
ax.set_title("Cook's membrane, mixed u-p P1-P1")
ax.grid(alpha=0.3)
