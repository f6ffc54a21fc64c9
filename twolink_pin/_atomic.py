"""Atomic file writes: write a temporary file in the target's folder, then rename it.

An interrupted write leaves either the old file or the new one, never half of one.
Every file the project writes (trajectories, reports, figures, pages, benchmark
results) goes through :func:`atomic_write`.  The file gets the mode an ordinary
``open(path, "w")`` would give it, not ``mkstemp``'s private 0600: the temporary file is
created with ``os.open(..., 0o666)``, so the kernel applies the umask (or the folder's
default ACL) at creation, exactly as it does for ``open``.  Nothing here sets the
umask: it is one value for the whole process, and setting it even for a moment would
race with other threads creating files.

Temporaries are named ``.NAME.twolink-partial.PID.RANDOM.tmp`` (NAME cut to
:data:`_NAME_KEPT` characters), so a user who finds one after a crash knows what it
was and which process wrote it.  Each save first removes the temporaries of the same
target whose writing process is gone (a save killed with SIGKILL or a power cut cannot
remove its own); a temporary of a live process is never touched.  A name no file can
have (a NUL, an empty name, more than 255 bytes, or an existing folder) is refused with
:class:`~twolink_pin.errors.OutputPathError` before anything is written.

An OSError met while writing (a full disk, a read-only file system, no permission) is
the same :class:`~twolink_pin.errors.OutputPathError`, naming the path and the cause;
the old file is kept and the temporary removed.  A command writing several files
wraps them in :func:`all_or_none`, so that a failure on one leaves none of them written.
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import os
import re
import secrets
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

from .errors import OutputPathError

#: How a temporary file is opened: a new file only (never an existing one or a symlink).
_CREATE_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
_NAME_ATTEMPTS = 100
_MARK = "twolink-partial"  #: the word every temporary's name carries
_NAME_KEPT = 200  #: [characters] of the target's name kept in a temporary's name (255 bytes at most in all)
_MAX_NAME_BYTES = 255  #: longest file name (bytes) of the usual file systems
_MAX_PATH_BYTES = 4096  #: Linux's PATH_MAX, the terminating NUL included


def atomic_write(path: str | os.PathLike, write: Callable[[IO[Any]], object], *, binary: bool) -> Path:
    """Call ``write(fh)`` on a temporary file next to ``path``, then ``os.replace`` it
    (what ``write`` returns is ignored).  Inside :func:`all_or_none` the rename waits
    for the end of the block.

    Raises:
        OutputPathError: ``path`` is a name no file can have, an existing folder, in a
            folder that does not exist, or cannot be written (a full disk, a read-only
            file system, no permission: the message names the path and the cause); the
            old file is kept and no temporary is left.
    """
    path = check_writable(path)
    folder = path.parent if str(path.parent) else Path(".")
    remove_stale_temporaries(path)
    try:
        fd, tmp = _create_temporary(folder, path.name)
    except OSError as err:
        raise cannot_write(path, err) from err
    try:
        mode = "wb" if binary else "w"
        kwargs: dict[str, Any] = {} if binary else {"encoding": "utf-8", "newline": ""}
        with os.fdopen(fd, mode, **kwargs) as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        pending = _PENDING.get()
        if pending is None:
            os.replace(tmp, path)
        else:
            pending.append((tmp, path))
    except BaseException as err:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(err, OSError):
            raise cannot_write(path, err) from err
        raise
    return path


def os_cause(err: OSError) -> str:
    """What an OSError says, with its errno's name: ``No space left on device, ENOSPC``."""
    code = errno.errorcode.get(err.errno or 0)
    return f"{err.strerror or err}{f', {code}' if code else ''}"


def cannot_write(path: str | os.PathLike, err: OSError) -> OutputPathError:
    """The library's error for an OSError met writing ``path``: the path and the cause."""
    return OutputPathError(f"{os.fspath(path)}: cannot be written ({os_cause(err)})", path=os.fspath(path))


def check_writable(path: str | os.PathLike) -> Path:
    """``path`` as a :class:`~pathlib.Path` once a file could be written there: a name a
    file can have (:func:`check_output_name`), not a folder, in a folder that exists and
    that this process may write (a read-only file system or a folder without write
    permission is seen here, before any work; a full disk only when writing).

    Raises:
        OutputPathError: naming the path and what is wrong.
    """
    path = check_output_name(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise OutputPathError(f"{path}: the folder {folder} does not exist", path=str(path))
    if path.is_dir():
        raise OutputPathError(f"{path}: is a folder; give a file name to write", path=str(path))
    if not os.access(folder, os.W_OK | os.X_OK):
        try:
            read_only = bool(os.statvfs(folder).f_flag & os.ST_RDONLY)
        except OSError:
            read_only = False
        code = errno.EROFS if read_only else errno.EACCES
        raise OutputPathError(f"{path}: cannot be written ({os_cause(OSError(code, os.strerror(code)))}: "
                              f"folder {folder})", path=str(path))
    return path


_PENDING: contextvars.ContextVar[list[tuple[Path, Path]] | None] = contextvars.ContextVar("_PENDING", default=None)


@contextlib.contextmanager
def all_or_none() -> Iterator[None]:
    """Within the block, :func:`atomic_write` writes each file to its temporary but
    renames none: at the end of the block every one is renamed into place, or, if the
    block raises (a full disk on the second file, Ctrl-C), every temporary is removed and
    every old file is kept.  For a command writing several outputs (a run and its JSON,
    a report and its figures): a failure leaves none of them half-done.  Nested blocks
    join the outer one."""
    if _PENDING.get() is not None:
        yield
        return
    pending: list[tuple[Path, Path]] = []
    token = _PENDING.set(pending)
    try:
        yield
    except BaseException:
        _discard(pending)
        raise
    finally:
        _PENDING.reset(token)
    for done, (tmp, path) in enumerate(pending):
        try:
            os.replace(tmp, path)
        except OSError as err:
            _discard(pending[done:])
            raise cannot_write(path, err) from err


def _discard(pending: list[tuple[Path, Path]]) -> None:
    for tmp, _path in pending:
        with contextlib.suppress(OSError):
            os.unlink(tmp)


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write UTF-8 text to ``path`` atomically."""
    return atomic_write(path, lambda fh: fh.write(text), binary=False)


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    return atomic_write(path, lambda fh: fh.write(data), binary=True)


def check_output_name(path: str | os.PathLike) -> Path:
    """``path`` as a :class:`~pathlib.Path` once its name is one a file can have.

    Raises:
        OutputPathError: a NUL character, an empty name (``""``, ``"."``, ``".."``), a
            final name over 255 bytes or a path of 4096 bytes or more; the message names
            the path.
    """
    text = os.fspath(path)
    if isinstance(text, bytes):
        text = os.fsdecode(text)
    if "\0" in text:
        raise OutputPathError(f"{text!r}: an output path cannot contain a NUL character "
                              f"(at character {text.index(chr(0))})", path=text)
    out = Path(text)
    if not text or out.name in ("", ".", ".."):
        raise OutputPathError(f"{text!r}: not a file name to write", path=text)
    whole = len(os.fsencode(text))
    if whole >= _MAX_PATH_BYTES:
        raise OutputPathError(f"{text[:60]}...: the path is {whole} bytes, longer than the {_MAX_PATH_BYTES - 1} "
                              "the system allows", path=text)
    size = len(os.fsencode(out.name))
    if size > _MAX_NAME_BYTES:
        raise OutputPathError(f"{text[:60]}...: the file name is {size} bytes, longer than the "
                              f"{_MAX_NAME_BYTES} a file system allows", path=text)
    return out


def temporary_prefix(name: str) -> str:
    """The start of the name of every temporary of target ``name``: ``.NAME.twolink-partial.``
    (then the writer's PID, a random part and ``.tmp``)."""
    return f".{name[:_NAME_KEPT]}.{_MARK}."


_prefix = temporary_prefix
_TAIL = re.compile(r"^(\d+)\.[0-9a-z_]+\.tmp$")


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this machine (signal 0 checks without sending)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError):  # OverflowError: no pid is that large
        return False
    except PermissionError:  # another user's process: alive
        return True
    return True


def stale_temporaries(path: str | os.PathLike, *, folders: bool = False) -> list[Path]:
    """The temporaries of target ``path`` left by processes that are gone (regular
    files only, or with ``folders`` folders only; never a symlink; a temporary of a live
    process is not stale)."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    prefix = _prefix(path.name)
    found = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return []
    for entry in entries:
        if not entry.name.startswith(prefix):
            continue
        match = _TAIL.match(entry.name[len(prefix):])
        if match is None or _alive(int(match.group(1))):
            continue
        with contextlib.suppress(OSError):
            if entry.is_dir(follow_symlinks=False) if folders else entry.is_file(follow_symlinks=False):
                found.append(folder / entry.name)
    return found


def remove_stale_temporaries(path: str | os.PathLike, *, folders: bool = False) -> list[Path]:
    """Remove :func:`stale_temporaries` of ``path`` (files, or with ``folders`` the
    temporary folders a store is built in); returns those removed."""
    removed = []
    for tmp in stale_temporaries(path, folders=folders):
        with contextlib.suppress(FileNotFoundError):
            if folders:
                shutil.rmtree(tmp)
            else:
                os.unlink(tmp)
            removed.append(tmp)
    return removed


def _create_temporary(folder: Path, name: str) -> tuple[int, Path]:
    """A new empty file ``.NAME.twolink-partial.PID.RANDOM.tmp`` in ``folder``, open for
    writing, with the mode ``open`` would give it (0666 less the umask)."""
    for _ in range(_NAME_ATTEMPTS):
        tmp = folder / f"{_prefix(name)}{os.getpid()}.{secrets.token_hex(4)}.tmp"
        with contextlib.suppress(FileExistsError):
            return os.open(tmp, _CREATE_FLAGS, 0o666), tmp
    raise FileExistsError(errno.EEXIST, f"no unused temporary file name for {name} after {_NAME_ATTEMPTS} tries",
                          str(folder))


def _umask_from_proc() -> int | None:
    """The umask from the ``Umask:`` line of ``/proc/self/status`` (Linux >= 4.7), else ``None``."""
    try:
        with open("/proc/self/status", encoding="ascii", errors="replace") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, IndexError, ValueError):
        pass
    return None


def _umask_at_import() -> int:
    """The umask, read once when the module is imported.

    Without ``/proc`` the only way to read it is to set it and set it back; that happens
    here, once, at import (normally before any thread of the program starts), and with
    the strict 077 in between, so a file another thread creates in that instant is at
    worst too private, never too open.
    """
    found = _umask_from_proc()
    if found is not None:
        return found
    mask = os.umask(0o077)
    os.umask(mask)
    return mask


_UMASK_AT_IMPORT = _umask_at_import()


def umask() -> int:
    """The process's umask (permission bits a new file does not get), read without setting it.

    On Linux it is read from ``/proc/self/status`` at every call, so a later ``os.umask``
    is seen; elsewhere it is the value read when this module was imported.
    """
    found = _umask_from_proc()
    return _UMASK_AT_IMPORT if found is None else found
