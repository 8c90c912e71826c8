"""Open a pfemkit run in ParaView: ``pvpython examples/paraview_load.py RUN_FOLDER [FIELD]``.

Loads the mesh, particle and tool series of the run in RUN_FOLDER, colours
the mesh by FIELD (default ``von_mises``) on its last frame and saves
``RUN_FOLDER/paraview.png``. It uses ParaView's own ``paraview.simple``,
nothing of pfemkit; see docs/paraview.md for the fields.
"""

import glob
import os
import sys

from paraview.simple import (  # noqa: F401  (pvpython provides it)
    ColorBy,
    GetActiveViewOrCreate,
    GetAnimationScene,
    PVDReader,
    Render,
    ResetCamera,
    SaveScreenshot,
    Show,
)

folder = sys.argv[1] if len(sys.argv) > 1 else "out/cutting"
field = sys.argv[2] if len(sys.argv) > 2 else "von_mises"
mesh_pvd = [p for p in glob.glob(os.path.join(folder, "*.pvd")) if not p.endswith(("_particles.pvd", "_tool.pvd"))]
if len(mesh_pvd) != 1:
    sys.exit(f"expected one mesh series in {folder}, found {mesh_pvd}")
name = os.path.basename(mesh_pvd[0])[: -len(".pvd")]

view = GetActiveViewOrCreate("RenderView")
mesh = PVDReader(FileName=mesh_pvd[0])
shown = Show(mesh, view)
shown.SetRepresentationType("Surface With Edges")
ColorBy(shown, ("POINTS", field))
shown.RescaleTransferFunctionToDataRange(True, False)
shown.SetScalarBarVisibility(view, True)

particles = PVDReader(FileName=os.path.join(folder, f"{name}_particles.pvd"))
dots = Show(particles, view)
dots.SetRepresentationType("Points")
dots.PointSize = 2.0
dots.AmbientColor = dots.DiffuseColor = [0.1, 0.1, 0.1]

tool_pvd = os.path.join(folder, f"{name}_tool.pvd")
if os.path.exists(tool_pvd):
    tool = Show(PVDReader(FileName=tool_pvd), view)
    tool.LineWidth = 3.0
    tool.AmbientColor = tool.DiffuseColor = [0.4, 0.4, 0.4]

scene = GetAnimationScene()
scene.UpdateAnimationUsingDataTimeSteps()
scene.AnimationTime = mesh.TimestepValues[-1]  # the last frame
view.InteractionMode = "2D"
ResetCamera(view)
Render(view)
SaveScreenshot(os.path.join(folder, "paraview.png"), view, ImageResolution=[1200, 800])
print(f"saved {os.path.join(folder, 'paraview.png')} at t = {mesh.TimestepValues[-1]:g} s")
