"""A study's results on disk, in Zarr (format 3).

Layout of ``STORE.zarr``::

    attrs["twolink_sweep"]   {"format", "study_id", "study": <Study.description()>, "created", "version"}
    <quantity array>         one per stored array of the kept quantities, e.g. flip_time
                             shape space.shape (+ (nv,)), chunks study.chunk (+ (nv,)),
                             fill NaN, dimension names (q1, q2, link), attrs unit/description
    <variable>               the values of each swept variable: a grid axis (n,), or per
                             point (P,) for a list or random samples
    _done                    uint8, shape = chunk counts, one file per element: 1 when
                             every array's chunk has been written (the completion record)
    _digest                  uint8, shape = chunk counts + (arrays, 32), one file per chunk:
                             the SHA-256 of each stored array's chunk (its name, the
                             chunk's index and shape, its float64 bytes, NaN made one NaN)

A chunk's data and its digests are written before its completion record, so a crash
leaves at worst chunks whose record is missing; those are recomputed on the next run.

Every read checks what it reads against the digests: :meth:`SweepStore.read` (``sweep
plot``) refuses a chunk whose file was deleted, swapped with another's, truncated or
changed by one byte with a :class:`~twolink_pin.errors.StoreError` naming the chunk;
:meth:`SweepStore.damaged` (``sweep show``) lists every such chunk; and
:func:`~twolink_pin.sweep.run_study` recomputes them on resume and reports them.  (A
chunk whose every value is NaN cannot be told from a deleted one, and need not be: Zarr
reads a missing chunk as NaN, the same values.)  A store made before digests existed
has no ``_digest`` array and is read unchecked.  The empty store
is built in a temporary folder beside the target (``.NAME.twolink-partial.PID.*.tmp``)
and moved into place with one ``os.replace``, so a half-made store never exists under
the given name; such folders left by a process that is gone are removed by the next
creation.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from .._atomic import os_cause, remove_stale_temporaries, temporary_prefix, umask
from ..errors import DependencyError, StoreError, TwoLinkError
from .grid import Grid, Region, region_shape
from .quantities import stored_arrays
from .study import FORMAT, Study

ATTR = "twolink_sweep"
DONE = "_done"
DIGEST = "_digest"
DIGEST_BYTES = 32  #: SHA-256
_RERUN = "; run the study again to recompute it"


def chunk_digest(name: str, index: Sequence[int], data: np.ndarray) -> bytes:
    """SHA-256 of array ``name``'s chunk ``index`` holding ``data``: its name, index and
    shape and its float64 little-endian bytes, every NaN made the one quiet NaN (Zarr
    reads an unwritten chunk as its fill value NaN)."""
    values = np.asarray(data, dtype="<f8")
    values = np.where(np.isnan(values), np.nan, values)
    head = f"{name}|{tuple(int(i) for i in index)}|{values.shape}|".encode()
    return hashlib.sha256(head + np.ascontiguousarray(values).tobytes()).digest()


def _zarr() -> ModuleType:
    try:
        import zarr
    except ImportError as err:  # pragma: no cover - depends on the installation
        raise DependencyError("sweeps need zarr >= 3: pip install 'twolink-pin[sweep]'", package="zarr",
                              extra="sweep") from err
    return zarr


def _differences(a: dict[str, Any], b: dict[str, Any]) -> list[str]:
    out = []
    for key in sorted(set(a) | set(b)):
        if a.get(key) != b.get(key):
            left, right = a.get(key), b.get(key)
            if isinstance(left, (int, float, str)) and isinstance(right, (int, float, str)):
                out.append(f"{key} ({left!r} there, {right!r} here)")
            else:
                out.append(key)
    return out


class SweepStore:
    """An open sweep store. Build with :meth:`create_or_open` (to run a study) or
    :meth:`open` (to read one)."""

    def __init__(self, path: Path, group: Any, study: Study) -> None:
        self.path = path
        self._group = group
        self.study = study
        self._has_digests: bool | None = None

    # ------------------------------------------------------------------ opening
    @classmethod
    def open(cls, path: str | os.PathLike, *, mode: str = "r") -> SweepStore:
        """Open an existing store and rebuild its :class:`Study` from the attributes.

        Raises:
            StoreError: no such store, or a folder that is not a twolink sweep store.
        """
        zarr = _zarr()
        path = Path(path)
        label = str(path)
        if not path.exists():
            raise StoreError(f"{label}: no such sweep store", path=label)
        try:
            group = zarr.open_group(str(path), mode=mode)
            meta = group.attrs.asdict().get(ATTR)
        except Exception as err:  # zarr raises several kinds for a non-store folder
            raise StoreError(f"{label}: not a Zarr store ({type(err).__name__}: {err})", path=label) from err
        if not isinstance(meta, dict) or meta.get("format") != FORMAT or "study" not in meta:
            raise StoreError(f"{label}: a Zarr store, but not a twolink sweep ({FORMAT}) store", path=label)
        try:
            study = Study.from_description(meta["study"])
        except TwoLinkError as err:
            raise StoreError(f"{label}: the stored study description is invalid: {err}", path=label) from err
        if study.study_id != meta.get("study_id"):
            raise StoreError(f"{label}: the stored study description does not match its study_id", path=label)
        return cls(path, group, study)

    @classmethod
    def create_or_open(cls, path: str | os.PathLike, study: Study) -> SweepStore:
        """The store of ``study`` at ``path``: created empty if absent, reopened if it
        holds the same study (to resume it).

        Raises:
            StoreError: ``path`` holds another study, or something that is not a sweep store.
        """
        path = Path(path)
        label = str(path)
        if path.exists():
            store = cls.open(path, mode="r+")
            if store.study.study_id != study.study_id:
                diff = _differences(store.study.description(), study.description())
                raise StoreError(
                    f"{label}: holds another study (it differs in {', '.join(diff) or 'its description'}); "
                    "choose another --store or delete this one",
                    path=label,
                )
            return store
        if path.suffix != ".zarr":
            raise StoreError(f"{label}: a sweep store's name must end in .zarr", path=label)
        parent = path.resolve().parent
        if not parent.is_dir():
            raise StoreError(f"{label}: folder {parent} does not exist", path=label)
        remove_stale_temporaries(path, folders=True)  # left by a creation that was killed
        try:
            tmp = Path(tempfile.mkdtemp(prefix=f"{temporary_prefix(path.name)}{os.getpid()}.", suffix=".tmp",
                                        dir=parent))
        except OSError as err:
            raise _cannot_write(path, err) from err
        try:
            os.chmod(tmp, 0o777 & ~umask())  # mkdtemp makes it private; a store is an ordinary folder
            _initialise(tmp, study)
            os.replace(tmp, path)
        except OSError as err:
            shutil.rmtree(tmp, ignore_errors=True)
            if path.is_dir():  # another process created it meanwhile: join it (or refuse another study)
                return cls.create_or_open(path, study)
            raise _cannot_write(path, err) from err
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return cls.open(path, mode="r+")

    # ------------------------------------------------------------------ zarr access
    def _array(self, name: str) -> Any:
        """The Zarr array ``name``; unreadable metadata is a :class:`StoreError`."""
        try:
            return self._group[name]
        except Exception as err:  # zarr raises KeyError, JSONDecodeError, ValueError ... for a damaged array
            raise StoreError(f"{self.path}: the array {name} is missing or its metadata ({name}/zarr.json) is "
                             f"unreadable ({type(err).__name__}: {err})", path=str(self.path)) from err

    def _region(self, name: str, region: Region, index: Sequence[int]) -> np.ndarray:
        """The values of ``region`` of array ``name``; an unreadable chunk file is a
        :class:`StoreError` naming chunk ``index``."""
        try:
            return np.asarray(self._array(name)[region])
        except StoreError:
            raise
        except Exception as err:  # a codec's RuntimeError, a truncated file's ValueError ...
            raise StoreError(f"{self.path}: chunk {tuple(index)} of {name} is unreadable ({type(err).__name__}: "
                             f"{err}); run the study again to recompute it", path=str(self.path)) from err

    @property
    def has_digests(self) -> bool:
        """Whether the store keeps a digest per chunk (stores made before them do not)."""
        if self._has_digests is None:
            try:
                self._has_digests = DIGEST in self._group
            except Exception:  # noqa: BLE001 -- a damaged group listing: digests expected, checked on use
                self._has_digests = True
        return self._has_digests

    def _stored_digests(self, index: Sequence[int]) -> np.ndarray:
        """The digests recorded for chunk ``index``: ``(arrays, 32)`` uint8."""
        where = tuple(slice(i, i + 1) for i in index)
        try:
            return np.asarray(self._array(DIGEST)[where], dtype=np.uint8).reshape(-1, DIGEST_BYTES)
        except StoreError:
            raise
        except Exception as err:
            raise StoreError(f"{self.path}: the checksum record of chunk {tuple(index)} is unreadable "
                             f"({type(err).__name__}: {err}); run the study again to recompute it",
                             path=str(self.path)) from err

    def _verified(self, name: str, index: Sequence[int], recorded: np.ndarray | None = None) -> np.ndarray:
        """Array ``name``'s chunk ``index``, checked against its recorded digest.

        Raises:
            StoreError: the chunk is unreadable or fails its checksum, naming it."""
        data = self._region(name, self.study.region(index), index)
        if not self.has_digests:
            return data
        position = self.array_names().index(name)
        if recorded is None:
            recorded = self._stored_digests(index)
        if bytes(recorded[position]) != chunk_digest(name, index, data):
            raise StoreError(f"{self.path}: chunk {tuple(index)} of {name} fails its checksum (its file was "
                             "deleted, swapped with another chunk's or changed); run the study again to recompute "
                             "it", path=str(self.path))
        return data

    def verify_chunk(self, index: Sequence[int]) -> str | None:
        """``None`` if every array's chunk ``index`` matches its digest, else why not."""
        try:
            recorded = self._stored_digests(index) if self.has_digests else None
            for name in self.array_names():
                self._verified(name, index, recorded)
        except StoreError as err:
            return str(err).removeprefix(f"{self.path}: ").removesuffix(_RERUN)
        return None

    def damaged(self) -> dict[tuple[int, ...], str]:
        """Every chunk recorded as done that is unreadable or fails its checksum, with why."""
        done = self.done()
        out = {}
        for index in self.study.chunk_indices():
            if done[index]:
                reason = self.verify_chunk(index)
                if reason is not None:
                    out[index] = reason
        return out

    def forget(self, indices: Sequence[Sequence[int]]) -> None:
        """Mark chunks ``indices`` as not done (to recompute them)."""
        for index in indices:
            self._array(DONE)[tuple(slice(i, i + 1) for i in index)] = 0

    # ------------------------------------------------------------------ progress
    def done(self) -> np.ndarray:
        """Completion record: bool array, shape = chunk counts.  An unreadable record of a
        chunk counts as not done (the chunk is recomputed)."""
        record = self._array(DONE)
        try:
            return np.asarray(record[...], dtype=bool)
        except Exception:  # noqa: BLE001 -- one damaged record file: read them one by one
            out = np.zeros(self.study.chunk_counts, dtype=bool)
            for index in self.study.chunk_indices():
                try:
                    out[index] = bool(np.asarray(record[tuple(slice(i, i + 1) for i in index)]).reshape(-1)[0])
                except Exception:  # noqa: BLE001, S112 -- unreadable: not done, recomputed
                    continue
            return out

    def pending(self) -> list[tuple[int, ...]]:
        """Indices of the chunks not yet written, in C order."""
        done = self.done()
        return [ix for ix in self.study.chunk_indices() if not done[ix]]

    def progress(self) -> tuple[int, int]:
        """(chunks done, chunks in all)."""
        done = self.done()
        return int(done.sum()), int(done.size)

    @property
    def complete(self) -> bool:
        """Whether every chunk has been written."""
        done, total = self.progress()
        return done == total

    # ------------------------------------------------------------------ data
    def write_chunk(self, index: Sequence[int], arrays: dict[str, np.ndarray]) -> None:
        """Write one chunk of every stored array, then its completion record.

        Raises:
            StoreError: a chunk of the wrong shape, or the store cannot be written (a full
                disk, a read-only file system: the chunk stays pending for the next run).
        """
        try:
            self._write_chunk(index, arrays)
        except OSError as err:
            raise _cannot_write(self.path, err, f"chunk {tuple(index)}") from err

    def _write_chunk(self, index: Sequence[int], arrays: dict[str, np.ndarray]) -> None:
        region = self.study.region(index)
        shape = region_shape(region)
        written: dict[str, np.ndarray] = {}
        for spec in stored_arrays(self.study.keep):
            data = np.asarray(arrays[spec.name], dtype=float)
            expected = shape if spec.trailing is None else shape + (self.study.nv,)
            if data.shape != expected:
                raise StoreError(
                    f"{self.path}: chunk {tuple(index)} of {spec.name} has shape {data.shape}, expected {expected}",
                    path=str(self.path),
                )
            written[spec.name] = data
        digests = np.zeros((len(written), DIGEST_BYTES), dtype=np.uint8)
        for position, (name, data) in enumerate(written.items()):
            self._array(name)[region] = data
            digests[position] = np.frombuffer(chunk_digest(name, index, data), dtype=np.uint8)
        where = tuple(slice(i, i + 1) for i in index)
        if self.has_digests:
            self._array(DIGEST)[where] = digests.reshape((1,) * len(index) + digests.shape)
        self._array(DONE)[where] = 1

    def read(self, name: str) -> np.ndarray:
        """A whole stored array (NaN where a chunk is not written yet), every written chunk
        checked against its digest.

        Raises:
            StoreError: no such array, or a chunk that is unreadable or fails its checksum
                (naming the chunk).
        """
        if name not in self.array_names():
            raise StoreError(
                f"{self.path}: no array {name!r}; it has {', '.join(self.array_names())}", path=str(self.path)
            )
        spec = next(a for a in stored_arrays(self.study.keep) if a.name == name)
        trailing = () if spec.trailing is None else (self.study.nv,)
        out = np.full(self.study.shape + trailing, np.nan)
        done = self.done()
        for index in self.study.chunk_indices():
            if done[index]:
                out[self.study.region(index)] = self._verified(name, index)
        return out

    def array_names(self) -> list[str]:
        """Names of the stored result arrays."""
        return [a.name for a in stored_arrays(self.study.keep)]

    def variable(self, name: str) -> np.ndarray:
        """The values of a swept variable (grid axis or per-point values).

        Taken from the study's description (which the study id vouches for), not from the
        store's copy of them (kept for other tools), so a damaged copy cannot misplace
        a map."""
        space = self.study.space
        if name not in space.names:
            raise StoreError(
                f"{self.path}: {name!r} is not a swept variable; swept: {', '.join(space.names)}",
                path=str(self.path),
            )
        if isinstance(space, Grid):
            return next(a.array for a in space.axes if a.name == name)
        return space.values(tuple(slice(0, n) for n in space.shape))[name]

    def metadata(self) -> dict[str, Any]:
        """The store's ``twolink_sweep`` attributes (study description, versions) as a dict."""
        return dict(self._group.attrs.asdict()[ATTR])


def _cannot_write(path: Path, err: OSError, what: str = "the store") -> StoreError:
    """A :class:`StoreError` naming the store, what was being written and the cause."""
    return StoreError(f"{path}: cannot write {what} ({os_cause(err)})", path=str(path))


def _initialise(path: Path, study: Study) -> None:
    zarr = _zarr()
    from .. import __version__

    group = zarr.open_group(str(path), mode="w-")
    space = study.space
    nv = study.nv
    for spec in stored_arrays(study.keep):
        trailing = () if spec.trailing is None else (nv,)
        group.create_array(
            spec.name, shape=space.shape + trailing, chunks=study.chunk + trailing, dtype="f8",
            fill_value=np.nan, dimension_names=space.dims + (() if spec.trailing is None else (spec.trailing,)),
            attributes={"unit": spec.unit, "description": spec.description},
        )
    if space.kind == "grid":
        for axis in space.axes:  # type: ignore[attr-defined]
            group.create_array(axis.name, data=axis.array, dimension_names=(axis.name,),
                               attributes={"kind": "grid axis"})
    else:
        everything = tuple(slice(0, n) for n in space.shape)
        for name, column in space.values(everything).items():
            group.create_array(name, data=column, chunks=study.chunk, dimension_names=("point",),
                               attributes={"kind": f"{space.kind} point values"})
    counts = study.chunk_counts
    group.create_array(DONE, shape=counts, chunks=(1,) * len(counts), dtype="u1", fill_value=0,
                       attributes={"description": "1 when the chunk of every result array is written"})
    n_arrays = len(stored_arrays(study.keep))
    group.create_array(DIGEST, shape=counts + (n_arrays, DIGEST_BYTES), chunks=(1,) * len(counts)
                       + (n_arrays, DIGEST_BYTES), dtype="u1", fill_value=0,
                       attributes={"description": "SHA-256 of each result array's chunk (see chunk_digest)",
                                   "arrays": [a.name for a in stored_arrays(study.keep)]})
    group.attrs[ATTR] = {
        "format": FORMAT,
        "study_id": study.study_id,
        "study": study.description(),
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "version": __version__,
    }
