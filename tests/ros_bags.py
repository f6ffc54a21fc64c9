"""Bags written the way a robot's driver and ``ros2 bag record`` write them, through
rosbags' own writer (not the project's), for the tests and the hostile corpus."""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: A robot's clock: stamps from 2025-12-17 in ns since the epoch (float seconds there would lose 0.2 us).
EPOCH_NS = 1_766_000_000_000_000_000


def write_joint_states(path: Path, stamps_ns, names, position, velocity=None, effort=None, *,
                       topic: str = "/joint_states", storage: str = "mcap", received_ns=None,
                       msgtype: str = "sensor_msgs/msg/JointState", zstd: bool = False) -> Path:
    """A rosbag2 folder at ``path`` with one JointState message per row (``names`` a list
    per message or one list for all; ``velocity``/``effort`` None for empty arrays).
    ``zstd`` compresses the MCAP chunks. Returns the folder (its storage file is
    ``path / (path.name + '.mcap')`` for MCAP)."""
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    types = ts.types
    joint_state, header, time = (types[n] for n in ("sensor_msgs/msg/JointState", "std_msgs/msg/Header",
                                                    "builtin_interfaces/msg/Time"))
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    n = len(stamps_ns)
    per_message = names if names and isinstance(names[0], (list, tuple)) else [names] * n
    empty = np.zeros(0)
    writer = Writer(path, version=8, storage_plugin=plugin)
    if zstd:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    with writer:
        conn = writer.add_connection(topic, msgtype, typestore=ts)
        for i in range(n):
            ns = int(stamps_ns[i])
            if msgtype == "sensor_msgs/msg/JointState":
                msg = joint_state(
                    header=header(stamp=time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=""),
                    name=list(per_message[i]), position=np.ascontiguousarray(position[i], dtype=float),
                    velocity=empty if velocity is None else np.ascontiguousarray(velocity[i], dtype=float),
                    effort=empty if effort is None else np.ascontiguousarray(effort[i], dtype=float))
            else:  # another message type on the topic
                msg = types[msgtype](data=f"sample {i}")
            recv = ns if received_ns is None else int(received_ns[i])
            writer.write(conn, recv, ts.serialize_cdr(msg, msgtype))
    return path


def mcap_file(folder: Path) -> Path:
    """The storage file of an MCAP bag folder written by :func:`write_joint_states`."""
    return folder / f"{folder.name}.mcap"


def driver_order(q: np.ndarray, joint_names, extra: str = "gripper_finger_joint"):
    """Names, positions, velocities-or-efforts as a driver publishes them: the arm's joints
    in reverse order and one extra joint (a gripper at 0.01 m) first."""
    names = [extra, *reversed(joint_names)]
    rows = np.column_stack([np.full(len(q), 0.01), q[:, ::-1]])
    return names, rows
