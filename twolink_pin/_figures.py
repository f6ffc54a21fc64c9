"""The one figure convention: a :class:`matplotlib.figure.Figure` on the Agg canvas.

No pyplot (no global list of figures, nothing to close) and no ``matplotlib.use``: the
user's backend is never switched.  Every figure is saved through
:func:`~twolink_pin._atomic.atomic_write`.  matplotlib is imported on the first figure.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._atomic import atomic_write
from .errors import OutputPathError

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def new_figure(**options: Any) -> Figure:
    """``Figure(**options)`` (``figsize`` [in], ``layout``, ...) drawn by the Agg canvas."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**options)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: str | os.PathLike, *, dpi: float, **options: Any) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix, PNG without one) through a temporary file and a rename.

    Raises:
        OutputPathError: the folder of ``path`` does not exist (it is not created: a
            mistyped folder must not appear on the user's disk).
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise OutputPathError(f"{path}: folder {path.parent} does not exist", path=str(path))
    fmt = path.suffix.lstrip(".") or "png"
    return atomic_write(path, lambda fh: fig.savefig(fh, dpi=dpi, format=fmt, **options), binary=True)
