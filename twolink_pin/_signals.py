"""Signals held while native code calls back into Python.

A signal handler that raises (Python's own for Ctrl-C, ``KeyboardInterrupt``; the
command line's for SIGTERM and SIGHUP) raises in whatever Python code runs next.  When
that code is a callback of a C++ library (Crocoddyl calling the arm's Python action
model in its solve), the exception crosses C++ frames that do not expect it, and the
process aborts (``terminate called after throwing an instance of
'boost::python::error_already_set'``): no clean exit, temporaries left.
:func:`held_signals` records SIGINT, SIGTERM and SIGHUP within such a call and sends
the first one again on leaving, so it acts (with the handler in place before) as soon as
the native call has returned.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Iterator

HELD = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


@contextlib.contextmanager
def held_signals() -> Iterator[None]:
    """Within the block, SIGINT, SIGTERM and SIGHUP are recorded, not acted on; on
    leaving, the previous handlers come back and the first signal recorded is sent again.
    A signal left ignored stays ignored; off the main thread (where no handler can be
    set) the block runs unchanged."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = {}
    for sig in HELD:
        handler = signal.getsignal(sig)
        if handler is not signal.SIG_IGN and handler is not None:
            previous[sig] = signal.signal(sig, lambda signum, _frame: caught.append(signum))
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if caught:
            os.kill(os.getpid(), caught[0])
