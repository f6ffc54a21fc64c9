"""Catch what Pinocchio's URDF parser (urdfdom) prints, for the error message.

urdfdom reports a problem through console_bridge just before Pinocchio raises a bare
"The XML stream does not contain a valid URDF model"; console_bridge writes the report to
``std::cerr``.  :func:`capture_stderr` points file descriptor 2 at a temporary file for
the block and puts it back on every path; the library puts the text into the
:class:`~twolink_pin.errors.URDFError` it raises, and none of it reaches the terminal.  A
module lock serialises the captures, so two threads building models never see each
other's messages.  The price: what another thread writes to fd 2 during the block (the
build of one model: about 0.2 ms for the shipped two-link URDF, 0.5 ms for a UR5) is
caught with urdfdom's text and not shown.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
import threading
from collections.abc import Iterator

_LOCK = threading.Lock()


class CapturedOutput:
    """Text the native parser printed inside :func:`capture_stderr` (set after the block)."""

    def __init__(self) -> None:
        self.text = ""


@contextlib.contextmanager
def capture_stderr() -> Iterator[CapturedOutput]:
    """Catch what is written to file descriptor 2 during the block; the text is in ``.text`` afterwards."""
    captured = CapturedOutput()
    with _LOCK, tempfile.TemporaryFile() as sink:
        try:
            saved = os.dup(2)
        except OSError:  # fd 2 is closed: nothing would reach a terminal anyway
            yield captured
            return
        _flush_python_stderr()
        os.dup2(sink.fileno(), 2)
        try:
            yield captured
        finally:  # the text matters most when the block raises
            _flush_python_stderr()
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            captured.text = sink.read().decode("utf-8", "replace").strip()


def _flush_python_stderr() -> None:
    """Flush ``sys.stderr`` (which may be ``None`` or closed) so its text stays on its side."""
    with contextlib.suppress(AttributeError, OSError, ValueError):
        sys.stderr.flush()
