"""Capture what native libraries (urdfdom, console_bridge) print on file descriptor 2.

Pinocchio's URDF parser reports problems by printing to the process's stderr before it
raises.  The library wraps those errors in its own; this context manager keeps the
printed text out of the user's terminal and hands it to the error message instead.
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
    """Text printed on fd 2 inside :func:`capture_stderr` (available after the block)."""

    def __init__(self) -> None:
        self.text = ""


@contextlib.contextmanager
def capture_stderr() -> Iterator[CapturedOutput]:
    """Redirect fd 2 to a temporary file for the duration of the block."""
    captured = CapturedOutput()
    with _LOCK:
        fd = 2  # native code writes to the process's fd 2, whatever sys.stderr is
        with tempfile.TemporaryFile(mode="w+b") as sink:
            sys.stderr.flush()
            saved = os.dup(fd)
            os.dup2(sink.fileno(), fd)
            try:
                yield captured
            finally:
                sys.stderr.flush()
                os.dup2(saved, fd)
                os.close(saved)
                sink.seek(0)
                captured.text = sink.read().decode("utf-8", "replace").strip()
