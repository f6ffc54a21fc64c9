"""The machine around the program (issue 24), at the library level: a full disk while
writing (a real tmpfs where this runs as root, else ``os.fsync`` made to fail with
ENOSPC, said in the test's id), several outputs written all or none, a store created by
two processes at once, and signals held across a native call.  The command-line side of
each is in the hostile corpus (tests/hostile/cases/machine.py, streams.py, told.py)."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
from pathlib import Path

import pytest

from twolink_pin import _atomic
from twolink_pin._atomic import all_or_none, write_text
from twolink_pin._signals import held_signals
from twolink_pin.errors import OutputPathError

OLD = "old contents\n"


def _mount_full_tmpfs(folder: Path) -> bool:
    """A 64 KiB tmpfs at ``folder``, filled up; False where mounting is not allowed."""
    folder.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(folder)],
                                           capture_output=True).returncode != 0:
        return False
    (folder / "old.txt").write_text(OLD)
    try:
        with open(folder / "filler", "wb") as fh:
            while True:
                fh.write(b"\0" * 4096)
                fh.flush()
    except OSError:
        pass
    return True


@pytest.fixture(params=["tmpfs", "fsync-ENOSPC"])
def full_disk(request, tmp_path, monkeypatch):
    """A folder on a full disk holding ``old.txt``: a real full tmpfs, or (where a mount
    is impossible, and as a second kind: a disk whose blocks are allocated late reports
    ENOSPC at fsync) any folder where ``os.fsync`` fails with ENOSPC."""
    if request.param == "tmpfs":
        disk = tmp_path / "disk"
        if not _mount_full_tmpfs(disk):
            pytest.skip("mounting a tmpfs needs root; the fsync variant runs instead")
        yield disk
        subprocess.run(["umount", "-l", str(disk)], capture_output=True)
        return
    (tmp_path / "old.txt").write_text(OLD)

    def no_space(fd: int) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", no_space)
    yield tmp_path


def test_a_full_disk_is_an_output_path_error_and_keeps_the_old_file(full_disk):
    big = "x" * 200_000  # more than the tmpfs holds, and more than any buffer
    with pytest.raises(OutputPathError, match=r"old\.txt: cannot be written \(No space left on device, ENOSPC\)"):
        write_text(full_disk / "old.txt", big)
    assert (full_disk / "old.txt").read_text() == OLD
    assert not [p.name for p in full_disk.iterdir() if _atomic.temporary_prefix("old.txt") in p.name]


def test_several_outputs_are_written_all_or_none(tmp_path):
    (tmp_path / "a.json").write_text(OLD)
    with pytest.raises(OutputPathError, match="missing"):
        with all_or_none():
            write_text(tmp_path / "a.json", "new a")
            write_text(tmp_path / "b.png", "new b")
            assert (tmp_path / "a.json").read_text() == OLD  # nothing renamed inside the block
            write_text(tmp_path / "missing" / "c.txt", "c")  # fails: the two before are undone
    assert (tmp_path / "a.json").read_text() == OLD
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]
    with all_or_none():
        write_text(tmp_path / "a.json", "new a")
        write_text(tmp_path / "b.png", "new b")
    assert (tmp_path / "a.json").read_text() == "new a" and (tmp_path / "b.png").read_text() == "new b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.png"]


def test_an_interrupt_inside_all_or_none_leaves_no_temporary(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with all_or_none():
            write_text(tmp_path / "a.txt", "a")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(os.geteuid() != 0, reason="remounting read-only needs root")
def test_a_read_only_folder_is_refused_before_writing(tmp_path):
    disk = tmp_path / "ro"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(disk)]).returncode != 0:
        pytest.skip("cannot mount a tmpfs")
    try:
        subprocess.run(["mount", "-o", "remount,ro", str(disk)], check=True)
        with pytest.raises(OutputPathError, match=r"Read-only file system, EROFS"):
            _atomic.check_writable(disk / "out.json")
    finally:
        subprocess.run(["umount", "-l", str(disk)])


def test_a_store_created_meanwhile_by_another_sweep_is_joined(tmp_path, monkeypatch):
    pytest.importorskip("zarr")
    from twolink_pin import TwoLinkParameters, load_arm
    from twolink_pin.sweep import SweepStore, grid_study
    from twolink_pin.sweep import store as store_module

    arm = load_arm(TwoLinkParameters.paper("slender-rod"))
    study = grid_study(arm, ["q1=-3:3:4", "q2=-3:3:4"], t_final=0.1, dt=0.01, keep=["flip_time"],
                       chunk_points=4, backend="closed-form")
    target = tmp_path / "s.zarr"
    real = store_module._initialise

    def race(path: Path, given) -> None:  # the other sweep wins between our build and our rename
        real(path, given)
        monkeypatch.setattr(store_module, "_initialise", real)
        SweepStore.create_or_open(target, given)

    monkeypatch.setattr(store_module, "_initialise", race)
    store = SweepStore.create_or_open(target, study)
    assert store.study.study_id == study.study_id
    assert [p.name for p in tmp_path.iterdir()] == ["s.zarr"]  # our temporary store removed


def test_signals_are_held_across_a_native_call_and_sent_after():
    # Python's own Ctrl-C handler, whatever the test run inherited: a run started in the
    # background by a shell without job control has SIGINT ignored, which held_signals
    # rightly leaves alone.
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    order = []
    try:
        with pytest.raises(KeyboardInterrupt):
            with held_signals():
                os.kill(os.getpid(), signal.SIGINT)
                order.append("the block went on")
            order.append("not reached: the signal acts on leaving")
        assert order == ["the block went on"]
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, inherited)
