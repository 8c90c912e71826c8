"""The work-precision figure of a study: the errors of the cutting force and of sigma_xx against wall time."""

import numpy as np

from .backend import pyplot, save


def _decade_labels(v, _):
    """1, 2, 5, 10, 20 ... on log axes (not 2x10^0), and no crowd of labels between them."""
    if v <= 0:
        return ""
    lead = round(v / 10 ** np.floor(np.log10(v)), 6)
    return f"{v:g}" if lead in (1.0, 2.0, 5.0) else ""


def draw_work_precision(rows, ref, key, path):
    """Write the log-log figure of ``rows`` (a study's, with ``force_error`` and ``sigma_error``) to ``path``."""
    from matplotlib.ticker import FuncFormatter

    plt = pyplot()
    labels = FuncFormatter(_decade_labels)
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 4.0))
    for ax, err, label in zip(axes, ("force_error", "sigma_error"), ("cutting force", "σxx at the sample points")):
        for variant in sorted({r["variant"] for r in rows}):
            pts = sorted(
                (r["wall_time"], r[err], r["value"])
                for r in rows
                if r["variant"] == variant and r.get("converged") and np.isfinite(r.get(err, np.nan)) and r[err] > 0
            )
            if pts:
                t, e, _ = zip(*pts)
                ax.loglog(t, e, "o-", label=variant.upper().replace("APFEM", "A-PFEM"))
                for ti, ei, vi in pts:
                    ax.annotate(f"{vi:g}", (ti, ei), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel(f"relative error, {label}")
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_formatter(labels)
            axis.set_minor_formatter(labels)
        ax.tick_params(which="minor", labelsize=7)
        ax.grid(alpha=0.3, which="both")
        if ax.lines:
            ax.legend(fontsize=8)
        else:  # e.g. sample points outside every run's mesh: say so rather than draw an empty frame
            ax.text(0.5, 0.5, "no finite errors", ha="center", va="center", transform=ax.transAxes)
    if ref is not None:
        sigma = f"{ref['variant']} at {key} = {ref['value']:g}"
        if ref.get("force_reference", "").startswith("extrapolated"):
            how = ref["force_reference"]
            title = f"force reference: {ref['variant']} {how}, {ref['cutting_force']:.5g} N/mm; σxx: {sigma}"
        else:
            title = f"reference: {sigma}"
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return save(fig, path)
