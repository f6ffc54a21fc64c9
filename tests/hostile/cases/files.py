"""Hostile trajectory files and output names (issue 12 items 13, 14 and 15).

Every input is made here from a short run of the paper's arm: saved, then taken apart
with :mod:`zipfile` or as text and put together wrong.  Large inputs are sparse files
(a size, no data on disk) or streams written in blocks, never committed files.
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from tests.hostile.corpus import Accepted, CliCall, Refused, case
from twolink_pin.errors import OutputPathError, TrajectoryFileError


def _run() -> Any:
    from twolink_pin import TwoLinkParameters, load_arm, simulate

    arm = load_arm(TwoLinkParameters.paper("slender-rod"))
    return simulate(arm, [0.3, 0.2], [0.0, 0.0], 0.2, samples=11)


def _saved(tmp: Path, name: str = "good.npz") -> Path:
    path = tmp / name
    _run().save(path)
    return path


def _arrays(tmp: Path) -> dict[str, np.ndarray]:
    """The arrays of a good file, by name (metadata as its JSON text)."""
    path = _saved(tmp, ".source.npz")
    with np.load(path, allow_pickle=False) as data:
        out = {k: np.array(data[k]) for k in data.files}
    path.unlink()
    return out


def _header(arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    return json.loads(str(arrays["metadata"][0]))


def _with_header(arrays: dict[str, np.ndarray], header: dict[str, Any] | str) -> dict[str, np.ndarray]:
    text = header if isinstance(header, str) else json.dumps(header)
    return {**arrays, "metadata": np.array([text])}


def _npz(tmp: Path, name: str, arrays: dict[str, np.ndarray], *, compressed: bool = False) -> Path:
    path = tmp / name
    (np.savez_compressed if compressed else np.savez)(path, **arrays)
    return path


def _npy_bytes(header: dict[str, Any], data: bytes = b"") -> bytes:
    """A ``.npy`` member with the given header dict (format 1.0) and data."""
    text = repr(header).encode("latin1")
    pad = 64 - (10 + len(text) + 1) % 64
    text = text + b" " * pad + b"\n"
    return b"\x93NUMPY\x01\x00" + len(text).to_bytes(2, "little") + text + data


def _replace_member(tmp: Path, name: str, member: str, payload: bytes,
                    compression: int = zipfile.ZIP_STORED) -> Path:
    arrays = _arrays(tmp)
    path = tmp / name
    with zipfile.ZipFile(path, "w") as zf:
        for key, value in arrays.items():
            if f"{key}.npy" == member:
                zf.writestr(member, payload, compress_type=compression)
            else:
                buffer = io.BytesIO()
                np.save(buffer, value, allow_pickle=False)
                zf.writestr(f"{key}.npy", buffer.getvalue())
    return path


def _load(path: Path, **kwargs: Any):  # noqa: ANN202
    from twolink_pin import Trajectory

    return lambda: Trajectory.load(path, **kwargs)


def _rebuild(path: Path):  # noqa: ANN202
    from twolink_pin import Trajectory

    return lambda: Trajectory.load(path).arm()


def _data_offset(blob: bytes | bytearray, info: zipfile.ZipInfo) -> int:
    """Where a member's (compressed) data starts: after its local header, whose name and
    extra-field lengths are read from the local header itself."""
    at = info.header_offset
    return at + 30 + int.from_bytes(blob[at + 26:at + 28], "little") + int.from_bytes(blob[at + 28:at + 30], "little")


# ---------------------------------------------------------------------- item 13: .npz
@case("files/npz-corrupt-deflate-member", 13, Refused(TrajectoryFileError, ("deflate.npz", "q.npy")))
def _corrupt_deflate(tmp: Path):  # noqa: ANN202
    path = _npz(tmp, "deflate.npz", _arrays(tmp), compressed=True)
    blob = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as zf:
        info = zf.getinfo("q.npy")
    start = _data_offset(blob, info)
    for i in range(start + 5, start + min(info.compress_size, 40)):
        blob[i] ^= 0x5A
    path.write_bytes(bytes(blob))
    return _load(path)


@case("files/npz-flipped-byte-stored-member", 13, Refused(TrajectoryFileError, ("flipped.npz", "v.npy")))
def _flipped_stored(tmp: Path):  # noqa: ANN202
    path = _saved(tmp, "flipped.npz")
    blob = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as zf:
        info = zf.getinfo("v.npy")
    blob[_data_offset(blob, info) + 140] ^= 0x01
    path.write_bytes(bytes(blob))
    return _load(path)


@case("files/npz-header-declares-1e12-elements", 13, Refused(TrajectoryFileError, ("huge.npz", "'t'", "1000000000000")))
def _declares_1e12(tmp: Path):  # noqa: ANN202
    member = _npy_bytes({"descr": "<f8", "fortran_order": False, "shape": (10**12,)}, b"\0" * 64)
    return _load(_replace_member(tmp, "huge.npz", "t.npy", member))


@case("files/npz-header-declares-1e6-by-1e6", 13, Refused(TrajectoryFileError, ("square.npz", "'q'")))
def _declares_square(tmp: Path):  # noqa: ANN202
    member = _npy_bytes({"descr": "<f8", "fortran_order": False, "shape": (10**6, 10**6)}, b"\0" * 64)
    return _load(_replace_member(tmp, "square.npz", "q.npy", member))


@case("files/npz-header-negative-shape", 13, Refused(TrajectoryFileError, ("negative.npz", "q.npy")))
def _negative_shape(tmp: Path):  # noqa: ANN202
    member = _npy_bytes({"descr": "<f8", "fortran_order": False, "shape": (-1, 2)}, b"\0" * 64)
    return _load(_replace_member(tmp, "negative.npz", "q.npy", member))


@case("files/npz-header-not-a-literal", 13, Refused(TrajectoryFileError, ("code.npz", "t.npy")))
def _header_code(tmp: Path):  # noqa: ANN202
    text = b"__import__('os').system('touch pwned')"
    text = text + b" " * (63 - (10 + len(text)) % 64) + b"\n"
    member = b"\x93NUMPY\x01\x00" + len(text).to_bytes(2, "little") + text
    return _load(_replace_member(tmp, "code.npz", "t.npy", member))


def _deflated_bomb(tmp: Path, name: str, size: int) -> Path:
    """A deflated ``q.npy`` of ``size`` zero bytes (a true bomb: it does decompress)."""
    arrays = _arrays(tmp)
    path = tmp / name
    header = _npy_bytes({"descr": "<f8", "fortran_order": False, "shape": ((size - 128) // 8,)})
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as zf:
        for key, value in arrays.items():
            if key != "q":
                buffer = io.BytesIO()
                np.save(buffer, value, allow_pickle=False)
                zf.writestr(f"{key}.npy", buffer.getvalue())
        with zf.open("q.npy", "w", force_zip64=True) as out:
            out.write(header)
            block = bytes(1 << 22)
            left = (size - 128) // 8 * 8 - (len(header) - 128)
            while left > 0:
                out.write(block[: min(left, len(block))])
                left -= len(block)
    return path


@case("files/npz-zip-bomb-64MB-ratio", 13, Refused(TrajectoryFileError, ("bomb.npz", "q.npy", "zip bomb")))
def _bomb_ratio(tmp: Path):  # noqa: ANN202
    return _load(_deflated_bomb(tmp, "bomb.npz", 64 << 20))


@case("files/npz-zip-bomb-1.1GB-size", 13, Refused(TrajectoryFileError, ("big-bomb.npz", "q.npy", "max_bytes")),
      time_ceiling=120.0)
def _bomb_size(tmp: Path):  # noqa: ANN202
    return _load(_deflated_bomb(tmp, "big-bomb.npz", (1 << 30) + (100 << 20)))


@case("files/npz-zip-bomb-cli-torques", 13)
def _bomb_cli(tmp: Path):  # noqa: ANN202
    _deflated_bomb(tmp, "bomb.npz", 64 << 20)
    return CliCall(("torques", "paper:slender-rod", "--motion", "file:bomb.npz"), ("bomb.npz", "zip bomb"))


@case("files/npz-sparse-2GB-file", 13, Refused(TrajectoryFileError, ("sparse.npz", "max_bytes")))
def _sparse(tmp: Path):  # noqa: ANN202
    path = _saved(tmp, "sparse.npz")
    with open(path, "r+b") as fh:
        fh.truncate(2 << 30)  # no data on disk: a size only
    return _load(path)


@case("files/npz-fifo", 13, Refused(TrajectoryFileError, ("pipe.npz", "FIFO")))
def _fifo(tmp: Path):  # noqa: ANN202
    os.mkfifo(tmp / "pipe.npz")
    return _load(tmp / "pipe.npz")


@case("files/npz-dev-zero", 13, Refused(TrajectoryFileError, ("zero.npz", "regular file")))
def _dev_zero(tmp: Path):  # noqa: ANN202
    os.symlink("/dev/zero", tmp / "zero.npz")
    return _load(tmp / "zero.npz")


@case("files/npz-many-members", 13, Refused(TrajectoryFileError, ("members.npz", "members")))
def _many_members(tmp: Path):  # noqa: ANN202
    arrays = _arrays(tmp)
    arrays.update({f"extra{i}": np.zeros(1) for i in range(200)})
    return _load(_npz(tmp, "members.npz", arrays))


@case("files/npz-pickled-object-member", 13, Refused(TrajectoryFileError, ("pickled.npz", "pickled")))
def _pickled(tmp: Path):  # noqa: ANN202
    arrays = _arrays(tmp)
    arrays["tau"] = np.array([{"evil": 1}], dtype=object)
    path = tmp / "pickled.npz"
    np.savez(path, **arrays, allow_pickle=True)
    return _load(path)


@case("files/npz-integer-array", 13, Refused(TrajectoryFileError, ("ints.npz", "'t'", "floats")))
def _ints(tmp: Path):  # noqa: ANN202
    arrays = _arrays(tmp)
    arrays["t"] = np.arange(arrays["t"].size)
    return _load(_npz(tmp, "ints.npz", arrays))


def _deep(depth: int) -> str:
    return "[" * depth + "]" * depth


@case("files/npz-metadata-nested-100000", 13, Refused(TrajectoryFileError, ("deep.npz", "nested")))
def _nested(tmp: Path):  # noqa: ANN202
    arrays = _arrays(tmp)
    text = json.dumps(_header(arrays)).replace('"extra": {}', f'"extra": {{"x": {_deep(100_000)}}}')
    return _load(_npz(tmp, "deep.npz", _with_header(arrays, text)))


@case("files/npz-metadata-nested-40-objects", 13, Refused(TrajectoryFileError, ("deep40.npz", "nested 4")))
def _nested_objects(tmp: Path):  # noqa: ANN202
    arrays = _arrays(tmp)
    deep = '{"a": ' * 40 + "1" + "}" * 40
    text = json.dumps(_header(arrays)).replace('"extra": {}', f'"extra": {deep}')
    return _load(_npz(tmp, "deep40.npz", _with_header(arrays, text)))


def _accept_brackets_in_strings(run: Any) -> None:
    assert run.metadata.extra == {"note": "[" * 5000 + "{" * 5000}, run.metadata.extra


@case("files/npz-metadata-brackets-inside-a-string", 13, Accepted(_accept_brackets_in_strings))
def _brackets_in_string(tmp: Path):  # noqa: ANN202
    arrays = _arrays(tmp)
    header = _header(arrays)
    header["metadata"]["extra"] = {"note": "[" * 5000 + "{" * 5000}
    return _load(_npz(tmp, "brackets.npz", _with_header(arrays, header)))


def _with_meta(tmp: Path, name: str, change: Any) -> Path:
    arrays = _arrays(tmp)
    header = _header(arrays)
    change(header)
    return _npz(tmp, name, _with_header(arrays, header))


@case("files/npz-metadata-unknown-parameter", 13, Refused(TrajectoryFileError, ("param.npz", "'bogus'")))
def _unknown_parameter(tmp: Path):  # noqa: ANN202
    return _rebuild(_with_meta(tmp, "param.npz", lambda h: h["metadata"]["parameters"].update(bogus=1.0)))


@case("files/npz-metadata-unknown-parameter-cli", 13)
def _unknown_parameter_cli(tmp: Path):  # noqa: ANN202
    _with_meta(tmp, "param.npz", lambda h: h["metadata"]["parameters"].update(bogus=1.0))
    return CliCall(("torques", "paper:slender-rod", "--motion", "file:param.npz"), ("param.npz", "'bogus'"))


@case("files/npz-metadata-parameter-missing", 13, Refused(TrajectoryFileError, ("noparam.npz", "'m2'")))
def _missing_parameter(tmp: Path):  # noqa: ANN202
    return _rebuild(_with_meta(tmp, "noparam.npz", lambda h: h["metadata"]["parameters"].pop("m2")))


@case("files/npz-metadata-parameter-string", 13, Refused(TrajectoryFileError, ("strparam.npz", "parameters.l1")))
def _string_parameter(tmp: Path):  # noqa: ANN202
    return _rebuild(_with_meta(tmp, "strparam.npz", lambda h: h["metadata"]["parameters"].update(l1="1.0")))


@case("files/npz-metadata-unknown-key", 13, Refused(TrajectoryFileError, ("key.npz", "'payload'")))
def _unknown_key(tmp: Path):  # noqa: ANN202
    return _load(_with_meta(tmp, "key.npz", lambda h: h["metadata"].update(payload=[1, 2])))


@case("files/npz-metadata-gravity-string", 13, Refused(TrajectoryFileError, ("gravity.npz", "'gravity'")))
def _gravity_string(tmp: Path):  # noqa: ANN202
    return _load(_with_meta(tmp, "gravity.npz", lambda h: h["metadata"].update(gravity="9.81")))


@case("files/npz-metadata-stiffness-bool", 13, Refused(TrajectoryFileError, ("bool.npz", "stiffness[0]")))
def _stiffness_bool(tmp: Path):  # noqa: ANN202
    return _load(_with_meta(tmp, "bool.npz", lambda h: h["metadata"].update(stiffness=[True, 0.0])))


@case("files/npz-header-nfev-string", 13, Refused(TrajectoryFileError, ("nfev.npz", "'nfev'")))
def _nfev_string(tmp: Path):  # noqa: ANN202
    return _load(_with_meta(tmp, "nfev.npz", lambda h: h.update(nfev="12")))


@case("files/npz-metadata-source-5000-chars", 13, Refused(TrajectoryFileError, ("source.npz", "'source'", "4096")))
def _long_source(tmp: Path):  # noqa: ANN202
    def change(h: dict[str, Any]) -> None:
        h["metadata"]["source"] = "a/" * 2500
        h["metadata"]["parameters"] = None

    return _rebuild(_with_meta(tmp, "source.npz", change))


def _read_right(run: Any) -> None:
    assert len(run) == 11 and run.q.shape == (11, 2), run.q.shape


@case("files/npz-compressed-by-numpy-is-read", 13, Accepted(_read_right))
def _compressed_ok(tmp: Path):  # noqa: ANN202
    return _load(_npz(tmp, "compressed.npz", _arrays(tmp), compressed=True))


@case("files/npz-max-bytes-keyword", 13, Refused(TrajectoryFileError, ("small.npz", "max_bytes")))
def _max_bytes(tmp: Path):  # noqa: ANN202
    return _load(_saved(tmp, "small.npz"), max_bytes=1000)


# ---------------------------------------------------------------------- item 14: .csv
def _csv_lines(tmp: Path) -> list[str]:
    path = _saved(tmp, ".source.csv")
    lines = path.read_text(encoding="utf-8").splitlines()
    path.unlink()
    return lines


def _write_csv(tmp: Path, name: str, lines: list[str]) -> Path:
    path = tmp / name
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@case("files/csv-field-200000-chars-in-a-row", 14, Refused(TrajectoryFileError, ("long.csv", "line 5")))
def _long_field(tmp: Path):  # noqa: ANN202
    lines = _csv_lines(tmp)
    fields = lines[4].split(",")
    fields[2] = "1" * 200_000
    lines[4] = ",".join(fields)
    return _load(_write_csv(tmp, "long.csv", lines))


@case("files/csv-quoted-field-200000-chars", 14, Refused(TrajectoryFileError, ("quoted.csv", "line 4")))
def _quoted_field(tmp: Path):  # noqa: ANN202
    lines = _csv_lines(tmp)
    lines[3] = '"' + "x" * 200_000 + '",' + lines[3]
    return _load(_write_csv(tmp, "quoted.csv", lines))


@case("files/csv-header-field-200000-chars", 14, Refused(TrajectoryFileError, ("head.csv", "line 3")))
def _long_header(tmp: Path):  # noqa: ANN202
    lines = _csv_lines(tmp)
    lines[2] = '"' + "t" * 200_000 + '",' + lines[2]
    return _load(_write_csv(tmp, "head.csv", lines))


@case("files/csv-header-line-2MB", 14, Refused(TrajectoryFileError, ("wide.csv", "line 3")))
def _wide_header(tmp: Path):  # noqa: ANN202
    lines = _csv_lines(tmp)
    lines[2] = lines[2] + ",c" * (1 << 20)
    return _load(_write_csv(tmp, "wide.csv", lines))


@case("files/csv-short-row-at-the-end", 14, Refused(TrajectoryFileError, ("short.csv", "line 14", "fields")))
def _short_row(tmp: Path):  # noqa: ANN202
    lines = _csv_lines(tmp)
    lines[13] = "0.1,0.2"
    return _load(_write_csv(tmp, "short.csv", lines))


@case("files/csv-invalid-utf8", 14, Refused(TrajectoryFileError, ("latin.csv", "UTF-8")))
def _latin(tmp: Path):  # noqa: ANN202
    path = _write_csv(tmp, "latin.csv", _csv_lines(tmp))
    path.write_bytes(path.read_bytes().replace(b"joint1", b"j\xf6int1", 1))
    return _load(path)


@case("files/csv-metadata-nested-100000", 14, Refused(TrajectoryFileError, ("deep.csv", "nested")))
def _csv_nested(tmp: Path):  # noqa: ANN202
    lines = _csv_lines(tmp)
    lines[1] = lines[1].replace('"extra": {}', f'"extra": {{"x": {_deep(100_000)}}}')
    return _load(_write_csv(tmp, "deep.csv", lines))


@case("files/csv-sparse-600MB", 14, Refused(TrajectoryFileError, ("sparse.csv", "max_bytes")))
def _csv_sparse(tmp: Path):  # noqa: ANN202
    path = _write_csv(tmp, "sparse.csv", _csv_lines(tmp))
    with open(path, "r+b") as fh:
        fh.truncate(600 << 20)
    return _load(path)


@case("files/csv-fifo", 14, Refused(TrajectoryFileError, ("pipe.csv", "FIFO")))
def _csv_fifo(tmp: Path):  # noqa: ANN202
    os.mkfifo(tmp / "pipe.csv")
    return _load(tmp / "pipe.csv")


_BIG_ROWS = 400_000


def _big_read_right(run: Any) -> None:
    assert len(run) == _BIG_ROWS and np.all(np.diff(run.t) > 0), len(run)


@case("files/csv-60MB-streamed", 14, Accepted(_big_read_right), time_ceiling=90.0)
def _csv_big(tmp: Path):  # noqa: ANN202
    lines = _csv_lines(tmp)
    row = lines[3].split(",")
    path = tmp / "big.csv"
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines[:3]) + "\n")
        rest = ",".join(row[1:]) + "\n"
        for start in range(0, _BIG_ROWS, 10_000):
            fh.write("".join(f"{0.001 * (start + i)!r},{rest}" for i in range(10_000)))
    return _load(path)


@case("files/csv-cli-torques-long-field", 14)
def _csv_cli(tmp: Path):  # noqa: ANN202
    lines = _csv_lines(tmp)
    lines[5] = lines[5] + "9" * 200_000
    _write_csv(tmp, "long.csv", lines)
    return CliCall(("torques", "paper:slender-rod", "--motion", "file:long.csv"), ("long.csv", "line 6"))


# ---------------------------------------------------------------------- item 15: saving
def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def _only(*names: str):  # noqa: ANN202
    def check(value: Any) -> None:
        folder = Path.cwd()
        left = sorted(p.name for p in folder.iterdir())
        assert left == sorted(names), left

    return check


@case("files/save-removes-a-dead-writers-temporary", 15, Accepted(_only("run.npz")), produces=("run.npz",))
def _stale_removed(tmp: Path):  # noqa: ANN202
    stale = tmp / f".run.npz.twolink-partial.{_dead_pid()}.0a1b2c3d.tmp"
    stale.write_bytes(b"PK\x03\x04 half a file")
    run = _run()
    return lambda: run.save(tmp / "run.npz")


@case("files/save-keeps-a-live-writers-temporary", 15,
      Accepted(_only("run.csv", ".run.csv.twolink-partial.1.00ff00ff.tmp")), produces=("run.csv",))
def _live_kept(tmp: Path):  # noqa: ANN202
    (tmp / ".run.csv.twolink-partial.1.00ff00ff.tmp").write_text("being written")  # pid 1 never exits
    run = _run()
    return lambda: run.save(tmp / "run.csv")


@case("files/save-killed-then-saved-again", 15, Accepted(_only("run.npz")), produces=("run.npz",),
      time_ceiling=90.0)
def _killed_mid_save(tmp: Path):  # noqa: ANN202
    script = (
        "import os, signal, numpy as np\n"
        "from twolink_pin import TwoLinkParameters, load_arm, simulate\n"
        "run = simulate(load_arm(TwoLinkParameters.paper('slender-rod')), [0.3, 0.2], [0, 0], 0.2, samples=11)\n"
        "real = np.savez\n"
        "def dying(fh, **arrays):\n"
        "    fh.write(b'PK' * 1000); fh.flush(); os.kill(os.getpid(), signal.SIGKILL)\n"
        "np.savez = dying\n"
        "run.save('run.npz')\n"
    )
    subprocess.run([sys.executable, "-c", script], cwd=tmp, check=False, timeout=60)
    left = [p.name for p in tmp.iterdir()]
    assert any("twolink-partial" in n for n in left), left  # the kill left its temporary, named as promised
    run = _run()
    return lambda: run.save(tmp / "run.npz")


@case("files/export-html-nul-in-name", 15, Refused(OutputPathError, ("x.html",)))
def _html_nul(tmp: Path):  # noqa: ANN202
    from viz.html import export_html

    run = _run()
    arm = run.arm()
    return lambda: export_html(arm, run, "x.html\0")


@case("files/save-npz-nul-in-name", 15, Refused(OutputPathError, ("run", "NUL")))
def _save_nul(tmp: Path):  # noqa: ANN202
    run = _run()
    return lambda: run.save(tmp / "run\0evil.npz")


@case("files/save-name-300-bytes", 15, Refused(OutputPathError, ("255",)))
def _save_long_name(tmp: Path):  # noqa: ANN202
    run = _run()
    return lambda: run.save(tmp / ("r" * 296 + ".csv"))


@case("files/save-path-5000-bytes", 15, Refused(OutputPathError, ("4095",)))
def _save_long_path(tmp: Path):  # noqa: ANN202
    run = _run()
    return lambda: run.save(tmp.joinpath(*["d" * 200] * 25, "run.npz"))


@case("files/save-name-250-bytes-is-written", 15, Accepted(), produces=("r" * 246 + ".npz",))
def _save_long_ok(tmp: Path):  # noqa: ANN202
    run = _run()
    return lambda: run.save(tmp / ("r" * 246 + ".npz"))


@case("files/save-onto-a-folder", 15, Refused(OutputPathError, ("taken.npz", "folder")))
def _save_folder(tmp: Path):  # noqa: ANN202
    (tmp / "taken.npz").mkdir()
    (tmp / "taken.npz" / "keep").write_text("x")
    run = _run()
    return lambda: run.save(tmp / "taken.npz")


@case("files/cli-simulate-out-name-300-bytes", 15)
def _cli_long(tmp: Path):  # noqa: ANN202
    return CliCall(("simulate", "paper:slender-rod", "--t-final", "0.1", "--out", "r" * 296 + ".npz"), ("255",))


@case("files/cli-torques-json-into-a-missing-folder", 15)
def _cli_json_missing(tmp: Path):  # noqa: ANN202
    return CliCall(("torques", "paper:slender-rod", "--motion", "quintic:0,0:1,0:1", "--json", "nowhere/t.json"),
                   ("nowhere",))


def _only_the_store(left: list[str]) -> None:
    assert left == ["s.zarr"], left


@case("files/sweep-store-creation-removes-a-dead-writers-folder", 15, Accepted(_only_the_store))
def _stale_store(tmp: Path):  # noqa: ANN202
    import shutil

    from tests.hostile.cases.sweeps import _study
    from twolink_pin.sweep import SweepStore

    stale = tmp / f".s.zarr.twolink-partial.{_dead_pid()}.k3j_9x2a.tmp"
    stale.mkdir()
    (stale / "zarr.json").write_text("{}")
    study = _study()

    def action() -> list[str]:
        SweepStore.create_or_open(tmp / "s.zarr", study)
        left = sorted(p.name for p in tmp.iterdir())
        shutil.rmtree(tmp / "s.zarr")  # the store itself is not what this case is about
        return left

    return action
