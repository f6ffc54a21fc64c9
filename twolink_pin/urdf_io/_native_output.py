"""Catch what Pinocchio's URDF parser (urdfdom) prints, for the error message.

urdfdom reports a problem through console_bridge (``CONSOLE_BRIDGE_logError``) just
before Pinocchio raises a bare "The XML stream does not contain a valid URDF model";
console_bridge's default handler writes the report to ``std::cerr``.  The library wraps
the failure in a :class:`~twolink_pin.errors.URDFError` whose message carries that
report, and keeps it off the user's terminal.

How, and what it costs:

* **console_bridge's own handler (the normal case).**  console_bridge lets a program
  choose where its messages go (``console_bridge::useOutputHandler``) and ships a
  handler that writes them to a file (``OutputHandlerFile``).  :func:`capture_stderr`
  installs one, pointed at a temporary file, for the duration of the block and then
  puts the previous handler back.  File descriptor 2 is never touched, so nothing any
  other thread prints (Python, ``logging``, other native libraries) is hidden.  What
  remains process-wide is console_bridge's single handler slot: a console_bridge
  message from another thread *during* the block (a URDF parsed by Pinocchio outside
  this library) lands in the captured text instead of on the terminal.
* **File descriptor 2 (the fallback).**  When console_bridge cannot be reached through
  :mod:`ctypes` (no ``RTLD_NOLOAD``, e.g. Windows; a urdfdom linked statically), the
  block redirects fd 2 itself to a temporary file and restores it on every path.  Then
  everything the process writes to fd 2 during the build (milliseconds) is captured
  and dropped; this is the price of catching urdfdom's text there.

Either way a module lock serialises the captures, so two threads building models never
see each other's messages.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import os
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

_LOCK = threading.Lock()

#: The shared-object names console_bridge 1.x is loaded under (Linux, macOS).
_SONAMES = ("libconsole_bridge.so.1.0", "libconsole_bridge.1.0.dylib")
#: Bytes reserved for one ``OutputHandlerFile`` (a vtable pointer and a ``FILE*``: 16 on
#: 64-bit platforms); generous so that a larger future layout still fits.
_HANDLER_BYTES = 256


class CapturedOutput:
    """Text the native parser printed inside :func:`capture_stderr` (set after the block)."""

    def __init__(self) -> None:
        self.text = ""


class _ConsoleBridge:
    """The few console_bridge functions the capture calls (Itanium C++ ABI names)."""

    def __init__(self, lib: ctypes.CDLL) -> None:
        def function(name: str, restype: type | None, *argtypes: type) -> Callable[..., Any]:
            fn = getattr(lib, name)  # AttributeError when the symbol is missing
            fn.restype, fn.argtypes = restype, list(argtypes)
            return fn

        self.get_handler = function("_ZN14console_bridge16getOutputHandlerEv", ctypes.c_void_p)
        self.use_handler = function("_ZN14console_bridge16useOutputHandlerEPNS_13OutputHandlerE",
                                    None, ctypes.c_void_p)
        self.file_handler = function("_ZN14console_bridge17OutputHandlerFileC1EPKc",
                                     None, ctypes.c_void_p, ctypes.c_char_p)
        self.destroy_file_handler = function("_ZN14console_bridge17OutputHandlerFileD1Ev", None, ctypes.c_void_p)


def _loaded_console_bridge_paths() -> list[str]:
    """Paths of the console_bridge libraries mapped into this process (Linux), else ``[]``."""
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as maps:
            paths = {line.split(maxsplit=5)[-1].strip() for line in maps if "libconsole_bridge" in line}
    except OSError:
        return []
    return sorted(p for p in paths if Path(p).name.startswith("libconsole_bridge"))


@functools.lru_cache(maxsize=1)
def _console_bridge() -> _ConsoleBridge | None:
    """console_bridge as Pinocchio loaded it, or ``None`` when it cannot be reached.

    ``RTLD_NOLOAD`` returns only a library already in the process, so the handler is
    installed in the very instance urdfdom logs through, never in a second copy.
    """
    import pinocchio  # noqa: F401 - loads urdfdom and console_bridge

    noload = getattr(os, "RTLD_NOLOAD", None)
    if noload is None:
        return None
    for name in (*_loaded_console_bridge_paths(), *_SONAMES):
        try:
            return _ConsoleBridge(ctypes.CDLL(name, mode=noload))
        except (OSError, AttributeError):
            continue
    return None


@contextlib.contextmanager
def capture_stderr() -> Iterator[CapturedOutput]:
    """Catch urdfdom's messages during the block; their text is in ``.text`` afterwards.

    See the module docstring for how (console_bridge's file handler, else fd 2) and what
    each way shares with the rest of the process.
    """
    bridge = _console_bridge()
    with _LOCK, tempfile.TemporaryDirectory(prefix="twolink-native-") as folder:
        sink = Path(folder) / "messages.txt"
        captured = CapturedOutput()
        capture = _through_console_bridge(bridge, sink) if bridge is not None else _through_fd2(sink)
        try:
            with capture:
                yield captured
        finally:  # the text matters most when the block raises
            captured.text = sink.read_bytes().decode("utf-8", "replace").strip() if sink.exists() else ""


@contextlib.contextmanager
def _through_console_bridge(bridge: _ConsoleBridge, sink: Path) -> Iterator[None]:
    """Route console_bridge's messages to ``sink`` for the block, then restore its handler."""
    handler = (ctypes.c_void_p * (_HANDLER_BYTES // ctypes.sizeof(ctypes.c_void_p)))()  # pointer-aligned
    address = ctypes.addressof(handler)
    bridge.file_handler(address, os.fsencode(sink))  # fopen(sink, "a") creates the file
    if not sink.exists():  # console_bridge could not open it (and said so on stderr)
        bridge.destroy_file_handler(address)
        with _through_fd2(sink):
            yield
        return
    previous = bridge.get_handler()
    bridge.use_handler(address)
    try:
        yield
    finally:
        # useOutputHandler also keeps the handler it replaces, for
        # restorePreviousOutputHandler; setting the previous one twice leaves no
        # pointer to ours, which is destroyed next.
        bridge.use_handler(previous)
        bridge.use_handler(previous)
        bridge.destroy_file_handler(address)  # fclose: the messages are on disk


@contextlib.contextmanager
def _through_fd2(sink: Path) -> Iterator[None]:
    """Point file descriptor 2 at ``sink`` for the block; put it back on every path."""
    try:
        saved = os.dup(2)
    except OSError:  # fd 2 is closed: nothing would reach a terminal anyway
        yield
        return
    _flush_python_stderr()
    try:
        with open(sink, "wb") as out:
            os.dup2(out.fileno(), 2)
        yield
    finally:
        _flush_python_stderr()
        os.dup2(saved, 2)
        os.close(saved)


def _flush_python_stderr() -> None:
    """Flush ``sys.stderr`` (which may be ``None`` or closed) so its text stays on its side."""
    with contextlib.suppress(AttributeError, OSError, ValueError):
        sys.stderr.flush()
