"""Runs shown inline in a Jupyter notebook.

:func:`show` puts the offline page of :func:`~twolink_pin.viz.export_html` (the 3D
view with its play/scrub controls and the angle, velocity and energy plots) in an
``<iframe srcdoc=...>``: the whole page travels inside the notebook's output, so it
plays without a server, in a notebook saved, shared or opened offline.
:func:`live_cell` shows a live viewer's page (meshcat's own viewer, served by the
embedded server) in an ``<iframe src=...>``, the way meshcat's ``jupyter_cell`` does;
:meth:`LiveViewer.jupyter_cell <twolink_pin.viz.LiveViewer.jupyter_cell>` is the same.

Both return an :class:`IPython.display.HTML` object: the last expression of a cell is
displayed, or pass it to :func:`IPython.display.display`.

The page is escaped as an HTML attribute value (``&``, ``<``, ``>``, ``"`` and ``'``), which
the browser undoes exactly before it parses the page, and the frame is sandboxed
(``allow-scripts`` only): the page's scripts run, in an origin of their own, with no access
to the notebook around them.  The live page comes from the server's own origin
(127.0.0.1 at its port), which is not the notebook's.
"""

from __future__ import annotations

import html
import os
from typing import TYPE_CHECKING, Protocol

from twolink_pin.errors import VizError
from twolink_pin.model.arm import Arm
from twolink_pin.simulation.trajectory import Trajectory

from .animation import DEFAULT_FPS
from .html import page_html

if TYPE_CHECKING:
    from IPython.display import HTML


class ShownViewer(Protocol):
    """What :func:`live_cell` needs of a viewer (a :class:`~twolink_pin.viz.LiveViewer`)."""

    @property
    def url(self) -> str:
        """The web URL of the viewer's page."""

    @property
    def closed(self) -> bool:
        """Whether the viewer was closed."""


DEFAULT_HEIGHT = 520  # [px] of the frame in the notebook
MAX_HEIGHT = 10_000  # [px]


def _height(height: object) -> int:
    if isinstance(height, bool) or not isinstance(height, int) or not 50 <= height <= MAX_HEIGHT:
        raise VizError(f"height must be an integer number of pixels from 50 to {MAX_HEIGHT}, got {height!r}")
    return height


def _frame(attribute: str, height: int, title: str, *, sandbox: str | None) -> str:
    """A resizable ``<div>`` holding one iframe with ``attribute`` (already escaped)."""
    guard = "" if sandbox is None else f' sandbox="{sandbox}"'
    return (f'<div class="twolink-frame" style="height: {height}px; width: 100%; overflow: hidden; '
            f'resize: vertical">'
            f'<iframe {attribute} title="{html.escape(title, quote=True)}"{guard} '
            'style="width: 100%; height: 100%; border: none"></iframe></div>')


def _display(markup: str) -> HTML:
    try:
        from IPython.display import HTML
    except ImportError as err:  # meshcat needs IPython, so it is normally there
        from twolink_pin.errors import DependencyError

        raise DependencyError("showing a run in a notebook needs IPython (pip install ipython)") from err
    return HTML(markup)


def frame_html(page: str, *, height: int = DEFAULT_HEIGHT, title: str = "twolink-pin run") -> str:
    """The markup of a frame showing the HTML document ``page`` (through ``srcdoc``)."""
    return _frame(f'srcdoc="{html.escape(page, quote=True)}"', _height(height), title, sandbox="allow-scripts")


def show(run: Trajectory | str | os.PathLike, arm: Arm | None = None, *, height: int = DEFAULT_HEIGHT,
         fps: float = DEFAULT_FPS, title: str | None = None) -> HTML:
    """The run's offline page (as :func:`~twolink_pin.viz.export_html` writes it) in a
    notebook cell.

    Args:
        run: The motion, or the path of a saved one (``.npz`` or ``.csv``).
        arm: The arm it was recorded on (default: the one the run's metadata names).
        height: Height of the frame [px], 50..10 000 (it can be resized by its corner).
        fps: Frame rate of the page's animation [frames/s].
        title: The page's title (default: from the run's source).

    Returns:
        An :class:`IPython.display.HTML` object (shown when it is a cell's last value).

    Raises:
        TrajectoryFileError: a saved run cannot be read.
        TrajectoryMismatchError: the run's joints are not the arm's.
        VizError: a bad height or fps, or a geometry that cannot be drawn.
    """
    height = _height(height)
    trajectory = run if isinstance(run, Trajectory) else Trajectory.load(run, arm)
    if arm is None:
        arm = trajectory.arm()
    page = page_html(arm, trajectory, fps=fps, title=title)
    label = title or f"twolink-pin: {trajectory.metadata.source or arm.source}"
    return _display(frame_html(page, height=height, title=label))


def live_cell(viewer: ShownViewer, *, height: int = DEFAULT_HEIGHT) -> HTML:
    """The live viewer's page (meshcat's viewer at ``viewer.url``) in a notebook cell;
    what :func:`~twolink_pin.viz.play` streams to ``viewer`` shows there.

    The browser showing the notebook must reach ``viewer.url`` (127.0.0.1): a notebook
    served from another machine needs that port forwarded to the same port number, as
    the server answers only requests addressed to the loopback name at its own port.

    Args:
        viewer: An open :class:`~twolink_pin.viz.LiveViewer`.
        height: Height of the frame [px], 50..10 000.

    Raises:
        ViewerServerError: the viewer is closed or has no web URL (a server given by a
            ZMQ URL that did not say it).
    """
    from twolink_pin.errors import ViewerServerError

    height = _height(height)
    if not viewer.url or not viewer.url.startswith(("http://", "https://")):
        raise ViewerServerError(f"the viewer has no web page to show (url {viewer.url!r})", url=viewer.url)
    if viewer.closed:
        raise ViewerServerError("the viewer is closed", url=viewer.url)
    src = f'src="{html.escape(viewer.url, quote=True)}"'
    # Another origin than the notebook's (its port), so it cannot reach the notebook;
    # not sandboxed, as meshcat's own cell, so that its save and capture buttons work.
    return _display(_frame(src, height, f"meshcat at {viewer.url}", sandbox=None))
