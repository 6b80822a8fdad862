"""A drawn figure written as a PNG file, atomically (the figure files of the commands).

The ``plot_*`` functions of each analysis draw a result object onto a matplotlib figure; the
``write_figures`` beside them save those figures with :func:`write_png`, which renders the
PNG in memory and writes it with :func:`flyby.io.atomic.atomic_write_bytes` (a file is whole or
absent, never half written). No pyplot: the caller's backend stays as it is.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

from flyby.io.atomic import atomic_write_bytes

__all__ = ["png_bytes", "write_png"]


def png_bytes(fig, dpi: int = 110, tight: bool = False) -> bytes:
    """The PNG of matplotlib figure `fig` at `dpi`; `tight`: cropped to what was drawn."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, **({"bbox_inches": "tight"} if tight else {}))
    return buf.getvalue()


def write_png(path: str | os.PathLike, fig, dpi: int = 110, tight: bool = False) -> Path:
    """Write `fig` as a PNG file at `path`, atomically; the path written."""
    return atomic_write_bytes(Path(path), png_bytes(fig, dpi, tight))
