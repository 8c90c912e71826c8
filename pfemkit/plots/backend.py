"""matplotlib, imported when a figure is drawn, with a one-line error when it is missing."""

from ..errors import PfemkitError

INSTALL_HINT = "pip install 'pfemkit[viz]'"


def require_matplotlib():
    """Raise :class:`~pfemkit.errors.PfemkitError` (one line, how to install it) unless matplotlib imports."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise PfemkitError(f"figures need matplotlib: {INSTALL_HINT}") from None


def pyplot():
    """``matplotlib.pyplot`` on the file-only Agg backend (no display needed)."""
    require_matplotlib()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path, dpi=130):
    """Write ``fig`` to ``path`` as PNG (atomically) and close it; return ``path``."""
    import matplotlib.pyplot as plt

    from ..io.atomic import write_with

    write_with(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format="png", bbox_inches="tight"))
    plt.close(fig)
    return path
