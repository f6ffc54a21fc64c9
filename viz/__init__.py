"""meshcat views of recorded motion (installed as ``twolink_pin.viz``).

:func:`export_html` writes one self-contained offline page (the 3D view with its
animation controls and the angle, velocity and energy plots beside it); :func:`play`
streams a motion to a meshcat server in real time.  In a Jupyter notebook,
:func:`show` displays a run's offline page inline, and :meth:`LiveViewer.jupyter_cell`
the live viewer (module :mod:`twolink_pin.viz.notebook`).
"""

from twolink_pin.errors import (
    BrowserTimeoutError,
    TrajectoryMismatchError,
    ViewerServerError,
    VizError,
    VizWarning,
)

from .html import export_html
from .live import LiveViewer, play
from .notebook import live_cell, show

__all__ = [
    "BrowserTimeoutError",
    "LiveViewer",
    "TrajectoryMismatchError",
    "ViewerServerError",
    "VizError",
    "VizWarning",
    "export_html",
    "live_cell",
    "play",
    "show",
]
