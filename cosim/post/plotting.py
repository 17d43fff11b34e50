"""Matplotlib helpers shared by the run, batch and study figures (headless, PNG)."""

from __future__ import annotations

from pathlib import Path


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (no display needed), imported on first use."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path: Path, dpi: int = 120, crop: bool = False, tight: bool = True) -> Path:
    """Write ``fig`` as a PNG at ``path`` (folders made), ``dpi`` dots per inch, and close it.

    Without ``crop`` the figure is first laid out tightly (``tight_layout``), unless it has a
    layout engine of its own (e.g. ``layout="constrained"``) or was laid out by hand (``tight``
    false); with ``crop`` the image is cut to what is drawn (``bbox_inches="tight"``) and the
    layout is left as it is. Returns ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if crop:
        fig.savefig(path, dpi=dpi, bbox_inches="tight")
    else:
        if tight and fig.get_layout_engine() is None:
            fig.tight_layout()
        fig.savefig(path, dpi=dpi)
    pyplot().close(fig)
    return path


def log_axes(ax) -> None:
    """Plain-number labels on log axes: decades and, within short spans, 2 and 5 times them."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    def label(v, _):
        return f"{v:g}"

    for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        if axis.get_scale() != "log":
            continue
        axis.set_major_formatter(FuncFormatter(label))
        if hi / lo < 300:
            axis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
            axis.set_minor_formatter(FuncFormatter(label))
        else:
            axis.set_minor_formatter(NullFormatter())
