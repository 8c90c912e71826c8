"""
Orthogonal cutting with PFEM
============================

The README's main job, shortened to the first 0.6 mm of cut: a 5.5 x 0.9 mm workpiece
of the paper's J2 steel (560 particles, spacing 0.1 mm) is driven at 1 mm/s against a
tool with a 10 degree rake angle and a 0.05 mm edge radius; the depth of cut is 0.45 mm.
Alpha shape 1 finds the boundary, Delaunay remeshes every step. The run writes its
results into a folder, and :func:`pfemkit.quick_look` draws the figures that
``pfemkit run`` draws at its end.
"""

import os
import tempfile

import matplotlib.image as mpimg
import matplotlib.pyplot as plt

import pfemkit

# the example scenes, one folder up (the documentation build runs this from its own folder)
HERE = os.path.dirname(os.path.abspath(globals().get("__file__", "plot.py")))
EXAMPLES = next(
    p for p in (os.path.join(HERE, ".."), "examples") if os.path.isfile(os.path.join(p, "cook_membrane.toml"))
)

scene = pfemkit.load_scene(os.path.join(EXAMPLES, "cutting_pfem_alpha1.toml"), ["time.steps=60", "time.t_end=0.6"])
out = os.path.join(tempfile.mkdtemp(), "cutting")
result = pfemkit.simulate(scene, out=out)
h = result.history
print(f"{len(h)} steps in {result.wall_time:.1f} s; last cutting force {h['tool_force_x'][-1]:.1f} N/mm")

# %%
# The forces on the tool against the length of cut (``figures/forces.png`` of the run).
forces, mesh, volume = pfemkit.quick_look(out)
fig, ax = plt.subplots(figsize=(8, 5))
ax.imshow(mpimg.imread(forces))
ax.set_axis_off()

# %%
# The chip at the end, coloured by the equivalent plastic strain (``figures/mesh.png``).
fig, ax = plt.subplots(figsize=(8, 6))
ax.imshow(mpimg.imread(mesh))
ax.set_axis_off()
