"""The command line's standard streams and signals, set up once by :func:`twolink_pin.cli.main`.

* **Any name prints.**  stdout and stderr write characters their encoding lacks as
  backslash escapes (``Gelenk_\\xe41`` under ``LC_ALL=C``), never a UnicodeEncodeError.
* **A stdout that cannot be written ends the command as a Unix tool ends.**  A pipe closed
  by its reader (``twolink info paper | head -c1``) ends it quietly with status 141
  (128 + SIGPIPE, what a shell reports for a tool killed by SIGPIPE); any other write
  error (``> /dev/full``: ENOSPC, EIO) ends it with one line on stderr and status 1.  A
  stdout closed before the start (``>&-``) is refused before any work.  Either way no
  traceback, and nothing is written to stdout afterwards (not even at exit).
* **Closed descriptors are not reused.**  A closed stdin, stdout or stderr is opened on
  ``/dev/null`` first, so no file the command writes becomes descriptor 1 or 2 (where a
  child process or a stray write would land in it).
* **SIGTERM and SIGHUP unwind like Ctrl-C** (:class:`~twolink_pin.errors.StopRequested`),
  so temporaries are removed and servers stopped on the way out; a signal the parent
  left ignored stays ignored.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import signal
import sys
from collections.abc import Iterator
from typing import Any

from ..errors import StandardOutputFailed, StopRequested

EXIT_PIPE = 128 + 13  #: 141: a shell's status for a command ended by SIGPIPE
UNWINDING_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


class _Stdout(io.FileIO):
    """Descriptor 1, whose first failed write raises :class:`StandardOutputFailed`; later writes
    (the buffer flushed at exit) are dropped, so the failure is told once."""

    failed = False

    def write(self, data: Any) -> int:
        if self.failed:
            return len(data)
        try:
            return super().write(data) or 0
        except OSError as err:
            self.failed = True
            raise StandardOutputFailed(err) from err


def _open_closed_descriptors() -> set[int]:
    """Open ``/dev/null`` on each of descriptors 0, 1, 2 that is closed; returns those."""
    closed = set()
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            null = os.open(os.devnull, os.O_RDWR)
            if null != fd:
                os.dup2(null, fd)
                os.close(null)
            closed.add(fd)
    return closed


def _reraise(signum: int, frame: object) -> None:
    raise StopRequested(signum)


@contextlib.contextmanager
def standard_streams() -> Iterator[StandardOutputFailed | None]:
    """Within the block, the streams and signals as the module's text says; yields an
    :class:`StandardOutputFailed` to report if stdout was closed at the start, else ``None``.
    The signal handlers and ``sys.stdout`` come back on leaving.  A ``sys.stdout`` that
    is not the process's own (a test capturing it) is left as it is."""
    closed = _open_closed_descriptors()
    saved_out, saved_err = sys.stdout, sys.stderr
    own = sys.stdout is sys.__stdout__
    if own:
        original = sys.__stdout__
        sys.stdout = io.TextIOWrapper(
            io.BufferedWriter(_Stdout(1, "w", closefd=False)),
            encoding=getattr(original, "encoding", None) or "utf-8", errors="backslashreplace",
            line_buffering=bool(getattr(original, "line_buffering", False)),
            write_through=bool(getattr(original, "write_through", False)))
    if sys.stderr is None:
        sys.stderr = open(2, "w", closefd=False, errors="backslashreplace")  # noqa: SIM115 -- for the process
    elif isinstance(sys.stderr, io.TextIOWrapper):
        with contextlib.suppress(ValueError, OSError):
            sys.stderr.reconfigure(errors="backslashreplace")
    previous = {}
    for sig in UNWINDING_SIGNALS:
        with contextlib.suppress(ValueError, OSError):  # off the main thread: leave them
            if signal.getsignal(sig) == signal.SIG_DFL:
                previous[sig] = signal.signal(sig, _reraise)
    try:
        yield StandardOutputFailed(OSError(errno.EBADF, "standard output is closed")) if own and 1 in closed else None
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if own:
            with contextlib.suppress(StandardOutputFailed, OSError, ValueError):
                sys.stdout.flush()
            sys.stdout = saved_out
        if saved_err is None:
            sys.stderr = saved_err


def say(line: str) -> None:
    """Print ``line`` on stderr; a stderr that cannot be written is left alone."""
    if sys.stderr is None:
        return
    with contextlib.suppress(OSError, ValueError):
        print(line, file=sys.stderr, flush=True)
