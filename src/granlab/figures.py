"""Figures: headless matplotlib (imported only when a figure is drawn) and atomic PNG writes."""

from __future__ import annotations

import os
from pathlib import Path


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_png(fig, out: Path, dpi: int = 110) -> Path:
    """Write a figure atomically (temporary file, then rename) and close it."""
    tmp = out.with_name(f".{out.name}.tmp")
    fig.savefig(tmp, dpi=dpi, format="png")
    pyplot().close(fig)
    os.replace(tmp, out)
    return out
