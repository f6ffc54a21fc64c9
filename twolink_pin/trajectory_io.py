"""Saving and loading :class:`~twolink_pin.trajectory.Trajectory` files, and rebuilding
the arm a trajectory was recorded on.

Two formats, chosen by the file's suffix:

``.npz``
    One array per quantity (``t``, ``q``, ``v``, ``a``, ``tau``, ``kinetic``,
    ``gravity``, ``spring``, ``total``, ``dissipated``, ``input_work``) and
    ``metadata``, a one-element string array holding JSON.  Loaded with
    ``np.load(..., allow_pickle=False)``: a file carrying a pickled object is refused.
``.csv``
    Comment lines ``# twolink-pin trajectory <version>`` and ``# metadata: <JSON>``,
    then a header naming each column with its unit (``q[joint1] [rad]``), then one row
    per sample.  Numbers are written with Python's shortest round-trip ``repr``, so a
    save/load round trip keeps every float exactly.

Writes are atomic: the file is written to a temporary file in the same folder and
renamed over the target with :func:`os.replace`, so an interrupted save leaves either
the old file or the new one, never half of one.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._atomic import atomic_write
from .energy import Energy
from .errors import TrajectoryFileError, TwoLinkError
from .trajectory import Trajectory, TrajectoryMetadata

if TYPE_CHECKING:
    from .arm import Arm

FORMAT = "twolink-pin trajectory"
VERSION = 1
SUFFIXES = (".npz", ".csv")

#: Per-joint quantities: (attribute, unit).
JOINT_QUANTITIES: tuple[tuple[str, str], ...] = (
    ("q", "rad"), ("v", "rad/s"), ("a", "rad/s^2"), ("tau", "N m"),
)
#: Scalar quantities: (name, unit, getter).
SCALAR_QUANTITIES: tuple[tuple[str, str, Callable[[Trajectory], np.ndarray]], ...] = (
    ("kinetic", "J", lambda tr: tr.energy.kinetic),
    ("gravity", "J", lambda tr: tr.energy.gravity),
    ("spring", "J", lambda tr: tr.energy.spring),
    ("total", "J", lambda tr: tr.energy.total),
    ("dissipated", "J", lambda tr: tr.dissipated),
    ("input_work", "J", lambda tr: tr.input_work),
)


# ---------------------------------------------------------------------- metadata
def _header(trajectory: Trajectory) -> dict[str, Any]:
    return {
        "format": FORMAT,
        "version": VERSION,
        "success": bool(trajectory.success),
        "message": str(trajectory.message),
        "nfev": int(trajectory.nfev),
        "metadata": trajectory.metadata.to_dict(),
    }


def _bad(path: Path, what: str) -> TrajectoryFileError:
    return TrajectoryFileError(f"{path}: {what}", path=str(path))


def _metadata_from_dict(path: Path, raw: Any) -> TrajectoryMetadata:
    if not isinstance(raw, dict):
        raise _bad(path, "metadata is not a JSON object")
    try:
        names = raw["joint_names"]
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise _bad(path, "metadata joint_names must be a list of strings")
        parameters = raw["parameters"]
        if parameters is not None:
            parameters = {str(k): float(v) for k, v in parameters.items()}
        meta = TrajectoryMetadata(
            joint_names=tuple(names),
            urdf=str(raw["urdf"]),
            source=str(raw["source"]),
            parameters=parameters,
            stiffness=tuple(float(x) for x in raw["stiffness"]),
            rest_angles=tuple(float(x) for x in raw["rest_angles"]),
            damping=tuple(float(x) for x in raw["damping"]),
            gravity=float(raw["gravity"]),
            method=str(raw["method"]),
            rtol=float(raw["rtol"]),
            atol=float(raw["atol"]),
            has_torque=bool(raw.get("has_torque", False)),
            extra=dict(raw.get("extra", {})),
        )
    except KeyError as err:
        raise _bad(path, f"metadata lacks the field {err.args[0]!r}") from err
    except (TypeError, ValueError, AttributeError) as err:
        raise _bad(path, f"metadata has a malformed value ({err})") from err
    nv = len(meta.joint_names)
    for field in ("stiffness", "rest_angles", "damping"):
        if len(getattr(meta, field)) != nv:
            raise _bad(path, f"metadata {field} has {len(getattr(meta, field))} entries for {nv} joints")
    return meta


def _parse_header(path: Path, text: str) -> tuple[TrajectoryMetadata, dict[str, Any]]:
    try:
        raw = json.loads(text)
    except json.JSONDecodeError as err:
        raise _bad(path, f"metadata is not valid JSON ({err.msg} at character {err.pos})") from err
    if not isinstance(raw, dict) or raw.get("format") != FORMAT:
        raise _bad(path, f"not a {FORMAT} file (no '{FORMAT}' header)")
    if raw.get("version") != VERSION:
        raise _bad(path, f"format version {raw.get('version')!r} is not supported (expected {VERSION})")
    return _metadata_from_dict(path, raw.get("metadata")), raw


def _build(path: Path, header: dict[str, Any], meta: TrajectoryMetadata, arrays: dict[str, np.ndarray]) -> Trajectory:
    nv = len(meta.joint_names)
    t = arrays["t"]
    n = t.shape[0] if t.ndim == 1 else -1
    if n < 1:
        raise _bad(path, f"'t' must be a non-empty 1-D array, got shape {t.shape}")
    for name, _ in JOINT_QUANTITIES:
        if arrays[name].shape != (n, nv):
            raise _bad(path, f"'{name}' has shape {arrays[name].shape}, expected ({n}, {nv}) for {nv} joints")
    for name, _, _ in SCALAR_QUANTITIES:
        if arrays[name].shape != (n,):
            raise _bad(path, f"'{name}' has shape {arrays[name].shape}, expected ({n},)")
    for name, arr in arrays.items():
        if not np.all(np.isfinite(arr)):
            raise _bad(path, f"'{name}' holds non-finite values")
    if np.any(np.diff(t) <= 0.0):
        raise _bad(path, "times 't' are not strictly increasing")
    try:
        success, message, nfev = bool(header["success"]), str(header["message"]), int(header["nfev"])
    except (KeyError, TypeError, ValueError) as err:
        raise _bad(path, f"header lacks success/message/nfev ({err})") from err
    return Trajectory(
        t=t, q=arrays["q"], v=arrays["v"], a=arrays["a"], tau=arrays["tau"],
        energy=Energy(arrays["kinetic"], arrays["gravity"], arrays["spring"], arrays["total"]),
        dissipated=arrays["dissipated"], input_work=arrays["input_work"],
        success=success, message=message, nfev=nfev, metadata=meta,
    )


# ---------------------------------------------------------------------- atomic write
def _atomic_write(path: Path, write: Callable[[Any], None], *, binary: bool) -> None:
    try:
        atomic_write(path, write, binary=binary)
    except FileNotFoundError as err:
        raise TrajectoryFileError(f"{path}: {err}", path=str(path)) from err
    except OSError as err:
        raise TrajectoryFileError(f"{path}: cannot be written ({err.strerror or err})", path=str(path)) from err


def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise TrajectoryFileError(
            f"{path}: unknown trajectory format {suffix or '(no suffix)'!r}; expected .npz or .csv", path=str(path)
        )
    return suffix


# ---------------------------------------------------------------------- npz
def _arrays(trajectory: Trajectory) -> dict[str, np.ndarray]:
    out = {"t": trajectory.t}
    for name, _ in JOINT_QUANTITIES:
        out[name] = getattr(trajectory, name)
    for name, _, get in SCALAR_QUANTITIES:
        out[name] = np.asarray(get(trajectory), dtype=float)
    return out


def _save_npz(trajectory: Trajectory, path: Path) -> None:
    arrays = _arrays(trajectory)
    arrays["metadata"] = np.array([json.dumps(_header(trajectory))])
    _atomic_write(path, lambda fh: np.savez(fh, **arrays), binary=True)


def _load_npz(path: Path) -> Trajectory:
    try:
        with open(path, "rb") as fh:
            magic = fh.read(4)
    except FileNotFoundError as err:
        raise _bad(path, "no such file") from err
    except OSError as err:
        raise _bad(path, f"cannot be read ({err.strerror or err})") from err
    if magic != b"PK\x03\x04":
        raise _bad(path, "is not a readable .npz archive (no zip header)")
    try:
        with np.load(path, allow_pickle=False) as data:
            names = set(data.files)
            needed = {"t", "metadata"} | {n for n, _ in JOINT_QUANTITIES} | {n for n, _, _ in SCALAR_QUANTITIES}
            missing = sorted(needed - names)
            if missing:
                raise _bad(path, f"the archive lacks {', '.join(missing)}")
            raw_meta = data["metadata"]
            arrays = {}
            for name in sorted(needed - {"metadata"}):
                arr = data[name]
                if arr.dtype.kind != "f":
                    raise _bad(path, f"'{name}' has dtype {arr.dtype}, expected floats")
                arrays[name] = np.asarray(arr, dtype=np.float64)
    except TrajectoryFileError:
        raise
    except ValueError as err:
        if "allow_pickle" in str(err) or "pickle" in str(err).lower():
            raise _bad(path, "holds a pickled object; refused (only plain arrays are loaded)") from err
        raise _bad(path, f"is not a readable .npz archive ({err})") from err
    except (zipfile.BadZipFile, EOFError, OSError, KeyError) as err:
        if isinstance(err, FileNotFoundError):
            raise _bad(path, "no such file") from err
        raise _bad(path, f"is not a readable .npz archive ({type(err).__name__}: {err})") from err
    if raw_meta.dtype.kind != "U" or raw_meta.shape != (1,):
        raise _bad(path, f"'metadata' must be a one-element string array, got {raw_meta.dtype} {raw_meta.shape}")
    meta, header = _parse_header(path, str(raw_meta[0]))
    return _build(path, header, meta, arrays)


# ---------------------------------------------------------------------- csv
def csv_columns(joint_names: tuple[str, ...]) -> list[str]:
    """Column headers, each with its unit: ``t [s]``, ``q[joint1] [rad]``, ..., ``total [J]``."""
    cols = ["t [s]"]
    for name, unit in JOINT_QUANTITIES:
        cols += [f"{name}[{j}] [{unit}]" for j in joint_names]
    cols += [f"{name} [{unit}]" for name, unit, _ in SCALAR_QUANTITIES]
    return cols


def _save_csv(trajectory: Trajectory, path: Path) -> None:
    table = np.column_stack(
        [trajectory.t]
        + [getattr(trajectory, name) for name, _ in JOINT_QUANTITIES]
        + [np.asarray(get(trajectory), dtype=float) for _, _, get in SCALAR_QUANTITIES]
    )

    def write(fh: Any) -> None:
        fh.write(f"# {FORMAT} {VERSION}\n")
        fh.write(f"# metadata: {json.dumps(_header(trajectory))}\n")
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(csv_columns(trajectory.joint_names))
        for row in table.tolist():
            writer.writerow([repr(x) for x in row])

    _atomic_write(path, write, binary=False)


def _load_csv(path: Path) -> Trajectory:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as err:
        raise _bad(path, "no such file") from err
    except (OSError, UnicodeDecodeError) as err:
        raise _bad(path, f"cannot be read as UTF-8 text ({err})") from err
    lines = text.split("\n")
    if len(lines) < 3 or not lines[0].startswith(f"# {FORMAT}"):
        raise _bad(path, f"not a {FORMAT} CSV (first line must be '# {FORMAT} {VERSION}')")
    if not lines[1].startswith("# metadata: "):
        raise _bad(path, "second line must be '# metadata: <JSON>'")
    meta, header = _parse_header(path, lines[1][len("# metadata: "):])
    rows = list(csv.reader(io.StringIO("\n".join(lines[2:]))))
    rows = [r for r in rows if r]
    expected = csv_columns(meta.joint_names)
    if not rows or rows[0] != expected:
        got = rows[0] if rows else []
        raise _bad(path, f"column header {got[:4]}... does not match the {len(meta.joint_names)} joints "
                         f"of its metadata (expected {expected[:4]}...)")
    body = rows[1:]
    values = np.empty((len(body), len(expected)))
    for i, row in enumerate(body):
        if len(row) != len(expected):
            raise _bad(path, f"data row {i + 1} has {len(row)} fields, expected {len(expected)}")
        try:
            values[i] = [float(x) for x in row]
        except ValueError as err:
            raise _bad(path, f"data row {i + 1} holds a non-number ({err})") from err
    nv = len(meta.joint_names)
    arrays = {"t": values[:, 0]}
    col = 1
    for name, _ in JOINT_QUANTITIES:
        arrays[name] = values[:, col : col + nv]
        col += nv
    for name, _, _ in SCALAR_QUANTITIES:
        arrays[name] = values[:, col]
        col += 1
    return _build(path, header, meta, arrays)


# ---------------------------------------------------------------------- public
def save_trajectory(trajectory: Trajectory, path: str | os.PathLike) -> Path:
    """Write ``trajectory`` to ``path`` (``.npz`` or ``.csv``) atomically; returns the path."""
    path = Path(path)
    if _suffix(path) == ".npz":
        _save_npz(trajectory, path)
    else:
        _save_csv(trajectory, path)
    return path


def load_trajectory(path: str | os.PathLike, arm: Arm | None = None) -> Trajectory:
    """Read a trajectory written by :func:`save_trajectory`.

    Args:
        path: A ``.npz`` or ``.csv`` file.
        arm: When given, the file must have been recorded on an arm with the same
            moving joints (count and names, in order).

    Raises:
        TrajectoryFileError: the file is missing, corrupt, holds a pickled object, is of
            another format, or belongs to an arm with other joints.
    """
    path = Path(path)
    trajectory = _load_npz(path) if _suffix(path) == ".npz" else _load_csv(path)
    if arm is not None:
        check_arm(trajectory, arm, path)
    return trajectory


def check_arm(trajectory: Trajectory, arm: Arm, path: str | os.PathLike | None = None) -> None:
    """Raise :class:`TrajectoryFileError` unless ``arm`` has the trajectory's joints."""
    label = "trajectory" if path is None else str(path)
    names = trajectory.joint_names
    if len(names) != arm.nv:
        raise TrajectoryFileError(
            f"{label}: recorded on an arm with {len(names)} joints ({', '.join(names)}), "
            f"but the arm has {arm.nv} ({', '.join(arm.joint_names)})",
            path=None if path is None else str(path),
        )
    if tuple(names) != tuple(arm.joint_names):
        raise TrajectoryFileError(
            f"{label}: recorded on joints {', '.join(names)}, but the arm's joints are {', '.join(arm.joint_names)}",
            path=None if path is None else str(path),
        )


def arm_from_metadata(meta: TrajectoryMetadata) -> Arm:
    """Rebuild the arm a trajectory was recorded on, springs, damping and gravity included.

    From :class:`TwoLinkParameters` when the metadata has them, else from the stored URDF
    text.  When the recorded source (a path or ``erd:NAME``) still holds the same URDF
    text, it is loaded from there, so ``package://`` meshes resolve as before.

    Raises:
        TrajectoryFileError: the stored description cannot be rebuilt.
    """
    from .loading import load_arm
    from .parameters import Spring, TwoLinkParameters

    springs = [Spring(k, q0) for k, q0 in zip(meta.stiffness, meta.rest_angles)]
    overrides = {"springs": springs, "damping": list(meta.damping), "gravity": meta.gravity}
    try:
        if meta.parameters is not None:
            arm = load_arm(TwoLinkParameters(**meta.parameters), **overrides)
        else:
            arm = None
            on_disk = bool(meta.source) and not meta.source.startswith("<") and Path(meta.source).is_file()
            if meta.source.startswith("erd:") or on_disk:
                try:
                    candidate = load_arm(meta.source, **overrides)
                    arm = candidate if candidate.urdf == meta.urdf else None
                except TwoLinkError:
                    arm = None
            if arm is None:
                arm = load_arm(meta.urdf, **overrides)
    except TwoLinkError as err:
        raise TrajectoryFileError(f"the recorded arm ({meta.source}) cannot be rebuilt: {err}") from err
    if tuple(arm.joint_names) != tuple(meta.joint_names):
        raise TrajectoryFileError(
            f"the recorded arm ({meta.source}) rebuilds with joints {', '.join(arm.joint_names)}, "
            f"not the recorded {', '.join(meta.joint_names)}"
        )
    if not math.isclose(arm.gravity, meta.gravity, rel_tol=0.0, abs_tol=0.0):
        raise TrajectoryFileError(f"the recorded arm ({meta.source}) rebuilds with gravity {arm.gravity}, not {meta.gravity}")
    return arm
