"""The comparison's figures: PNGs with matplotlib, field pictures off-screen with pyvista."""

import os

import numpy as np

SIGMA_RANGE = (-1500.0, 1500.0)  # MPa, the same scale in every picture


def _pyvista():
    try:
        import pyvista as pv
    except ImportError as exc:  # pragma: no cover - depends on the install
        from ..errors import PfemkitError

        raise PfemkitError("figures need pyvista and matplotlib: pip install 'pfemkit[viz]'") from exc
    pv.OFF_SCREEN = True
    return pv


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _mesh_actor(pv, frame):
    pts = np.column_stack([frame.points, np.zeros(len(frame.points))])
    faces = np.column_stack([np.full(len(frame.triangles), 3), frame.triangles]).ravel()
    mesh = pv.PolyData(pts, faces)
    mesh.cell_data["sigma_xx"] = frame.cell_data["sigma_xx"]
    return mesh


def _tool_actor(pv, outline):
    pts = np.column_stack([outline, np.zeros(len(outline))])
    n = len(outline)
    lines = np.column_stack([np.full(n, 2), np.arange(n), (np.arange(n) + 1) % n]).ravel()
    return pv.PolyData(pts, lines=lines)


def _view(plotter, outline):
    if outline is not None:
        low = outline[np.argmin(outline[:, 1])]
        cx, cy = low[0] - 0.4, low[1] + 0.3
    else:
        cx, cy = 0.0, 0.0
    plotter.view_xy()
    plotter.camera.focal_point = (cx, cy, 0.0)
    plotter.camera.position = (cx, cy, 10.0)
    plotter.camera.parallel_projection = True
    plotter.camera.parallel_scale = 1.1


def render_frames(items, path, *, title_size=10):
    """Side-by-side pictures of ``[(title, frame, tool outline)]`` coloured by σxx, at most three in a row."""
    pv = _pyvista()
    columns = min(len(items), 3)
    rows = -(-len(items) // columns)
    plotter = pv.Plotter(off_screen=True, shape=(rows, columns), window_size=(520 * columns, 440 * rows), border=False)
    for k, (title, frame, outline) in enumerate(items):
        plotter.subplot(k // columns, k % columns)
        plotter.add_mesh(
            _mesh_actor(pv, frame),
            scalars="sigma_xx",
            cmap="coolwarm",
            clim=SIGMA_RANGE,
            show_edges=True,
            edge_color="black",
            line_width=0.5,
            scalar_bar_args={"title": "sigma_xx [MPa]", "n_labels": 5, "fmt": "%.0f"},
        )
        if outline is not None:
            plotter.add_mesh(_tool_actor(pv, outline), color="dimgray", line_width=3)
        plotter.add_text(title, font_size=title_size, position="upper_left")
        _view(plotter, outline)
    plotter.screenshot(path)
    plotter.close()
    return path


def write_figures(records, out, *, picture_steps=None):
    """All figures of a comparison into ``out``; returns their paths."""
    plt = _pyplot()
    paths = []
    # Figs. 5 and 6: each run's mesh at chosen output steps
    for run in records:
        frames = run.frames()
        chosen = _chosen(frames, run, picture_steps)
        items = [(f"{run.name}  t = {frames[i][0]:.3g}", run.frame(i), run.tool_outline()) for i in chosen]
        paths.append(render_frames(items, os.path.join(out, f"mesh_{run.name}.png")))
    # Fig. 8: the last sigma_xx of every run side by side
    items = [(run.name, run.frame(-1), run.tool_outline()) for run in records]
    paths.append(render_frames(items, os.path.join(out, "sigma_xx.png")))
    # Fig. 7: volume against step
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for run in records:
        ax.plot(run.history["step"], run.history["volume"], label=run.name)
    ax.set_xlabel("step")
    ax.set_ylabel("workpiece area [mm²]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    paths.append(_save(plt, fig, os.path.join(out, "volume.png")))
    # Fig. 9: cutting force against step, and computation time
    fig, (a, b) = plt.subplots(1, 2, figsize=(11.0, 4.0))
    for run in records:
        h = run.history
        a.plot(h["step"], h["tool_force_x"], label=run.name)
        b.plot(h["step"], h["wall_time"], label=run.name)
    a.set_xlabel("step")
    a.set_ylabel("cutting force F_c [N/mm]")
    a.set_title("(a) cutting force")
    b.set_xlabel("step")
    b.set_ylabel("wall time [s]")
    b.set_title("(b) computation time")
    for axis in (a, b):
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    paths.append(_save(plt, fig, os.path.join(out, "force_and_time.png")))
    return paths


def _save(plt, fig, path):
    from ..io.atomic import write_with

    fig.tight_layout()
    write_with(path, lambda tmp: fig.savefig(tmp, dpi=130, format="png"))
    plt.close(fig)
    return path


def _chosen(frames, run, picture_steps):
    """Frame indices nearest to the requested steps (default: a third, two thirds, the end)."""
    times = np.array([t for t, _ in frames])
    if not picture_steps:
        return sorted({len(frames) // 3, (2 * len(frames)) // 3, len(frames) - 1})
    dt = float(run.history["dt"][0])
    return sorted({int(np.argmin(np.abs(times - s * dt))) for s in picture_steps})
