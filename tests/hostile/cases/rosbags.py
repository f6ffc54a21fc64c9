"""Hostile ROS 2 bags (issue 25): each written in the case through rosbags' own writer
(tests/ros_bags.py) and then put together wrong, or cut, or given another message type.

Without rosbags installed one case stands for them all: reading a bag names the ``ros`` extra."""

from __future__ import annotations

import importlib.util
import struct
from pathlib import Path

import numpy as np

from tests.hostile.corpus import CliCall, Refused, case
from twolink_pin.errors import DependencyError, StateError, TrajectoryFileError

NAMES = ["joint1", "joint2"]


def _recording(path: Path, **kwargs):  # noqa: ANN202
    from twolink_pin.identify import Recording

    return lambda: Recording.load(path, **kwargs)


def _bag(tmp: Path, name: str = "robot", n: int = 20, **kwargs) -> Path:
    from tests.ros_bags import EPOCH_NS, write_joint_states

    t = np.arange(n) * 1e-2
    args = {"stamps_ns": EPOCH_NS + np.rint(t * 1e9).astype(np.int64), "position": np.column_stack([t, -t]),
            **kwargs}
    return write_joint_states(tmp / name, args.pop("stamps_ns"), NAMES, args.pop("position"), **args)


if importlib.util.find_spec("rosbags") is None:
    @case("ros/without-rosbags", 22, Refused(DependencyError, ("twolink-pin[ros]",)))
    def _without(tmp: Path):  # noqa: ANN202
        (tmp / "robot.mcap").write_bytes(b"\x89MCAP0\r\n")
        return _recording(tmp / "robot.mcap")
else:
    @case("ros/no-such-topic", 22, Refused(TrajectoryFileError, ("robot", "no topic /joint_states", "/arm/js")))
    def _no_topic(tmp: Path):  # noqa: ANN202
        return _recording(_bag(tmp, topic="/arm/js"))

    @case("ros/other-message-type", 22, Refused(TrajectoryFileError, ("robot", "/joint_states", "std_msgs/msg/String")))
    def _other_type(tmp: Path):  # noqa: ANN202
        return _recording(_bag(tmp, msgtype="std_msgs/msg/String"))

    @case("ros/arrays-of-unequal-length", 22, Refused(TrajectoryFileError, ("robot", "/joint_states", "message 7",
                                                                              "unequal length")))
    def _ragged(tmp: Path):  # noqa: ANN202
        rows = [np.array([0.1, 0.2])] * 7 + [np.array([0.1, 0.2, 0.3])] + [np.array([0.1, 0.2])] * 12
        return _recording(_bag(tmp, position=rows))

    @case("ros/stamps-go-back", 22, Refused(TrajectoryFileError, ("robot", "/joint_states", "stamps go back")))
    def _back(tmp: Path):  # noqa: ANN202
        from tests.ros_bags import EPOCH_NS

        received = EPOCH_NS + np.arange(20) * 10_000_000
        stamps = received.copy()
        stamps[9] -= 50_000_000
        return _recording(_bag(tmp, stamps_ns=stamps, received_ns=received))

    @case("ros/nan-position", 22, Refused(StateError, ("robot", "q[joint2]", "not finite")))
    def _nan(tmp: Path):  # noqa: ANN202
        rows = np.zeros((20, 2))
        rows[4, 1] = np.nan
        return _recording(_bag(tmp, position=rows))

    @case("ros/truncated-mcap", 22, Refused(TrajectoryFileError, ("cut.mcap", "truncated")))
    def _truncated(tmp: Path):  # noqa: ANN202
        from tests.ros_bags import mcap_file

        data = mcap_file(_bag(tmp)).read_bytes()
        (tmp / "cut.mcap").write_bytes(data[: len(data) * 2 // 3])
        return _recording(tmp / "cut.mcap")

    @case("ros/record-length-past-the-end", 22, Refused(TrajectoryFileError, ("long.mcap", "past the end")))
    def _length(tmp: Path):  # noqa: ANN202
        from tests.ros_bags import mcap_file

        data = bytearray(mcap_file(_bag(tmp)).read_bytes())
        data[9:17] = struct.pack("<Q", 8535856707940741231)  # the first record's length (rosbags would allocate it)
        (tmp / "long.mcap").write_bytes(bytes(data))
        return _recording(tmp / "long.mcap")

    @case("ros/not-mcap", 22, Refused(TrajectoryFileError, ("text.mcap", "not an MCAP file")))
    def _not_mcap(tmp: Path):  # noqa: ANN202
        (tmp / "text.mcap").write_text("t [s],q[joint1] [rad]\n0,0\n")
        return _recording(tmp / "text.mcap")

    @case("ros/zstd-bomb-chunk", 22, Refused(TrajectoryFileError, ("bomb.mcap", "decompression bomb")))
    def _bomb(tmp: Path):  # noqa: ANN202
        from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore

        ts = get_typestore(Stores.ROS2_HUMBLE)
        writer = Writer(tmp / "bomb", version=8, storage_plugin=StoragePlugin.MCAP)
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        with writer:
            conn = writer.add_connection("/joint_states", "std_msgs/msg/String", typestore=ts)
            message = ts.types["std_msgs/msg/String"](data="0" * (8 << 20))  # 8 MiB packing to a few hundred bytes
            writer.write(conn, 1, ts.serialize_cdr(message, "std_msgs/msg/String"))
        return _recording(tmp / "bomb")

    @case("ros/declares-too-many-messages", 22, Refused(TrajectoryFileError, ("robot", "declares 20 messages",
                                                                                "max_messages=")))
    def _many(tmp: Path):  # noqa: ANN202
        return _recording(_bag(tmp), max_messages=10)

    @case("ros/missing-joint-cli", 22)
    def _missing_joint_cli(tmp: Path):  # noqa: ANN202
        from tests.ros_bags import EPOCH_NS, write_joint_states

        t = np.arange(20) * 1e-2
        write_joint_states(tmp / "robot", EPOCH_NS + np.rint(t * 1e9).astype(np.int64), ["joint1", "elbow"],
                           np.column_stack([t, -t]))
        return CliCall(("identify", "paper", "robot", "--free", "--known", "mx2=0.5", "--out", "x.urdf"),
                       ("robot", "/joint_states", "no joint joint2"))
