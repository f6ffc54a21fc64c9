"""A recorded motion to identify from: times, joint angles, optionally motor torques and
(for simulated logs) exact velocities and accelerations.

Read from a :class:`~twolink_pin.simulation.trajectory.Trajectory` or its ``.npz``/``.csv``/``.mcap``
file, from a plain CSV log with the same column headers (``t [s]``, ``q[JOINT] [rad]`` for
every joint, optionally ``tau[JOINT] [N m]``; lines starting with ``#`` are comments), or
from a robot's ROS 2 bag of ``sensor_msgs/msg/JointState`` (:mod:`twolink_pin.simulation.rosbag_io`
reads it): position as the angles, effort as the motor torques, times from the first
message's stamp, resampled to the median period when irregular
(:func:`~.filtering.even_samples`).
"""

from __future__ import annotations

import csv
import os
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO

import numpy as np
import scipy.integrate
from numpy.typing import ArrayLike

from ..checks import FloatArray, integer, positive
from ..errors import RecordingWarning, StateError, TrajectoryFileError
from ..model.arm import Arm
from ..model.energy import Energy
from ..simulation import rosbag_io
from ..simulation.trajectory import Trajectory, TrajectoryMetadata
from ..simulation.trajectory_io import FORMAT, MAX_CSV_BYTES, bad_file, open_checked
from ..work import check_work
from .filtering import DEFAULT_CUTOFF_HZ, even_samples, sample_rate, savitzky_golay

#: The fewest samples a recording may have.
MIN_SAMPLES = 3
#: The most samples a recording read from a file may have by default (``max_samples=``,
#: ``--max-samples`` raise it): about 30 s of identification and 0.5 GB of regressor.
MAX_SAMPLES = 200_000
_FIRST_LINE = 200  #: [characters] read of a CSV's first line to tell its format
_LONGEST_LINE = 1 << 20  #: [characters] of one line of a plain CSV log


def _matrix(x: ArrayLike, name: str, n: int, joint_names: Sequence[str], source: str) -> FloatArray:
    """An ``(n, nv)`` finite float array; the error names the source, the joint and the sample."""
    nv = len(joint_names)
    try:
        arr = np.array(x, dtype=float)
    except (TypeError, ValueError) as err:
        raise StateError(f"{source}: {name} must be an ({n}, {nv}) array of numbers", name=name) from err
    if arr.shape != (n, nv):
        raise StateError(f"{source}: {name} must have shape ({n}, {nv}) (one column per joint: "
                         f"{', '.join(joint_names)}), got shape {arr.shape}", name=name,
                         expected=f"shape ({n}, {nv})", value=arr.shape)
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        i, j = (int(x) for x in bad[0])
        raise StateError(f"{source}: {name}[{joint_names[j]}] is not finite at sample {i} ({arr[i, j]!r}); "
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
        object.__setattr__(self, "q", _matrix(self.q, "q", t.size, names, self.source))
        for name in ("tau", "v", "a"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _matrix(getattr(self, name), name, t.size, names, self.source))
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

    def as_trajectory(self, arm: Arm, cutoff_hz: float = DEFAULT_CUTOFF_HZ) -> Trajectory:
        """The log as a :class:`Trajectory` of ``arm`` (its joints, in its order), to view or save.

        Angles and torques (zeros when none were recorded) as recorded; velocities and
        accelerations as recorded or else from the Savitzky-Golay filter (its ends
        included); the energies from ``arm``'s model at those states, the damping's
        dissipation and the torque's work by the trapezoidal rule.  The metadata's method
        is ``"recorded"`` and its message says what was computed.
        """
        rec = self.columns(arm.joint_names)
        if rec.v is not None and rec.a is not None:
            v, a, how = rec.v, rec.a, "recorded velocities and accelerations"
        else:
            sg = savitzky_golay(sample_rate(rec.t), cutoff_hz)
            _, v, a = sg.derivatives(rec.q)
            how = f"velocities and accelerations from a {sg.describe()}"
        tau = np.zeros_like(rec.q) if rec.tau is None else rec.tau
        energies = [arm.energy(qi, vi) for qi, vi in zip(rec.q, v)]
        kinetic, gravity, spring = (np.array([getattr(e, n) for e in energies]) for n in ("kinetic", "gravity",
                                                                                          "spring"))
        power = {"dissipated": np.sum(arm.damping * v**2, axis=1), "input_work": np.sum(tau * v, axis=1)}
        work = {k: scipy.integrate.cumulative_trapezoid(p, rec.t, initial=0.0) for k, p in power.items()}
        return Trajectory(
            t=rec.t, q=rec.q, v=v, a=a, tau=tau, energy=Energy(kinetic, gravity, spring, kinetic + gravity + spring),
            dissipated=work["dissipated"], input_work=work["input_work"], success=True,
            message=f"recorded motion ({rec.source}); {how}; energies from the model of {arm.source}", nfev=0,
            metadata=TrajectoryMetadata.of_arm(arm, "recorded", has_torque=rec.tau is not None,
                                               extra={"recording": rec.source}),
        )

    @classmethod
    def from_trajectory(cls, trajectory: Trajectory, *, source: str = "trajectory") -> Recording:
        """The angles, torques and exact derivatives of a simulated :class:`Trajectory`
        (``tau`` is ``None`` when no input torque drove it)."""
        tau = trajectory.tau if trajectory.metadata.has_torque else None
        return cls(t=trajectory.t, q=trajectory.q, joint_names=trajectory.joint_names, tau=tau, v=trajectory.v,
                   a=trajectory.a, source=source)

    @classmethod
    def load(cls, path: str | os.PathLike, *, topic: str = rosbag_io.TOPIC, joints: Sequence[str] | None = None,
             max_bytes: int | None = None, max_messages: int | None = None,
             max_samples: int | None = None) -> Recording:
        """A trajectory file (``.npz``, ``.csv`` or ``.mcap`` as :meth:`Trajectory.save`
        writes), a plain CSV log of ``t [s]``, ``q[JOINT] [rad]`` and optionally
        ``tau[JOINT] [N m]``, or a robot's ROS 2 bag (a rosbag2 folder or a ``.mcap`` file).

        A bag's ``topic`` of ``sensor_msgs/msg/JointState`` gives the angles (position),
        the torques (effort, when recorded) and the times (``header.stamp``, from the
        first message's); ``joints`` picks the columns by name (default: every joint of
        the first message).  What had to change for the filter is warned
        (:class:`~twolink_pin.errors.RecordingWarning`): joints ignored, repeated messages
        dropped, receive times for unstamped messages, irregular samples resampled.
        ``max_bytes`` and ``max_messages`` raise the bag's limits
        (:mod:`twolink_pin.simulation.rosbag_io`).

        Every format goes through one reader check first: a regular file (a FIFO or a
        device is refused by its kind) of at most the format's size limit, read as UTF-8
        with bounded lines; a plain CSV of more than ``max_samples`` rows (default
        :data:`MAX_SAMPLES`) is refused as soon as its row ``max_samples + 1`` is read.

        Raises:
            TrajectoryFileError: the file is missing or not a log; a bag without the topic,
                with another message type on it, corrupt, truncated, a joint missing,
                arrays of unequal length, stamps going back (naming bag and topic).
            StateError: a value is not finite, the times are not strictly increasing, or a
                bag's gap is too long to fill.
            DependencyError: a bag without the rosbags package (the ``ros`` extra).

        Every file goes through one reader check first: a regular file (a FIFO or a device
        is refused by its kind) within its size limit, read as UTF-8 with bounded lines; a
        log of more than ``max_samples`` samples (default :data:`MAX_SAMPLES`; a plain CSV as
        soon as its row ``max_samples + 1`` is read) is refused.
        """
        path = Path(path)
        limit = MAX_SAMPLES if max_samples is None else integer(max_samples, "max_samples", minimum=MIN_SAMPLES)
        if rosbag_io.is_bag(path):
            limits = {"max_bytes": max_bytes, "max_messages": max_messages}
            if topic == rosbag_io.TOPIC and rosbag_io.has_run_header(path, **limits):
                recording = cls.from_trajectory(Trajectory.load(path, max_bytes=max_bytes), source=str(path))
                return recording if joints is None else recording.columns(joints)
            return _load_bag(path, topic, joints, **limits)
        if path.suffix.lower() == ".csv" and not _is_trajectory_csv(path):
            recording = _load_plain_csv(path, limit)
        else:
            recording = cls.from_trajectory(Trajectory.load(path), source=str(path))
        check_work(f"{path}", name="samples", value=len(recording), estimate=len(recording), unit="samples",
                   limit=limit, option="max_samples (--max-samples)")
        return recording if joints is None else recording.columns(joints)

    def columns(self, joints: Sequence[str]) -> Recording:
        """The recording of ``joints`` only, in that order.

        Raises:
            StateError: a joint that is not recorded (naming it and the recorded ones).
        """
        missing = [j for j in joints if j not in self.joint_names]
        if missing:
            raise StateError(f"{self.source}: no joint {', '.join(missing)} recorded (the log has "
                             f"{', '.join(self.joint_names)})", name="joints", value=missing[0])
        cols = [self.joint_names.index(j) for j in joints]

        def pick(x: FloatArray | None) -> FloatArray | None:
            return None if x is None else x[:, cols]

        return Recording(t=self.t, q=self.q[:, cols], joint_names=tuple(joints), tau=pick(self.tau), v=pick(self.v),
                         a=pick(self.a), source=self.source)


def _load_bag(path: Path, topic: str, joints: Sequence[str] | None, **limits: int | None) -> Recording:
    """A robot's joint states, evenly spaced for the filter; every change warned."""
    states = rosbag_io.read_joint_states(path, topic, None if joints is None else tuple(joints), **limits)
    where = states.where
    notes = []
    if states.extra_joints:
        notes.append(f"{where}: joint(s) {', '.join(states.extra_joints)} ignored (not asked for: "
                     f"{', '.join(states.joint_names)} are read)")
    if states.time_source != "header.stamp":
        notes.append(f"{where}: times from the bag's {states.time_source}")
    if states.duplicates:
        notes.append(f"{where}: {states.duplicates} message(s) repeating the previous one (same stamp and values) "
                     "dropped")
    if len(states.stamps) < MIN_SAMPLES:
        raise StateError(f"{where}: {len(states.stamps)} samples are too few (at least {MIN_SAMPLES})", name="t",
                         value=len(states.stamps))
    t = (states.stamps - states.stamps[0]) / 1e9  # [s] from the first message; integer ns until then
    t, columns, how = even_samples(t, {"q": states.position, "tau": states.effort}, where=where)
    if how is not None:
        notes.append(how)
    for note in notes:
        warnings.warn(note, RecordingWarning, stacklevel=3)
    label = where if how is None else f"{where} (resampled)"
    q = columns["q"]
    assert q is not None  # the position is always recorded
    return Recording(t=t, q=q, joint_names=states.joint_names, tau=columns["tau"], source=label)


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
