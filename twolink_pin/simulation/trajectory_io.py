"""The trajectory file formats: writing and reading a header and named arrays.

A format layer below :mod:`twolink_pin.simulation.trajectory`: it knows the files (suffixes,
columns, units, the JSON header, the checks an untrusted file must pass) and nothing of
the :class:`~twolink_pin.simulation.trajectory.Trajectory` class, which calls :func:`write` and
:func:`read` from its ``save`` and ``load``.

Two formats, chosen by the file's suffix:

``.npz``
    One array per quantity (``t``, ``q``, ``v``, ``a``, ``tau``, ``kinetic``,
    ``gravity``, ``spring``, ``total``, ``dissipated``, ``input_work``) and
    ``metadata``, a one-element string array holding JSON, each an uncompressed
    ``.npy`` member of a zip archive.
``.csv``
    Comment lines ``# twolink-pin trajectory <version>`` and ``# metadata: <JSON>``,
    then a header naming each column with its unit (``q[joint1] [rad]``), then one row
    per sample.  Numbers are written with Python's shortest round-trip ``repr``, so a
    save/load round trip keeps every float exactly.

Reading an untrusted file
-------------------------
A file is checked before anything large is allocated or decompressed:

* it must be a regular file (a FIFO or a device is refused by its kind) of at most
  ``max_bytes`` (default :data:`MAX_BYTES`, 1 GiB, for ``.npz`` and :data:`MAX_CSV_BYTES`,
  256 MiB, for ``.csv``; pass ``max_bytes=`` to :func:`read` or ``Trajectory.load`` to
  raise it);
* ``.npz``: the archive is read member by member with :mod:`zipfile`, never with
  ``np.load`` and never with pickle.  Before a member is decompressed its declared size
  counts against ``max_bytes`` and its compression ratio must be at most
  :data:`MAX_RATIO` (files written here are stored uncompressed, ratio 1); the ``.npy``
  header is parsed from its first bytes, and the shape and dtype it declares must be a
  float (or, for ``metadata``, a string) array whose size is exactly the member's
  declared size; the data is then read with a bounded reader and its CRC checked;
* the JSON header must be nested at most :data:`MAX_JSON_DEPTH` deep (checked before
  the text is parsed) and have exactly the keys of the format;
* ``.csv`` is read as a stream: the three header lines with a bounded ``readline``,
  the numbers with NumPy's C parser straight into one array.

Writes are atomic (see :mod:`twolink_pin._atomic`): an interrupted save leaves either
the old file or the new one, never half of one.
"""

from __future__ import annotations

import ast
import csv
import json
import os
import re
import stat
import warnings
import zipfile
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any, NamedTuple

import numpy as np

from .._atomic import atomic_write
from ..errors import TrajectoryFileError

FORMAT = "twolink-pin trajectory"
VERSION = 1
SUFFIXES = (".npz", ".csv")

MAX_BYTES = 1 << 30  #: [bytes] default limit of a .npz file and of its members' decompressed sizes
MAX_CSV_BYTES = 256 << 20  #: [bytes] default limit of a .csv file
MAX_RATIO = 100.0  #: largest compression ratio (decompressed / compressed) of a member over 1 MiB
MAX_JSON_DEPTH = 32  #: deepest nesting of arrays and objects in the JSON header
MAX_MEMBERS = 64  #: members an .npz archive may have
MAX_NPY_HEADER = 10_000  #: [bytes] of a member's .npy header (NumPy's own default)
_MAX_FIRST_LINE = 200  #: [characters] of a CSV's first line
_MAX_HEADER_LINE = 1 << 20  #: [characters] of a CSV's column header
_RATIO_FLOOR = 1 << 20  #: [bytes] members smaller than this are not checked for their ratio
_READ_BLOCK = 1 << 20  #: [bytes] read at a time from a member
_MAX_FIELD = 64  #: [characters] of one number of a CSV data row, on average over the row

#: Per-joint quantities: (attribute, unit).
JOINT_QUANTITIES: tuple[tuple[str, str], ...] = (
    ("q", "rad"), ("v", "rad/s"), ("a", "rad/s^2"), ("tau", "N m"),
)
#: Quantities of one value per sample: (name, unit).
SCALAR_QUANTITIES: tuple[tuple[str, str], ...] = (
    ("kinetic", "J"), ("gravity", "J"), ("spring", "J"), ("total", "J"), ("dissipated", "J"), ("input_work", "J"),
)
#: Every array a file holds, in column order.
ARRAY_NAMES: tuple[str, ...] = ("t", *(n for n, _ in JOINT_QUANTITIES), *(n for n, _ in SCALAR_QUANTITIES))

#: The keys of the JSON header and the type of each (the metadata object is checked by the
#: trajectory's :class:`~twolink_pin.simulation.trajectory.TrajectoryMetadata`).
HEADER_KEYS: dict[str, type] = {"format": str, "version": int, "success": bool, "message": str, "nfev": int,
                                "metadata": dict}


class RawTrajectory(NamedTuple):
    """A file's contents, checked against the format.

    Attributes:
        header: The JSON header (``format``, ``version``, ``success``, ``message``,
            ``nfev`` and the ``metadata`` object, not yet interpreted).
        joint_names: The metadata's joint names (the arrays' second axis).
        arrays: Every array of :data:`ARRAY_NAMES`, float64, finite, with ``t`` strictly
            increasing and the shapes the joint count implies.
    """

    header: dict[str, Any]
    joint_names: tuple[str, ...]
    arrays: dict[str, np.ndarray]


def bad_file(path: str | os.PathLike, what: str) -> TrajectoryFileError:
    """The error for a trajectory file that is not what it should be."""
    return TrajectoryFileError(f"{path}: {what}", path=str(path))


# ---------------------------------------------------------------------- JSON header
_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)
_JSON_BRACKET = re.compile(r"[\[\]{}]")


def json_depth(text: str) -> int:
    """The deepest nesting of arrays and objects in JSON ``text``, found without parsing
    it (brackets inside strings do not count); linear in the length."""
    depth = deepest = 0
    for match in _JSON_BRACKET.finditer(_JSON_STRING.sub("", text)):
        depth += 1 if match.group() in "[{" else -1
        deepest = max(deepest, depth)
    return deepest


def parse_json(path: str | os.PathLike, text: str, *, max_depth: int = MAX_JSON_DEPTH) -> Any:
    """``text`` parsed as JSON, refused first if nested deeper than ``max_depth``.

    Raises:
        TrajectoryFileError: too deep, or not valid JSON (naming ``path``).
    """
    depth = json_depth(text)
    if depth > max_depth:
        raise bad_file(path, f"metadata is nested {depth} levels deep; at most {max_depth} are read")
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise bad_file(path, f"metadata is not valid JSON ({err.msg} at character {err.pos})") from err
    except (RecursionError, ValueError) as err:  # ValueError: e.g. an integer of too many digits
        raise bad_file(path, f"metadata is not valid JSON ({type(err).__name__}: {err})") from err


def parse_header(path: str | os.PathLike, text: str) -> tuple[tuple[str, ...], dict[str, Any]]:
    """The joint names and the checked JSON header ``text`` of a trajectory file."""
    raw = parse_json(path, text)
    if not isinstance(raw, dict) or raw.get("format") != FORMAT:
        raise bad_file(path, f"not a {FORMAT} file (no '{FORMAT}' header)")
    if raw.get("version") != VERSION:
        raise bad_file(path, f"format version {raw.get('version')!r} is not supported (expected {VERSION})")
    unknown = sorted(set(raw) - set(HEADER_KEYS))
    if unknown:
        raise bad_file(path, f"header has unknown key(s) {', '.join(map(repr, unknown))}; "
                             f"expected {', '.join(HEADER_KEYS)}")
    meta = raw.get("metadata")
    if not isinstance(meta, dict):
        raise bad_file(path, "metadata is not a JSON object")
    names = meta.get("joint_names")
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise bad_file(path, "metadata joint_names must be a list of strings")
    for key in ("success", "message", "nfev"):
        kind = HEADER_KEYS[key]
        value = raw.get(key)
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            what = {bool: "true or false", str: "a string", int: "an integer"}[kind]
            raise bad_file(path, f"header key {key!r} must be {what}, got {value!r:.60}")
    return tuple(names), raw


def check_arrays(path: str | os.PathLike, header: dict[str, Any], names: tuple[str, ...],
                 arrays: dict[str, np.ndarray]) -> RawTrajectory:
    """``arrays`` checked against the format (shapes for the joint count, finite, ``t``
    strictly increasing), with the header, as a :class:`RawTrajectory`."""
    nv = len(names)
    t = arrays["t"]
    n = t.shape[0] if t.ndim == 1 else -1
    if n < 1:
        raise bad_file(path, f"'t' must be a non-empty 1-D array, got shape {t.shape}")
    for name, _ in JOINT_QUANTITIES:
        if arrays[name].shape != (n, nv):
            raise bad_file(path, f"'{name}' has shape {arrays[name].shape}, expected ({n}, {nv}) for {nv} joints")
    for name, _ in SCALAR_QUANTITIES:
        if arrays[name].shape != (n,):
            raise bad_file(path, f"'{name}' has shape {arrays[name].shape}, expected ({n},)")
    for name, arr in arrays.items():
        if not np.all(np.isfinite(arr)):
            raise bad_file(path, f"'{name}' holds non-finite values")
    if np.any(np.diff(t) <= 0.0):
        raise bad_file(path, "times 't' are not strictly increasing")
    return RawTrajectory(header, names, arrays)


def open_checked(path: Path, max_bytes: int, mode: str) -> IO[Any]:
    """``path`` opened for reading once it is known to be a regular file of at most
    ``max_bytes`` (a FIFO would block the open, a device has no end)."""
    try:
        info = os.stat(path)
    except FileNotFoundError as err:
        raise bad_file(path, "no such file") from err
    except (OSError, ValueError) as err:  # ValueError: a NUL in the name
        raise bad_file(path, f"cannot be read ({getattr(err, 'strerror', None) or err})") from err
    if not stat.S_ISREG(info.st_mode):
        kind = "a folder" if stat.S_ISDIR(info.st_mode) else "not a regular file (a FIFO, socket or device)"
        raise bad_file(path, f"is {kind}; a trajectory is a regular file")
    if info.st_size > max_bytes:
        raise bad_file(path, f"is {info.st_size} bytes, over the limit of {max_bytes} bytes "
                             "(max_bytes= raises it)")
    try:
        if mode == "rb":
            return open(path, "rb")
        return open(path, encoding="utf-8", newline="")
    except OSError as err:
        raise bad_file(path, f"cannot be read ({err.strerror or err})") from err


def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise TrajectoryFileError(
            f"{path}: unknown trajectory format {suffix or '(no suffix)'!r}; expected .npz, .csv or .mcap (ROS 2 bag)",
            path=str(path),
        )
    return suffix


# ---------------------------------------------------------------------- npz
def _save_npz(path: Path, header: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    # Any: a **dict of arrays might also fill np.savez(allow_pickle: bool), which mypy refuses.
    out: dict[str, Any] = {name: np.asarray(arrays[name], dtype=float) for name in ARRAY_NAMES}
    out["metadata"] = np.array([json.dumps(header)])
    atomic_write(path, lambda fh: np.savez(fh, **out), binary=True)


def _read_exactly(fh: IO[bytes], n: int) -> bytes:
    """``n`` bytes from ``fh``, read in blocks (never more than asked); fewer at its end."""
    parts = []
    left = n
    while left > 0:
        block = fh.read(min(left, _READ_BLOCK))
        if not block:
            break
        parts.append(block)
        left -= len(block)
    return b"".join(parts)


def _npy_header(path: Path, member: str, fh: IO[bytes]) -> tuple[tuple[int, ...], bool, np.dtype, int]:
    """Parse the ``.npy`` header at the start of ``fh``: (shape, fortran order, dtype,
    header length [bytes]).  Only the dict literal of the header is evaluated
    (:func:`ast.literal_eval`), and only once its length is within :data:`MAX_NPY_HEADER`."""
    magic = _read_exactly(fh, 8)
    if len(magic) < 8 or magic[:6] != b"\x93NUMPY":
        raise bad_file(path, f"member {member} is not a .npy array (no NUMPY magic)")
    major = magic[6]
    size_bytes = {1: 2, 2: 4, 3: 4}.get(major)
    if size_bytes is None:
        raise bad_file(path, f"member {member}: .npy format version {major}.{magic[7]} is not supported")
    length = int.from_bytes(_read_exactly(fh, size_bytes), "little")
    if length > MAX_NPY_HEADER:
        raise bad_file(path, f"member {member}: .npy header of {length} bytes, over the limit of {MAX_NPY_HEADER}")
    text = _read_exactly(fh, length).decode("utf-8" if major == 3 else "latin1", errors="replace")
    try:
        info = ast.literal_eval(text)
        shape = tuple(info["shape"])
        fortran = info["fortran_order"]
        dtype = np.dtype(info["descr"])
    except (SyntaxError, ValueError, TypeError, KeyError, MemoryError, RecursionError) as err:
        raise bad_file(path, f"member {member}: unreadable .npy header {text[:80]!r}") from err
    if not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape) \
            or not isinstance(fortran, bool):
        raise bad_file(path, f"member {member}: malformed .npy header {text[:80]!r}")
    return shape, fortran, dtype, 8 + size_bytes + length


def _npz_member(path: Path, zf: zipfile.ZipFile, name: str, budget: list[int], max_ratio: float) -> np.ndarray:
    """Array ``name`` of the archive, checked before it is decompressed or allocated.

    ``budget`` holds the bytes of ``max_bytes`` not yet used by earlier members."""
    member = f"{name}.npy"
    try:
        info = zf.getinfo(member)
    except KeyError as err:
        raise bad_file(path, f"the archive lacks {name}") from err
    size, packed = info.file_size, info.compress_size
    if size > budget[0]:
        raise bad_file(path, f"member {member} declares {size} bytes decompressed, over what is left of the "
                             "limit (max_bytes= raises it)")
    if size > _RATIO_FLOOR and size > max_ratio * max(packed, 1):
        raise bad_file(path, f"member {member} would decompress {packed} bytes to {size} "
                             f"(ratio {size / max(packed, 1):.0f}, over {max_ratio:g}): refused as a zip bomb")
    budget[0] -= size
    try:
        return _read_member(path, zf, info, name, max_ratio)
    except TrajectoryFileError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, NotImplementedError, ValueError) as err:
        raise bad_file(path, f"member {member} is corrupt ({type(err).__name__}: {err})") from err


def _read_member(path: Path, zf: zipfile.ZipFile, info: zipfile.ZipInfo, name: str, max_ratio: float) -> np.ndarray:
    member, size = info.filename, info.file_size
    with zf.open(info) as fh:
        shape, fortran, dtype, offset = _npy_header(path, member, fh)
        if dtype.hasobject:
            raise bad_file(path, f"'{name}' holds a pickled object; refused (only plain arrays are loaded)")
        wanted = "U" if name == "metadata" else "f"
        if dtype.kind != wanted or dtype.fields is not None or dtype.subdtype is not None:
            what = "a string" if wanted == "U" else "floats"
            raise bad_file(path, f"'{name}' has dtype {dtype}, expected {what}")
        count = 1
        for n in shape:
            count *= n
        nbytes = count * dtype.itemsize
        if nbytes != size - offset:
            raise bad_file(path, f"'{name}' declares shape {shape} of {dtype} ({nbytes} bytes), but its member "
                                 f"holds {size - offset} bytes of data")
        data = _read_exactly(fh, nbytes)
        if len(data) != nbytes or fh.read(1):
            raise bad_file(path, f"member {member} is shorter or longer than it declares")
    arr = np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C")
    return arr if wanted == "U" else np.asarray(arr, dtype=np.float64)


def _load_npz(path: Path, max_bytes: int, max_ratio: float) -> RawTrajectory:
    with open_checked(path, max_bytes, "rb") as raw_fh:
        if raw_fh.read(4) != b"PK\x03\x04":
            raise bad_file(path, "is not a readable .npz archive (no zip header)")
        raw_fh.seek(0)
        needed = ("metadata", *ARRAY_NAMES)
        budget = [max_bytes]
        try:
            with zipfile.ZipFile(raw_fh) as zf:
                if len(zf.infolist()) > MAX_MEMBERS:
                    raise bad_file(path, f"is an archive of {len(zf.infolist())} members; a trajectory has "
                                         f"{len(needed)} (at most {MAX_MEMBERS} are read)")
                missing = [n for n in needed if f"{n}.npy" not in zf.NameToInfo]
                if missing:
                    raise bad_file(path, f"the archive lacks {', '.join(sorted(missing))}")
                loaded = {name: _npz_member(path, zf, name, budget, max_ratio) for name in needed}
        except TrajectoryFileError:
            raise
        except (zipfile.BadZipFile, zlib.error, EOFError, OSError, NotImplementedError, ValueError) as err:
            raise bad_file(path, f"is not a readable .npz archive ({type(err).__name__}: {err})") from err
    raw_meta = loaded.pop("metadata")
    if raw_meta.shape != (1,):
        raise bad_file(path, f"'metadata' must be a one-element string array, got {raw_meta.dtype} {raw_meta.shape}")
    names, header = parse_header(path, str(raw_meta[0]))
    return check_arrays(path, header, names, loaded)


# ---------------------------------------------------------------------- csv
def csv_columns(joint_names: tuple[str, ...]) -> list[str]:
    """Column headers, each with its unit: ``t [s]``, ``q[joint1] [rad]``, ..., ``total [J]``."""
    cols = ["t [s]"]
    for name, unit in JOINT_QUANTITIES:
        cols += [f"{name}[{j}] [{unit}]" for j in joint_names]
    cols += [f"{name} [{unit}]" for name, unit in SCALAR_QUANTITIES]
    return cols


def _save_csv(path: Path, header: dict[str, Any], arrays: dict[str, np.ndarray], joint_names: tuple[str, ...]) -> None:
    table = np.column_stack([np.asarray(arrays[name], dtype=float) for name in ARRAY_NAMES])

    def write(fh: Any) -> None:
        fh.write(f"# {FORMAT} {VERSION}\n")
        fh.write(f"# metadata: {json.dumps(header)}\n")
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(csv_columns(joint_names))
        for row in table.tolist():
            writer.writerow([repr(x) for x in row])

    atomic_write(path, write, binary=False)


def _line(fh: IO[str], limit: int, path: Path, number: int, what: str) -> str:
    """Line ``number`` of ``fh`` without its end, refused when longer than ``limit``."""
    text = fh.readline(limit + 1)
    if len(text) > limit and not text.endswith("\n"):
        raise bad_file(path, f"line {number} ({what}) is longer than {limit} characters")
    return text.rstrip("\r\n")


def _bounded_lines(path: Path, fh: IO[str], limit: int, first_line: int) -> Iterator[str]:
    """The lines of ``fh``, each read with a bounded ``readline``; a line longer than
    ``limit`` characters is refused naming its number."""
    number = first_line
    while True:
        text = fh.readline(limit + 1)
        if not text:
            return
        if len(text) > limit and not text.endswith("\n"):
            raise bad_file(path, f"line {number}: a data row longer than {limit} characters "
                                 f"(at most {_MAX_FIELD} a number)")
        yield text
        number += 1


def _first_bad_row(path: Path, fh: IO[str], width: int, first_line: int) -> TrajectoryFileError:
    """Why NumPy could not read the data rows: the first row of the wrong width or with a
    non-number, found by reading the rows again from the start of the data."""
    row = 0
    for number, text in enumerate(fh, start=first_line):
        if not text.strip():
            continue
        row += 1
        fields = text.rstrip("\r\n").split(",")
        where = f"line {number}: data row {row}"
        if len(fields) != width:
            return bad_file(path, f"{where} has {len(fields)} fields, expected {width}")
        for field in fields:
            try:
                float(field)
            except ValueError:
                return bad_file(path, f"{where} holds a non-number ({field[:40]!r})")
    return bad_file(path, "data rows are not numbers")


def _load_csv(path: Path, max_bytes: int) -> RawTrajectory:
    with open_checked(path, max_bytes, "r") as fh:
        try:
            first = _line(fh, _MAX_FIRST_LINE, path, 1, "the format line")
            if not first.startswith(f"# {FORMAT}"):
                raise bad_file(path, f"not a {FORMAT} CSV (first line must be '# {FORMAT} {VERSION}')")
            second = _line(fh, max_bytes, path, 2, "the metadata")
            if not second.startswith("# metadata: "):
                raise bad_file(path, "second line must be '# metadata: <JSON>'")
            names, header = parse_header(path, second[len("# metadata: "):])
            expected = csv_columns(names)
            try:
                got = next(csv.reader([_line(fh, _MAX_HEADER_LINE, path, 3, "the column header")]), [])
            except csv.Error as err:
                raise bad_file(path, f"line 3 (the column header) is not CSV ({err})") from err
            if got != expected:
                raise bad_file(path, f"column header {got[:4]}... does not match the {len(names)} joints "
                                     f"of its metadata (expected {expected[:4]}...)")
            start = fh.tell()
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", UserWarning)  # "input contained no data"
                    values = np.loadtxt(_bounded_lines(path, fh, _MAX_FIELD * len(expected), 4), delimiter=",",
                                        comments=None, dtype=np.float64, ndmin=2)
            except TrajectoryFileError:
                raise
            except ValueError as err:
                fh.seek(start)
                raise _first_bad_row(path, fh, len(expected), 4) from err
        except UnicodeDecodeError as err:
            raise bad_file(path, f"cannot be read as UTF-8 text ({err})") from err
    if values.size == 0:
        values = np.empty((0, len(expected)))
    if values.shape[1] != len(expected):
        raise bad_file(path, f"line 4: data row 1 has {values.shape[1]} fields, expected {len(expected)}")
    nv = len(names)
    arrays = {"t": values[:, 0]}
    col = 1
    for name, _ in JOINT_QUANTITIES:
        arrays[name] = values[:, col : col + nv]
        col += nv
    for name, _ in SCALAR_QUANTITIES:
        arrays[name] = values[:, col]
        col += 1
    return check_arrays(path, header, names, arrays)


# ---------------------------------------------------------------------- public
def file_header(*, success: bool, message: str, nfev: int, metadata: dict[str, Any]) -> dict[str, Any]:
    """The JSON header of a file: the format's name and version, the run's outcome and
    its metadata (a JSON-compatible dict)."""
    return {"format": FORMAT, "version": VERSION, "success": bool(success), "message": str(message),
            "nfev": int(nfev), "metadata": metadata}


def write(path: str | os.PathLike, header: dict[str, Any], arrays: dict[str, np.ndarray],
          joint_names: tuple[str, ...]) -> Path:
    """Write ``header`` and the arrays of :data:`ARRAY_NAMES` to ``path`` (``.npz`` or
    ``.csv``, by suffix) atomically; returns the path.

    Raises:
        TrajectoryFileError: unknown suffix, missing folder or a failed write.
        OutputPathError: a name no file can have (a NUL character).
    """
    path = Path(path)
    if _suffix(path) == ".npz":
        _save_npz(path, header, arrays)
    else:
        _save_csv(path, header, arrays, tuple(joint_names))
    return path


def read(path: str | os.PathLike, *, max_bytes: int | None = None, max_ratio: float = MAX_RATIO) -> RawTrajectory:
    """Read and check a file written by :func:`write`.

    Args:
        path: The ``.npz`` or ``.csv`` file.
        max_bytes: Largest file (and, for ``.npz``, total decompressed size of its
            members) read [bytes]; default :data:`MAX_BYTES` (.npz) or
            :data:`MAX_CSV_BYTES` (.csv).
        max_ratio: Largest compression ratio of an ``.npz`` member over 1 MiB.

    Raises:
        TrajectoryFileError: the file is missing, not a regular file, over the limits,
            corrupt, holds a pickled object, is of another format, or its arrays break
            the format (shapes, non-finite values, times not increasing).
    """
    path = Path(path)
    suffix = _suffix(path)
    limit = (MAX_BYTES if suffix == ".npz" else MAX_CSV_BYTES) if max_bytes is None else int(max_bytes)
    if suffix == ".npz":
        return _load_npz(path, limit, float(max_ratio))
    return _load_csv(path, limit)
