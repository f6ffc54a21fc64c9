"""Temporaries of atomic writes: named so users recognise them, removed on the next save
once their writer is gone (and only then), and output names no file can have refused
before anything is written."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from twolink_pin._atomic import atomic_write, check_output_name, stale_temporaries, write_text
from twolink_pin.errors import OutputPathError


def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_the_temporary_is_named_for_its_target_and_writer(tmp_path):
    seen = []

    def write(fh):
        seen.extend(p.name for p in tmp_path.iterdir())
        fh.write("x")

    atomic_write(tmp_path / "report.md", write, binary=False)
    assert len(seen) == 1
    assert seen[0].startswith(f".report.md.twolink-partial.{os.getpid()}.") and seen[0].endswith(".tmp")


def test_a_dead_writers_temporary_is_removed_by_the_next_save(tmp_path):
    stale = tmp_path / f".out.json.twolink-partial.{_dead_pid()}.deadbeef.tmp"
    stale.write_text("half")
    write_text(tmp_path / "out.json", "{}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]


def test_live_writers_other_targets_and_symlinks_are_left_alone(tmp_path):
    dead = _dead_pid()
    live = tmp_path / ".out.json.twolink-partial.1.00000001.tmp"  # pid 1 is alive
    other = tmp_path / f".other.json.twolink-partial.{dead}.00000002.tmp"
    link = tmp_path / f".out.json.twolink-partial.{dead}.00000003.tmp"
    unmarked = tmp_path / ".out.json.0123456789ab.tmp"  # the old naming: no writer to ask
    for path in (live, other, unmarked):
        path.write_text("x")
    (tmp_path / "target-of-link").write_text("kept")
    link.symlink_to(tmp_path / "target-of-link")
    assert stale_temporaries(tmp_path / "out.json") == []
    write_text(tmp_path / "out.json", "{}")
    assert all(p.exists() or p.is_symlink() for p in (live, other, link, unmarked))
    assert (tmp_path / "target-of-link").read_text() == "kept"


@pytest.mark.parametrize("name", ["x.html\0", "a\0b.npz", "", ".", "..", "r" * 256 + ".csv",
                                  "/".join(["d" * 200] * 21) + "/x.csv"])
def test_names_no_file_can_have_are_refused_naming_the_path(tmp_path, name):
    target = tmp_path / name if name not in ("", ".", "..") else name
    with pytest.raises(OutputPathError) as caught:
        write_text(target, "x")
    assert caught.value.path is not None
    assert os.listdir(tmp_path) == []


def test_a_long_but_legal_name_is_written(tmp_path):
    name = "r" * 251 + ".csv"  # 255 bytes: the temporary's name is cut, the target's is not
    write_text(tmp_path / name, "x")
    assert os.listdir(tmp_path) == [name]
    assert check_output_name(tmp_path / name).name == name


def test_an_existing_folder_is_refused_and_kept(tmp_path):
    (tmp_path / "out.png").mkdir()
    with pytest.raises(OutputPathError, match="is a folder"):
        write_text(tmp_path / "out.png", "x")
    assert (tmp_path / "out.png").is_dir()
