"""A recorded motion to identify from: times, joint angles, optionally motor torques and
(for simulated logs) exact velocities and accelerations.

Read from a :class:`~twolink_pin.simulation.trajectory.Trajectory` or its ``.npz``/``.csv`` file,
or from a plain CSV log with the same column headers (``t [s]``, ``q[JOINT] [rad]`` for
every joint, optionally ``tau[JOINT] [N m]``; lines starting with ``#`` are comments).
"""

from __future__ import annotations

import csv
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO

import numpy as np
from numpy.typing import ArrayLike

from ..checks import FloatArray, integer, positive
from ..errors import StateError, TrajectoryFileError
from ..simulation.trajectory import Trajectory
from ..simulation.trajectory_io import FORMAT, MAX_CSV_BYTES, bad_file, open_checked
from ..work import check_work

#: The fewest samples a recording may have.
MIN_SAMPLES = 3
#: The most samples a recording read from a file may have by default (``max_samples=``,
#: ``--max-samples`` raise it): about 30 s of identification and 0.5 GB of regressor.
MAX_SAMPLES = 200_000
_FIRST_LINE = 200  #: [characters] read of a CSV's first line to tell its format
_LONGEST_LINE = 1 << 20  #: [characters] of one line of a plain CSV log


def _matrix(x: ArrayLike, name: str, n: int, joint_names: Sequence[str]) -> FloatArray:
    """An ``(n, nv)`` finite float array; the error names the joint and the sample."""
    nv = len(joint_names)
    try:
        arr = np.array(x, dtype=float)
    except (TypeError, ValueError) as err:
        raise StateError(f"{name} must be an ({n}, {nv}) array of numbers", name=name) from err
    if arr.shape != (n, nv):
        raise StateError(f"{name} must have shape ({n}, {nv}) (one column per joint: {', '.join(joint_names)}), "
                         f"got shape {arr.shape}", name=name, expected=f"shape ({n}, {nv})", value=arr.shape)
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        i, j = (int(x) for x in bad[0])
        raise StateError(f"{name}[{joint_names[j]}] is not finite at sample {i} ({arr[i, j]!r}); "
                         f"{len(bad)} non-finite entries in all", name=f"{name}[{joint_names[j]}]",
                         expected="finite values", value=float(arr[i, j]))
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Recording:
    """Samples of one motion. N samples, nv joints.

    Attributes:
        t: Times [s], ``(N,)``, strictly increasing.
        q: Joint angles [rad], ``(N, nv)``.
        joint_names: The joints, in the order of the columns.
        tau: Motor torques [N m], ``(N, nv)``, or ``None`` for a free motion.
        v: Exact velocities [rad/s] (from a simulation), or ``None``.
        a: Exact accelerations [rad/s^2], or ``None``.
        source: Where the samples came from, for messages.
    """

    t: FloatArray
    q: FloatArray
    joint_names: tuple[str, ...]
    tau: FloatArray | None = None
    v: FloatArray | None = None
    a: FloatArray | None = None
    source: str = "recording"

    def __post_init__(self) -> None:
        names = tuple(str(n) for n in self.joint_names)
        object.__setattr__(self, "joint_names", names)
        t = np.array(self.t, dtype=float)
        if t.ndim != 1:
            raise StateError(f"{self.source}: t must be a 1-D array of times [s], got shape {t.shape}", name="t",
                             value=t.shape)
        if t.size < MIN_SAMPLES:
            raise StateError(f"{self.source}: {t.size} samples are too few (at least {MIN_SAMPLES})", name="t",
                             expected=f">= {MIN_SAMPLES} samples", value=t.size)
        if not np.all(np.isfinite(t)):
            i = int(np.flatnonzero(~np.isfinite(t))[0])
            raise StateError(f"{self.source}: t is not finite at sample {i} ({t[i]!r})", name="t", value=float(t[i]))
        steps = np.diff(t)
        if np.any(steps <= 0.0):
            i = int(np.flatnonzero(steps <= 0.0)[0])
            what = "repeated" if steps[i] == 0.0 else "not increasing"
            raise StateError(f"{self.source}: times are {what} at sample {i + 1} (t = {t[i]!r} s, then {t[i + 1]!r} "
                             "s); they must be strictly increasing", name="t", expected="strictly increasing",
                             value=float(t[i + 1]))
        t.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "q", _matrix(self.q, "q", t.size, names))
        for name in ("tau", "v", "a"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _matrix(getattr(self, name), name, t.size, names))
        if (self.v is None) != (self.a is None):
            raise StateError(f"{self.source}: give both exact velocities and accelerations, or neither", name="v")

    @property
    def nv(self) -> int:
        """Number of joints."""
        return self.q.shape[1]

    @property
    def free(self) -> bool:
        """True when no torque was recorded, or every recorded torque is zero."""
        return self.tau is None or not np.any(self.tau)

    def __len__(self) -> int:
        return self.t.shape[0]

    def part(self, start: float | None = None, stop: float | None = None) -> Recording:
        """The samples with ``start <= t <= stop`` [s] (bounds default to the ends)."""
        lo = -np.inf if start is None else float(start)
        hi = np.inf if stop is None else float(stop)
        keep = (self.t >= lo) & (self.t <= hi)

        def pick(x: FloatArray | None) -> FloatArray | None:
            return None if x is None else x[keep]

        t = self.t[keep]
        label = f"{self.source} [{t[0]:.4g}, {t[-1]:.4g}] s" if t.size else self.source
        return Recording(t=t, q=self.q[keep], joint_names=self.joint_names, tau=pick(self.tau),
                         v=pick(self.v), a=pick(self.a), source=label)

    def split(self, holdout: float) -> tuple[Recording, Recording]:
        """``(estimation, validation)``: the last ``holdout`` fraction of the duration (0 < holdout < 1) held out."""
        fraction = positive(holdout, "holdout")
        if fraction >= 1.0:
            raise StateError(f"holdout must be a fraction of the log between 0 and 1, got {holdout!r}",
                             name="holdout", value=holdout)
        t_split = float(self.t[0] + (1.0 - fraction) * (self.t[-1] - self.t[0]))
        return self.part(None, t_split), self.part(t_split, None)

    def with_noise(self, std: float, seed: int = 0) -> Recording:
        """A copy with white Gaussian noise of ``std`` [rad] on the angles (and the exact
        velocities and accelerations dropped: a noisy log has none)."""
        std = positive(std, "noise", "rad")
        rng = np.random.default_rng(integer(seed, "seed", minimum=0))
        return replace(self, q=self.q + rng.normal(scale=std, size=self.q.shape), v=None, a=None,
                       source=f"{self.source} + noise {std:g} rad")

    def without_derivatives(self) -> Recording:
        """A copy without exact velocities and accelerations (they are then filtered from ``q``)."""
        return replace(self, v=None, a=None)

    @classmethod
    def from_trajectory(cls, trajectory: Trajectory, *, source: str = "trajectory") -> Recording:
        """The angles, torques and exact derivatives of a simulated :class:`Trajectory`
        (``tau`` is ``None`` when no input torque drove it)."""
        tau = trajectory.tau if trajectory.metadata.has_torque else None
        return cls(t=trajectory.t, q=trajectory.q, joint_names=trajectory.joint_names, tau=tau, v=trajectory.v,
                   a=trajectory.a, source=source)

    @classmethod
    def load(cls, path: str | os.PathLike, *, max_samples: int | None = None) -> Recording:
        """A trajectory file (``.npz`` or ``.csv`` as :meth:`Trajectory.save` writes) or a
        plain CSV log of ``t [s]``, ``q[JOINT] [rad]`` and optionally ``tau[JOINT] [N m]``.

        Every format goes through one reader check first: a regular file (a FIFO or a
        device is refused by its kind) of at most the format's size limit, read as UTF-8
        with bounded lines; a plain CSV of more than ``max_samples`` rows (default
        :data:`MAX_SAMPLES`) is refused as soon as its row ``max_samples + 1`` is read.

        Raises:
            TrajectoryFileError: the file is missing, not a regular file, over the limits,
                not UTF-8 or not a log.
            StateError: a value is not finite, or the times are not strictly increasing.
        """
        path = Path(path)
        limit = MAX_SAMPLES if max_samples is None else integer(max_samples, "max_samples", minimum=MIN_SAMPLES)
        if path.suffix.lower() == ".csv" and not _is_trajectory_csv(path):
            return _load_plain_csv(path, limit)
        recording = cls.from_trajectory(Trajectory.load(path), source=str(path))
        check_work(f"{path}", name="samples", value=len(recording), estimate=len(recording), unit="samples",
                   limit=limit, option="max_samples (--max-samples)")
        return recording


def _is_trajectory_csv(path: Path) -> bool:
    with open_checked(path, MAX_CSV_BYTES, "r") as fh:
        try:
            return fh.readline(_FIRST_LINE).startswith(f"# {FORMAT}")
        except UnicodeDecodeError as err:
            raise bad_file(path, f"cannot be read as UTF-8 text ({err})") from err


def _load_plain_csv(path: Path, max_samples: int) -> Recording:
    with open_checked(path, MAX_CSV_BYTES, "r") as fh:
        try:
            lines = (line for line in _bounded(path, fh) if not line.lstrip().startswith("#"))
            rows: list[list[str]] = []
            for row in csv.reader(lines):
                if not row:
                    continue
                rows.append(row)
                if len(rows) > max_samples + 1:
                    check_work(f"{path}", name="samples", value=f"more than {max_samples}",
                               estimate=len(rows) - 1, unit="samples", limit=max_samples,
                               option="max_samples (--max-samples)")
        except UnicodeDecodeError as err:
            raise bad_file(path, f"cannot be read as UTF-8 text ({err})") from err
        except csv.Error as err:
            raise bad_file(path, f"not a readable CSV ({err})") from err
    if not rows:
        raise TrajectoryFileError(f"{path}: no column header", path=str(path))
    header = [h.strip() for h in rows[0]]
    if not header or header[0] != "t [s]":
        raise TrajectoryFileError(f"{path}: the first column must be 't [s]', got {header[:1]}", path=str(path))
    q_cols = [(i, h[2:h.index("]")]) for i, h in enumerate(header) if h.startswith("q[") and h.endswith("] [rad]")]
    tau_cols = [(i, h[4:h.index("]")]) for i, h in enumerate(header) if h.startswith("tau[") and h.endswith("] [N m]")]
    if not q_cols:
        raise TrajectoryFileError(f"{path}: no joint angle columns 'q[JOINT] [rad]' in the header", path=str(path))
    names = [n for _, n in q_cols]
    if tau_cols and [n for _, n in tau_cols] != names:
        raise TrajectoryFileError(f"{path}: torque columns {[n for _, n in tau_cols]} do not match the angle "
                                  f"columns {names}", path=str(path))
    values = np.empty((len(rows) - 1, len(header)))
    for i, row in enumerate(rows[1:]):
        if len(row) != len(header):
            raise TrajectoryFileError(f"{path}: data row {i + 1} has {len(row)} fields, expected {len(header)}",
                                      path=str(path))
        try:
            values[i] = [float(x) for x in row]
        except ValueError as err:
            raise TrajectoryFileError(f"{path}: data row {i + 1} holds a non-number ({err})", path=str(path)) from err
    tau = values[:, [i for i, _ in tau_cols]] if tau_cols else None
    return Recording(t=values[:, 0], q=values[:, [i for i, _ in q_cols]], joint_names=tuple(names), tau=tau,
                     source=str(path))


def _bounded(path: Path, fh: IO[str]) -> Iterator[str]:
    """The lines of ``fh``, each read with a bounded ``readline`` (a file of one endless
    line, ``/dev/zero`` renamed, is refused at :data:`_LONGEST_LINE` characters)."""
    number = 0
    while True:
        text = fh.readline(_LONGEST_LINE + 1)
        number += 1
        if not text:
            return
        if len(text) > _LONGEST_LINE:
            raise bad_file(path, f"line {number} is longer than {_LONGEST_LINE} characters")
        yield text
