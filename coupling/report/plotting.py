"""matplotlib without a screen (Agg), and figures saved atomically as PNG: shared by the report
and the validation cases."""
from __future__ import annotations

from pathlib import Path

from sph_core.atomic import atomic_path_write

DPI = 120


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path) -> Path:
    """fig as a PNG at path (atomically), then closed."""
    path = Path(path)
    atomic_path_write(path, lambda p: fig.savefig(p, dpi=DPI, format="png"))
    pyplot().close(fig)
    return path
