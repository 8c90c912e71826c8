"""
Two boundary detectors compared in a dozen lines
================================================

:func:`pfemkit.derive` makes a variant of a loaded scene in code: here the same cut
with alpha shape 2 (the mean element size of eq. 1) instead of alpha shape 1.
:func:`pfemkit.compare` runs both, checks the paper's claims that apply and draws the
comparison's figures; its rows are the table of ``comparison.md``.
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

alpha1 = pfemkit.load_scene(os.path.join(EXAMPLES, "cutting_pfem_alpha1.toml"), ["time.steps=40", "time.t_end=0.4"])
alpha2 = pfemkit.derive(alpha1, {"name": "alpha2", "strategies.boundary": {"kind": "alpha-2", "alpha": 1.3}})
result = pfemkit.compare([alpha1, alpha2], os.path.join(tempfile.mkdtemp(), "compare"))
for row in result.rows:
    print(f"{row['scene']:>20}: F_c {row['cutting_force_mean']:.1f} N/mm, area {row['volume_drift_percent']:+.2f} %")

# %%
# Both meshes at the end, on one colour scale of sigma_xx.
fig, ax = plt.subplots(figsize=(9, 4))
ax.imshow(mpimg.imread([p for p in result.figures if p.endswith("sigma_xx.png")][0]))
ax.set_axis_off()
