"""ROS 2 bags in and out: a robot's ``sensor_msgs/msg/JointState`` log, and a run written
for Foxglove or RViz.

Read and written with :mod:`rosbags` (the ``ros`` extra: ``pip install 'twolink-pin[ros]'``),
a pure-Python reader and writer of ROS 1 and ROS 2 bags (MCAP and SQLite3 storage, the
standard message types built in); no ROS installation is needed.

In
--
:func:`read_joint_states` reads one topic (default ``/joint_states``) of a rosbag2 folder
(MCAP or SQLite3 storage, with its ``metadata.yaml``) or of a single ``.mcap`` file:

* joints are matched by name, whatever their order in each message; joints the caller
  did not ask for are ignored and listed (:attr:`JointStates.extra_joints`), a joint
  asked for and missing from a message is an error naming it and the message;
* time is ``header.stamp``; when every stamp is zero (a driver that does not stamp) the
  bag's receive time is used instead and :attr:`JointStates.time_source` says so;
* position must have one entry per name; velocity and effort may be empty (absent) in
  every message, else they too have one entry per name;
* stamps must not go back; a message repeating the previous stamp with the same values
  (a driver publishing twice) is dropped and counted, one with other values is refused.

The samples are returned as recorded, however irregular; what to do about irregular
sampling is the caller's method (identification resamples, see
:func:`twolink_pin.identify.filtering.even_samples`).

Out
---
:func:`write_run` writes a run as one ``.mcap`` file: rosbag2's MCAP storage, the file that
``ros2 bag play``, ``ros2 bag info`` and Foxglove open directly.  One file rather than
rosbag2's folder (``metadata.yaml`` beside the storage file) because a run is handled as one
file (``--out run.mcap``, like ``.npz``) and the MCAP file carries its own schemas, channels
and index; the folder's ``metadata.yaml`` only repeats them.  Topics:

``/joint_states`` (``sensor_msgs/msg/JointState``)
    every sample: ``header.stamp`` = t, position = q [rad], velocity = v [rad/s],
    effort = the motor torque tau [N m].
``/tf`` (``tf2_msgs/msg/TFMessage``)
    every sample: each URDF link's placement in the root link's frame, from Pinocchio's
    frame placements (``frame_id`` the root link, ``child_frame_id`` the link), so the
    TF tree is exact at every sample without composing joint transforms.
``/robot_description`` (``std_msgs/msg/String``)
    once: the arm's URDF (what Foxglove's 3D panel and RViz's RobotModel draw).
``/twolink/trajectory`` (``std_msgs/msg/String``)
    once: the JSON header of :mod:`twolink_pin.simulation.trajectory_io` (run outcome and arm metadata).
``/twolink/samples`` (``std_msgs/msg/Float64MultiArray``)
    every sample: ``a`` [rad/s^2], then the energies and work [J] (the dimension's label
    names the columns), so :func:`read_run` gives back every array of the ``.npz`` format.

Stamps are integer nanoseconds: times come back within 0.5 ns, the other arrays exactly.

Bounds: a bag is refused before it is read when its files hold more than ``max_bytes``
(default :data:`MAX_BYTES`) or its index declares more than ``max_messages`` (default
:data:`MAX_MESSAGES`) messages; both are raisable.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import struct
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .._atomic import atomic_write
from ..errors import DependencyError, TrajectoryFileError
from .trajectory_io import (
    ARRAY_NAMES,
    JOINT_QUANTITIES,
    MAX_RATIO,
    SCALAR_QUANTITIES,
    RawTrajectory,
    check_arrays,
    parse_header,
)

if TYPE_CHECKING:
    from ..model.arm import Arm

SUFFIX = ".mcap"
TOPIC = "/joint_states"  #: default topic of the joint states
TF_TOPIC = "/tf"
DESCRIPTION_TOPIC = "/robot_description"
HEADER_TOPIC = "/twolink/trajectory"
SAMPLES_TOPIC = "/twolink/samples"
JOINT_STATE = "sensor_msgs/msg/JointState"
STRING = "std_msgs/msg/String"
MULTI_ARRAY = "std_msgs/msg/Float64MultiArray"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"

MAX_BYTES = 1 << 30  #: [bytes] default limit of a bag's files and of their chunks' decompressed sizes
MAX_MESSAGES = 2_000_000  #: default limit of the messages a bag's index declares (33 min of 1 kHz joint states)
_NS = 1_000_000_000  #: nanoseconds per second
_MCAP_MAGIC = b"\x89MCAP0\r\n"
_MCAP_CHUNK = 0x06  #: opcode of an MCAP chunk record
_SAMPLE_COLUMNS = ("a", *(name for name, _ in SCALAR_QUANTITIES))


def rosbags() -> Any:
    """The :mod:`rosbags` modules used here (imported on first use).

    Raises:
        DependencyError: rosbags is not installed (the ``ros`` extra).
    """
    try:
        import rosbags.highlevel
        import rosbags.rosbag2
        import rosbags.typesys
    except ImportError as err:
        raise DependencyError("ROS bags need the rosbags package: pip install 'twolink-pin[ros]'",
                              package="rosbags", extra="ros") from err
    return rosbags


def is_bag(path: str | os.PathLike) -> bool:
    """True for a ``.mcap`` file name or a rosbag2 folder (one holding ``metadata.yaml``)."""
    path = Path(path)
    return path.suffix.lower() == SUFFIX or (path.is_dir() and (path / "metadata.yaml").is_file())


def _bad(path: str | os.PathLike, what: str) -> TrajectoryFileError:
    return TrajectoryFileError(f"{path}: {what}", path=str(path))


def _typestore() -> Any:
    """rosbags' message types of ROS 2 Humble (JointState, TFMessage, String ... are the same in every
    ROS 2 release; a bag's own message definitions take precedence when reading)."""
    typesys = rosbags().typesys
    return typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)


def _size(path: Path) -> int:
    """[bytes] of a bag file, or of every file in a bag folder (links not followed)."""
    if path.is_dir():
        return sum(p.lstat().st_size for p in path.rglob("*") if p.is_file() and not p.is_symlink())
    return path.stat().st_size


def _check_mcap(path: Path, budget: list[int]) -> None:
    """Walk the top-level records of an MCAP file before rosbags reads it: each record's
    length must lie within the file, and each chunk's declared decompressed size (and, for
    zstd and lz4, the size its compressed frame declares) must fit what is left of
    ``budget[0]`` [bytes] and be at most :data:`~.trajectory_io.MAX_RATIO` times its
    compressed size.  rosbags trusts these lengths: a corrupt one would make it allocate
    exabytes, or decompress a bomb, before its own checks."""
    size = path.stat().st_size
    with open(path, "rb") as fh:
        if fh.read(8) != _MCAP_MAGIC:
            raise _bad(path, "is not an MCAP file (no MCAP magic at its start)")
        offset = 8
        while offset < size - 8:
            head = fh.read(9)
            if len(head) < 9:
                raise _bad(path, f"is truncated: a record header at byte {offset} is cut off")
            opcode, length = head[0], struct.unpack("<Q", head[1:])[0]
            if length > size - offset - 9:
                raise _bad(path, f"is corrupt or truncated: the record at byte {offset} declares {length} bytes, "
                                 f"past the end of the file ({size} bytes)")
            if opcode == _MCAP_CHUNK:
                _check_chunk(path, fh, offset, length, budget)
            offset += 9 + length
            fh.seek(offset)
        if offset != size - 8 or fh.read(8) != _MCAP_MAGIC:
            raise _bad(path, "is truncated: it does not end with the MCAP magic")


def _check_chunk(path: Path, fh: Any, offset: int, length: int, budget: list[int]) -> None:
    head = fh.read(min(length, 1 << 16))
    try:
        uncompressed = struct.unpack_from("<Q", head, 16)[0]
        name_length = struct.unpack_from("<I", head, 28)[0]
        compression = head[32:32 + name_length].decode("ascii")
        packed = struct.unpack_from("<Q", head, 32 + name_length)[0]
        frame = head[40 + name_length:]
    except (struct.error, UnicodeDecodeError) as err:
        raise _bad(path, f"is corrupt: the chunk at byte {offset} has an unreadable header") from err
    declared = uncompressed
    if compression and uncompressed > max(packed, 1) * MAX_RATIO and uncompressed > 1 << 20:
        raise _bad(path, f"the chunk at byte {offset} would decompress {packed} bytes to {uncompressed} "
                         f"(ratio over {MAX_RATIO:g}): refused as a decompression bomb")
    if compression in ("zstd", "lz4"):
        declared = _frame_size(compression, frame)
        if declared != uncompressed:
            raise _bad(path, f"the {compression} chunk at byte {offset} declares {uncompressed} bytes but its frame "
                             f"{'declares ' + str(declared) if declared is not None else 'declares no size'}")
    if declared > budget[0]:
        raise _bad(path, f"the chunk at byte {offset} decompresses to {declared} bytes, over what is left of the "
                         "limit (max_bytes= raises it)")
    budget[0] -= declared


def _frame_size(compression: str, frame: bytes) -> int | None:
    """[bytes] the compressed frame at the start of ``frame`` says it decompresses to, or None."""
    try:
        if compression == "zstd":
            try:
                from compression import zstd  # Python 3.14
            except ImportError:
                from backports import zstd  # what rosbags uses before 3.14
            return zstd.get_frame_info(frame).decompressed_size
        import lz4.frame

        size = lz4.frame.get_frame_info(frame).get("content_size", 0)
        return int(size) if size else None
    except (ValueError, RuntimeError, TypeError, AttributeError):  # the libraries' "not a frame"
        return None


# The errors rosbags (and the struct and zstd/lz4 decoding under it) raises on a corrupt or
# truncated bag; each is turned into the library's error naming the bag.
def _reader_errors() -> tuple[type[BaseException], ...]:
    rb = rosbags()
    from rosbags.serde import SerdeError

    return (rb.highlevel.AnyReaderError, rb.rosbag2.ReaderError, SerdeError, OSError, EOFError, ValueError,
            KeyError, IndexError, TypeError, AttributeError, struct.error, UnicodeDecodeError)


@contextlib.contextmanager
def _opened(path: str | os.PathLike, max_bytes: int | None, max_messages: int | None) -> Iterator[Any]:
    """An open ``AnyReader`` on the bag at ``path``, once its size and message count are in bounds."""
    rb = rosbags()
    path = Path(path)
    limit = MAX_BYTES if max_bytes is None else int(max_bytes)
    most = MAX_MESSAGES if max_messages is None else int(max_messages)
    if not path.exists():
        raise _bad(path, "no such bag (a rosbag2 folder or a .mcap file)")
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise _bad(path, "is a folder without metadata.yaml, not a rosbag2 bag")
    if not path.is_dir() and not path.is_file():
        raise _bad(path, "is not a regular file (a FIFO, socket or device); a bag is a .mcap file or a folder")
    size = _size(path)
    if size > limit:
        raise _bad(path, f"the bag is {size} bytes, over the limit of {limit} bytes (max_bytes= raises it)")
    budget = [limit]
    for storage in sorted(path.glob("*.mcap")) if path.is_dir() else [path]:
        if storage.suffix.lower() == SUFFIX and storage.is_file():
            _check_mcap(storage, budget)
    errors = _reader_errors()
    try:
        reader = rb.highlevel.AnyReader([path], default_typestore=_typestore())
        reader.open()
    except errors as err:
        raise _bad(path, f"is not a readable ROS 2 bag ({type(err).__name__}: {err})") from err
    try:
        count = sum(c.msgcount for c in reader.connections)
        if count > most:
            raise _bad(path, f"the bag declares {count} messages, over the limit of {most} (max_messages= raises it)")
        yield reader
    finally:
        with contextlib.suppress(*errors):
            reader.close()


def _messages(reader: Any, path: Path, topic: str, msgtype: str, required: bool = True) -> Iterator[tuple[int, Any]]:
    """(receive time [ns], message) of every message on ``topic``, checked to be of ``msgtype``."""
    connections = [c for c in reader.connections if c.topic == topic]
    if not connections:
        if not required:
            return
        topics = sorted({f"{c.topic} ({c.msgtype})" for c in reader.connections})
        raise _bad(path, f"no topic {topic} in the bag (it holds {', '.join(topics) or 'no topics'}; "
                         "--topic chooses another)")
    for c in connections:
        if c.msgtype != msgtype:
            raise _bad(path, f"topic {topic} carries {c.msgtype}, expected {msgtype}")
    errors = _reader_errors()
    index = 0
    try:
        for _, received, raw in reader.messages(connections=connections):
            yield int(received), reader.deserialize(raw, msgtype)
            index += 1
    except TrajectoryFileError:
        raise
    except errors as err:
        raise _bad(path, f"topic {topic}: message {index} cannot be read, the bag is corrupt or truncated "
                         f"({type(err).__name__}: {err})") from err


class JointStates(NamedTuple):
    """One topic of joint states, as recorded.

    Attributes:
        stamps: Times [ns] (``int64``, as recorded, not shifted), ``(N,)``, strictly increasing
            (repeated messages dropped).
        joint_names: The joints, in the order of the columns.
        position: [rad] or [m], ``(N, nv)``.
        velocity: [rad/s], ``(N, nv)``, or None when not recorded.
        effort: [N m], ``(N, nv)``, or None when not recorded.
        extra_joints: Joints in the messages that were not asked for (ignored).
        time_source: ``"header.stamp"`` or ``"receive time (every header.stamp is zero)"``.
        duplicates: Messages dropped because they repeated the previous one.
        where: ``"BAG topic TOPIC"``, for messages.
    """

    stamps: np.ndarray
    joint_names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray | None
    effort: np.ndarray | None
    extra_joints: tuple[str, ...]
    time_source: str
    duplicates: int
    where: str


def _columns(names: list[str], wanted: tuple[str, ...], path: Path, topic: str, index: int) -> np.ndarray:
    if len(set(names)) != len(names):
        twice = sorted({n for n in names if names.count(n) > 1})
        raise _bad(path, f"topic {topic}: message {index} names joint(s) {', '.join(twice)} more than once")
    missing = [j for j in wanted if j not in names]
    if missing:
        raise _bad(path, f"topic {topic}: message {index} has no joint {', '.join(missing)} "
                         f"(it names {', '.join(names) or 'none'})")
    return np.array([names.index(j) for j in wanted], dtype=np.intp)


def _joint_states(reader: Any, path: Path, topic: str, joints: tuple[str, ...] | None) -> JointStates:
    count = sum(c.msgcount for c in reader.connections if c.topic == topic)
    stamps = np.zeros(count, dtype=np.int64)
    received = np.zeros(count, dtype=np.int64)
    wanted = joints
    seen: set[str] = set()
    cache: dict[tuple[str, ...], np.ndarray] = {}
    values: dict[str, np.ndarray] = {}
    present: dict[str, np.ndarray] = {}
    n = 0
    for recv, msg in _messages(reader, path, topic, JOINT_STATE):
        if n >= count:
            raise _bad(path, f"topic {topic}: more messages than the bag's index declares ({count})")
        names = [str(x) for x in msg.name]
        key = tuple(names)
        if wanted is None:
            wanted = key
        if key not in cache:
            cache[key] = _columns(names, wanted, path, topic, n)
            seen.update(names)
        cols = cache[key]
        if not values:
            values = {f: np.zeros((count, len(wanted))) for f in ("position", "velocity", "effort")}
            present = {f: np.zeros(count, dtype=bool) for f in ("velocity", "effort")}
        for field in ("position", "velocity", "effort"):
            data = np.asarray(getattr(msg, field), dtype=float)
            if data.size == 0 and field != "position":
                continue
            if data.shape != (len(names),):
                raise _bad(path, f"topic {topic}: message {n} has {len(names)} names but {data.size} {field} "
                                 "values (arrays of unequal length)")
            values[field][n] = data[cols]
            if field != "position":
                present[field][n] = True
        stamps[n] = int(msg.header.stamp.sec) * _NS + int(msg.header.stamp.nanosec)
        received[n] = recv
        n += 1
    where = f"{path} topic {topic}"
    if n == 0 or wanted is None:
        raise _bad(path, f"topic {topic} holds no messages")
    stamps, received = stamps[:n], received[:n]
    for field in ("position", "velocity", "effort"):
        values[field] = values[field][:n]
    optional: dict[str, np.ndarray | None] = {}
    for field in ("velocity", "effort"):
        flags = present[field][:n]
        if flags.all():
            optional[field] = values[field]
        elif not flags.any():
            optional[field] = None
        else:
            first = int(np.flatnonzero(flags != flags[0])[0])
            raise _bad(path, f"topic {topic}: {field} is recorded in some messages but not others "
                             f"(message {first} {'lacks' if flags[0] else 'has'} it, message 0 "
                             f"{'has' if flags[0] else 'lacks'} it)")
    if not np.any(stamps):  # a zero stamp among others (a run from t = 0) is a time like any other
        stamps, source = received, "receive time (every header.stamp is zero)"
    else:
        source = "header.stamp"
    steps = np.diff(stamps)
    if np.any(steps < 0):
        back = int(np.flatnonzero(steps < 0)[0])
        raise _bad(path, f"topic {topic}: stamps go back at message {back + 1} ({stamps[back]} ns, then "
                         f"{stamps[back + 1]} ns by {source}); they must not decrease")
    keep = np.ones(n, dtype=bool)
    for i in np.flatnonzero(steps == 0):
        recorded = [values["position"], *(a for a in optional.values() if a is not None)]
        same = all(np.array_equal(a[i], a[i + 1]) for a in recorded)
        if not same:
            raise _bad(path, f"topic {topic}: messages {i} and {i + 1} have the same stamp ({stamps[i]} ns) but "
                             "different values")
        keep[i + 1] = False
    return JointStates(
        stamps=stamps[keep], joint_names=tuple(wanted), position=values["position"][keep],
        velocity=None if optional["velocity"] is None else optional["velocity"][keep],
        effort=None if optional["effort"] is None else optional["effort"][keep],
        extra_joints=tuple(sorted(seen - set(wanted))), time_source=source, duplicates=int(n - keep.sum()),
        where=where,
    )


def read_joint_states(path: str | os.PathLike, topic: str = TOPIC, joints: tuple[str, ...] | None = None, *,
                      max_bytes: int | None = None, max_messages: int | None = None) -> JointStates:
    """The ``sensor_msgs/msg/JointState`` messages on ``topic`` of the bag at ``path``.

    Args:
        path: A rosbag2 folder (MCAP or SQLite3 storage) or a ``.mcap`` file.
        topic: The topic.
        joints: The joints to read, by name (their order is the columns'); default every
            joint of the first message, in its order.
        max_bytes: Largest bag read [bytes] (default :data:`MAX_BYTES`).
        max_messages: Most messages the bag may declare (default :data:`MAX_MESSAGES`).

    Raises:
        DependencyError: rosbags is not installed.
        TrajectoryFileError: naming the bag and topic: no such bag or topic, another
            message type on it, a corrupt or truncated file, a joint missing, arrays of
            unequal length, stamps going back, over the limits.
    """
    path = Path(path)
    with _opened(path, max_bytes, max_messages) as reader:
        return _joint_states(reader, path, topic, None if joints is None else tuple(joints))


def has_run_header(path: str | os.PathLike, *, max_bytes: int | None = None,
                   max_messages: int | None = None) -> bool:
    """True when the bag holds the ``/twolink/trajectory`` header of a run :func:`write_run` wrote."""
    with _opened(path, max_bytes, max_messages) as reader:
        return any(c.topic == HEADER_TOPIC for c in reader.connections)


# ---------------------------------------------------------------------- a run
def _sample_labels(joint_names: tuple[str, ...]) -> str:
    return ",".join([*(f"a[{j}]" for j in joint_names), *_SAMPLE_COLUMNS[1:]])


def read_run(path: str | os.PathLike, *, max_bytes: int | None = None,
             max_messages: int | None = None) -> RawTrajectory:
    """A run :func:`write_run` wrote, as :func:`twolink_pin.simulation.trajectory_io.read` gives a file.

    Raises:
        TrajectoryFileError: what :func:`read_joint_states` raises, a bag without the run's
            header (a robot's log: read it with ``Recording.load``), or topics that disagree.
    """
    path = Path(path)
    with _opened(path, max_bytes, max_messages) as reader:
        texts = [msg.data for _, msg in _messages(reader, path, HEADER_TOPIC, STRING, required=False)]
        if len(texts) != 1:
            raise _bad(path, f"has {len(texts)} messages on {HEADER_TOPIC}, not the one header of a run written by "
                             "twolink-pin (a robot's log has none: 'twolink identify' and Recording.load read it, "
                             "'twolink view --source URDF' shows it)")
        names, header = parse_header(path, texts[0])
        states = _joint_states(reader, path, TOPIC, names)
        n, nv = len(states.stamps), len(names)
        labels = _sample_labels(names)
        extra = np.zeros((n, nv + len(_SAMPLE_COLUMNS) - 1))
        i = 0
        for recv, msg in _messages(reader, path, SAMPLES_TOPIC, MULTI_ARRAY):
            dims = list(msg.layout.dim)
            if len(dims) != 1 or dims[0].label != labels or msg.data.shape != (extra.shape[1],):
                raise _bad(path, f"topic {SAMPLES_TOPIC}: message {i} is not the samples of {', '.join(names)} "
                                 f"(expected {extra.shape[1]} values labelled {labels!r})")
            if i >= n or recv != states.stamps[i]:
                raise _bad(path, f"topic {SAMPLES_TOPIC}: message {i} does not match a sample of {TOPIC}")
            extra[i] = msg.data
            i += 1
        if i != n:
            raise _bad(path, f"topic {SAMPLES_TOPIC} has {i} messages for {n} samples on {TOPIC}")
    if states.duplicates or states.velocity is None or states.effort is None or states.time_source != "header.stamp":
        raise _bad(path, f"topic {TOPIC} is not the joint states of a run written by twolink-pin")
    arrays = {"t": states.stamps / _NS, "q": states.position, "v": states.velocity, "a": extra[:, :nv],
              "tau": states.effort}
    arrays.update({name: extra[:, nv + k] for k, (name, _) in enumerate(SCALAR_QUANTITIES)})
    return check_arrays(path, header, names, {name: arrays[name] for name in ARRAY_NAMES})


def link_placements(arm: Arm, q: np.ndarray) -> tuple[str, list[str], np.ndarray]:
    """(root link, the other links, their placements in the root's frame ``(N, links, 4, 4)``)
    from Pinocchio's frame placements at each row of ``q``; links are the URDF's
    (Pinocchio's BODY frames), the root the first of them."""
    import pinocchio as pin

    links = [f.name for f in arm.model.frames if f.type == pin.FrameType.BODY]
    root, others = links[0], links[1:]
    out = np.empty((len(q), len(others), 4, 4))
    for i, qi in enumerate(q):
        frames = arm.frame_placements(qi)
        inverse = np.linalg.inv(frames[root])
        for k, name in enumerate(others):
            out[i, k] = inverse @ frames[name]
    return root, others, out


def write_run(path: str | os.PathLike, header: dict[str, Any], arrays: dict[str, np.ndarray],
              joint_names: tuple[str, ...], arm: Arm) -> Path:
    """Write a run as one ``.mcap`` file (see the module's text), atomically; returns the path.

    ``arm`` gives the links' placements for ``/tf`` and the URDF for ``/robot_description``.

    Raises:
        DependencyError: rosbags is not installed.
        TrajectoryFileError: another suffix, a missing folder, a failed write.
    """
    import pinocchio as pin

    path = Path(path)
    if path.suffix.lower() != SUFFIX:
        raise _bad(path, f"a bag is written as a {SUFFIX} file")
    rb = rosbags()
    ts = _typestore()
    types = ts.types
    t = np.asarray(arrays["t"], dtype=float)
    stamps = np.rint(t * _NS).astype(np.int64)
    if np.any(np.diff(stamps) <= 0):
        raise _bad(path, "sample times closer than 1 ns cannot be told apart in a bag's stamps")
    names = list(joint_names)
    root, links, poses = link_placements(arm, np.asarray(arrays["q"]))
    header_type, time_type = types["std_msgs/msg/Header"], types["builtin_interfaces/msg/Time"]
    joint_state, string, multi = types[JOINT_STATE], types[STRING], types[MULTI_ARRAY]
    tf_message, transform_stamped = types[TF_MESSAGE], types["geometry_msgs/msg/TransformStamped"]
    transform, vector, quaternion = (types[f"geometry_msgs/msg/{n}"] for n in ("Transform", "Vector3", "Quaternion"))
    layout, dimension = types["std_msgs/msg/MultiArrayLayout"], types["std_msgs/msg/MultiArrayDimension"]
    labels = _sample_labels(tuple(names))
    extra = np.column_stack([np.asarray(arrays["a"], dtype=float),
                             *(np.asarray(arrays[name], dtype=float) for name, _ in SCALAR_QUANTITIES)])
    joint_arrays = {name: np.asarray(arrays[name], dtype=float) for name, _ in JOINT_QUANTITIES}

    def stamp(ns: int) -> Any:
        return time_type(sec=int(ns // _NS), nanosec=int(ns % _NS))

    with tempfile.TemporaryDirectory(prefix="twolink-bag-") as tmp:
        folder = Path(tmp) / "run"
        try:
            with rb.rosbag2.Writer(folder, version=8, storage_plugin=rb.rosbag2.StoragePlugin.MCAP) as writer:
                def connect(topic: str, msgtype: str) -> Any:
                    return writer.add_connection(topic, msgtype, typestore=ts)

                c_desc, c_head = connect(DESCRIPTION_TOPIC, STRING), connect(HEADER_TOPIC, STRING)
                c_js, c_tf, c_samples = connect(TOPIC, JOINT_STATE), connect(TF_TOPIC, TF_MESSAGE), \
                    connect(SAMPLES_TOPIC, MULTI_ARRAY)
                first = int(stamps[0])
                writer.write(c_desc, first, ts.serialize_cdr(string(data=arm.urdf), STRING))
                writer.write(c_head, first, ts.serialize_cdr(string(data=json.dumps(header)), STRING))
                sample_layout = layout(dim=[dimension(label=labels, size=extra.shape[1], stride=extra.shape[1])],
                                       data_offset=0)
                for i, ns in enumerate(stamps.tolist()):
                    head = header_type(stamp=stamp(ns), frame_id="")
                    msg = joint_state(header=head, name=names, position=joint_arrays["q"][i],
                                      velocity=joint_arrays["v"][i], effort=joint_arrays["tau"][i])
                    writer.write(c_js, ns, ts.serialize_cdr(msg, JOINT_STATE))
                    transforms = []
                    for k, link in enumerate(links):
                        m = poses[i, k]
                        quat = pin.Quaternion(m[:3, :3])
                        transforms.append(transform_stamped(
                            header=header_type(stamp=stamp(ns), frame_id=root), child_frame_id=link,
                            transform=transform(translation=vector(x=m[0, 3], y=m[1, 3], z=m[2, 3]),
                                                rotation=quaternion(x=quat.x, y=quat.y, z=quat.z, w=quat.w))))
                    writer.write(c_tf, ns, ts.serialize_cdr(tf_message(transforms=transforms), TF_MESSAGE))
                    writer.write(c_samples, ns, ts.serialize_cdr(multi(layout=sample_layout, data=extra[i]),
                                                                 MULTI_ARRAY))
        except (rb.rosbag2.WriterError, OSError) as err:
            raise _bad(path, f"cannot be written ({err})") from err
        storage = folder / f"{folder.name}{SUFFIX}"
        try:
            with open(storage, "rb") as src:
                atomic_write(path, lambda fh: shutil.copyfileobj(src, fh), binary=True)
        except FileNotFoundError as err:
            raise _bad(path, f"{err}") from err
        except OSError as err:
            raise _bad(path, f"cannot be written ({err.strerror or err})") from err
    return path
