"""Atomic writes give a file the mode a plain open() gives it (0666 less the umask, not
mkstemp's 0600), never set the process's umask (other threads creating files would see
it change), and leave the old file and no temporary behind when the writer fails."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from twolink_pin import _atomic
from twolink_pin._atomic import atomic_write, umask, write_bytes, write_text
from twolink_pin.errors import OutputPathError

posix_only = pytest.mark.skipif(os.name != "posix", reason="file modes and the umask are POSIX")


def _proc_umask() -> int | None:
    """The umask as the kernel reports it (Linux), read here independently of _atomic."""
    try:
        lines = Path("/proc/self/status").read_text().splitlines()
    except OSError:
        return None
    return next((int(line.split()[1], 8) for line in lines if line.startswith("Umask:")), None)


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


MASKS = (0o002, 0o027, 0o077)


@posix_only
def test_written_files_get_the_mode_a_plain_open_gives(tmp_path):
    # A fresh interpreter, so that setting the umask does not touch the test process's.
    # Each umask is set after the import: the mode must follow the umask of the moment.
    script = f"""
import json, os, sys
from pathlib import Path
from twolink_pin._atomic import atomic_write, umask, write_bytes, write_text
seen = {{}}
for mask in {MASKS!r}:
    folder = Path(sys.argv[1]) / oct(mask)
    folder.mkdir()
    os.umask(mask)
    with open(folder / "plain.txt", "w") as fh:
        fh.write("plain")
    write_text(folder / "text.txt", "text")
    write_bytes(folder / "bytes.bin", b"bytes")
    atomic_write(folder / "callback.bin", lambda fh: fh.write(b"callback"), binary=True)
    seen[oct(mask)] = umask()
print(json.dumps(seen))
"""
    done = subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True, timeout=120,
                          check=False)
    assert done.returncode == 0, done.stderr
    for mask in MASKS:
        folder = tmp_path / oct(mask)
        expected = 0o666 & ~mask
        assert _mode(folder / "plain.txt") == expected
        for name in ("text.txt", "bytes.bin", "callback.bin"):
            assert _mode(folder / name) == expected, (oct(mask), name)
        assert sorted(p.name for p in folder.iterdir()) == ["bytes.bin", "callback.bin", "plain.txt", "text.txt"]
    if _proc_umask() is not None:  # Linux: umask() reads the current value, not the one at import
        assert json.loads(done.stdout) == {oct(mask): mask for mask in MASKS}


def test_atomic_writes_never_set_the_umask(tmp_path, monkeypatch):
    calls: list[int] = []
    monkeypatch.setattr(os, "umask", lambda mask: calls.append(mask) or 0o022)
    write_text(tmp_path / "a.txt", "a")
    write_bytes(tmp_path / "b.bin", b"b")
    atomic_write(tmp_path / "c.txt", lambda fh: fh.write("c"), binary=False)
    if _proc_umask() is not None:
        umask()
    assert calls == []
    assert (tmp_path / "a.txt").read_text() == "a" and (tmp_path / "c.txt").read_text() == "c"


@posix_only
def test_a_thread_creating_files_meanwhile_sees_a_constant_umask(tmp_path):
    writes, theirs = tmp_path / "atomic", tmp_path / "theirs"
    writes.mkdir()
    theirs.mkdir()
    expected = 0o666 & ~umask()
    finished = threading.Event()
    modes: list[int] = []

    def create_files() -> None:
        i = 0
        while not finished.is_set() or i < 50:
            path = theirs / f"{i}.txt"
            os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            modes.append(_mode(path))
            i += 1

    other = threading.Thread(target=create_files)
    other.start()
    try:
        for i in range(300):
            write_text(writes / f"{i}.txt", str(i))
    finally:
        finished.set()
        other.join()
    assert len(modes) >= 50 and set(modes) == {expected}
    assert {_mode(p) for p in writes.iterdir()} == {expected}


def test_a_failing_writer_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "kept.txt"
    write_text(target, "old")

    def fail(fh) -> None:
        fh.write("half of the new")
        raise RuntimeError("writer failed")

    with pytest.raises(RuntimeError, match="writer failed"):
        atomic_write(target, fail, binary=False)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["kept.txt"]


def test_a_taken_temporary_name_is_skipped(tmp_path, monkeypatch):
    names = iter(["taken", "taken", "free"])
    monkeypatch.setattr(_atomic.secrets, "token_hex", lambda n: next(names))
    (tmp_path / ".out.txt.taken.tmp").write_text("someone else's")
    write_text(tmp_path / "out.txt", "ours")
    assert (tmp_path / "out.txt").read_text() == "ours"
    assert (tmp_path / ".out.txt.taken.tmp").read_text() == "someone else's"


def test_a_missing_folder_is_refused(tmp_path):
    with pytest.raises(OutputPathError, match="does not exist"):
        write_text(tmp_path / "no" / "such.txt", "x")
