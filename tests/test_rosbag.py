"""ROS 2 bags in and out (twolink_pin.simulation.rosbag_io): a robot driver's JointState log read by
name and identified, a run written as MCAP and read back, and the bad bags refused.

Bags are written here through rosbags' own writer (tests/ros_bags.py), and the written
runs are read here through rosbags' own reader, so neither direction is tested against
the project's code alone."""

from __future__ import annotations

import sys
import warnings

import numpy as np
import pytest

pytest.importorskip("rosbags")

from tests.ros_bags import EPOCH_NS, driver_order, mcap_file, write_joint_states  # noqa: E402
from twolink_pin import Spring, Trajectory, TwoLinkParameters, load_arm, simulate  # noqa: E402
from twolink_pin.cli import main  # noqa: E402
from twolink_pin.errors import DependencyError, RecordingWarning, StateError, TrajectoryFileError  # noqa: E402
from twolink_pin.identify import Recording, excitation_motion, identify  # noqa: E402
from twolink_pin.reference import closed_form as cf  # noqa: E402

NAMES = ("joint1", "joint2")


def _stamps(t) -> np.ndarray:
    return EPOCH_NS + np.rint(np.asarray(t) * 1e9).astype(np.int64)


@pytest.fixture(scope="module")
def true_arm():
    return load_arm(TwoLinkParameters.paper(), springs={"joint1": Spring(40.0, 0.3), "joint2": Spring(15.0, -0.2)},
                    damping={"joint1": 0.2, "joint2": 0.1})


@pytest.fixture(scope="module")
def driven(true_arm):
    """A driven excitation of the springy arm, 6 s at 250 Hz, with its motor torques."""
    return excitation_motion(true_arm, 6.0, samples=1501, trials=1, iterations=30).recording(true_arm)


@pytest.fixture(scope="module")
def driver_bag(driven, tmp_path_factory):
    """The driven motion as a robot driver publishes it: stamped on the robot's clock, the
    joints in the driver's order with a gripper joint first, position, velocity and effort."""
    names, q = driver_order(driven.q, NAMES)
    _, v = driver_order(driven.v, NAMES)
    _, tau = driver_order(driven.tau, NAMES)
    return write_joint_states(tmp_path_factory.mktemp("bags") / "robot", _stamps(driven.t), names, q, v, tau)


def _load(path, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        recording = Recording.load(path, **kwargs)
    return recording, [str(w.message) for w in caught if issubclass(w.category, RecordingWarning)]


# ---------------------------------------------------------------------- in
@pytest.mark.parametrize("form", ["folder", "mcap file"])
def test_a_driver_bag_is_read_by_joint_name_with_the_extra_joint_named(driver_bag, driven, form):
    path = driver_bag if form == "folder" else mcap_file(driver_bag)
    rec, notes = _load(path, joints=NAMES)
    assert rec.joint_names == NAMES
    np.testing.assert_array_equal(rec.q, driven.q)  # the columns put back in the arm's order, bit for bit
    np.testing.assert_array_equal(rec.tau, driven.tau)
    assert np.max(np.abs(rec.t - driven.t)) <= 0.5e-9  # stamps are whole nanoseconds
    assert rec.v is None and rec.a is None  # a JointState has no acceleration: the filter derives both
    assert notes == [f"{path} topic /joint_states: joint(s) gripper_finger_joint ignored (not asked for: joint1, "
                     "joint2 are read)"]


def test_joints_default_to_the_first_message_in_its_order(driver_bag):
    rec, _ = _load(driver_bag)
    assert rec.joint_names == ("gripper_finger_joint", "joint2", "joint1")


def test_identification_from_the_bag_equals_identification_from_the_same_samples_as_npz(tmp_path, capsys):
    npz = tmp_path / "run.npz"
    assert main(["simulate", "paper", "--spring", "joint1=40:0.3", "--spring", "joint2=15:-0.2", "--damping",
                 "joint1=0.2", "--damping", "joint2=0.1", "--samples", "1001", "--out", str(npz)]) == 0
    run = Trajectory.load(npz)
    names, q = driver_order(run.q, NAMES)
    bag = write_joint_states(tmp_path / "robot", _stamps(run.t), names, q, effort=driver_order(run.tau, NAMES)[1])
    from_npz = Recording.load(npz)
    from_bag, _ = _load(bag, joints=NAMES)
    assert np.array_equal(from_bag.q, from_npz.q)
    assert np.max(np.abs(from_bag.t - from_npz.t)) <= 0.5e-9
    source = load_arm(TwoLinkParameters.paper())
    a = identify(source, from_npz, known={"mx2": 0.5})
    b = identify(source, from_bag, known={"mx2": 0.5})
    # The only difference is the times' rounding to whole nanoseconds (a relative 1e-16 in the sample rate).
    assert [e.name for e in b.estimates] == [e.name for e in a.estimates]
    np.testing.assert_allclose([e.value for e in b.estimates], [e.value for e in a.estimates], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose([e.std_error for e in b.estimates], [e.std_error for e in a.estimates], rtol=1e-8)
    assert a.estimate("k[joint1]").value == pytest.approx(40, rel=1e-2)  # the filter's bias at 100 Hz


def test_a_driver_bag_identifies_from_the_cli(driver_bag, tmp_path, capsys):
    out = tmp_path / "identified.urdf"
    assert main(["identify", "paper", str(driver_bag), "--no-lyapunov", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert f"identified from {driver_bag} topic /joint_states" in text
    assert "warning: " in text and "gripper_finger_joint ignored" in text
    arm = load_arm(out)
    assert arm.stiffness.tolist() == pytest.approx([40.0, 15.0], rel=1e-5)
    assert arm.rest_angles.tolist() == pytest.approx([0.3, -0.2], abs=1e-5)
    assert arm.damping.tolist() == pytest.approx([0.2, 0.1], rel=1e-4)


def test_a_driver_bag_as_a_trajectory_keeps_the_energy_ledger(driver_bag, true_arm):
    """Filtered velocities, the model's energies and the trapezoidal work of the recorded
    torques balance (a conservation law the samples know nothing of)."""
    rec, _ = _load(driver_bag, joints=NAMES)
    run = rec.as_trajectory(true_arm)
    assert run.metadata.method == "recorded" and run.metadata.has_torque
    assert "velocities and accelerations from a Savitzky-Golay" in run.message
    assert run.energy_drift() < 1e-4
    broken = rec.as_trajectory(true_arm.replace(damping={"joint1": 0.0}))
    assert broken.energy_drift() > 100 * run.energy_drift()  # the ledger sees a damping that is not there


def test_view_plays_a_driver_bag_with_its_arm(driver_bag, tmp_path, capsys):
    page = tmp_path / "robot.html"
    assert main(["view", str(driver_bag), "--source", "paper", "--html", str(page)]) == 0
    assert page.stat().st_size > 0 and "1501 samples" in capsys.readouterr().out
    assert main(["view", str(driver_bag), "--html", str(page)]) == 1
    assert "a robot's bag carries no arm; give the one it recorded with --source" in capsys.readouterr().err


def _sine(t):
    return np.column_stack([0.4 * np.sin(2 * np.pi * 0.7 * t), 0.3 * np.cos(2 * np.pi * 1.1 * t)])


def test_dropped_messages_and_jitter_are_resampled_to_the_median_period_and_said(tmp_path):
    rng = np.random.default_rng(4)
    t = np.arange(2001) * 2e-3 + rng.uniform(-20e-6, 20e-6, 2001)  # 500 Hz with +-20 us jitter
    t[0] = 0.0
    keep = np.ones(t.size, dtype=bool)
    keep[[100, 500, 501, 502, 1400]] = False  # five dropped messages, three in a row
    t = t[keep]
    stamps = _stamps(t)
    bag = write_joint_states(tmp_path / "robot", stamps, list(NAMES), _sine((stamps - EPOCH_NS) / 1e9))
    rec, notes = _load(bag)
    period = float(np.median(np.diff((stamps - EPOCH_NS) / 1e9)))
    assert len(notes) == 1
    assert f"resampled to the median period {period * 1e3:.6g} ms ({1 / period:.6g} Hz) by cubic-spline" in notes[0]
    assert "1996 samples -> 2000" in notes[0] and "about 5 missing sample(s) filled" in notes[0]
    steps = np.diff(rec.t)
    assert np.max(np.abs(steps - period)) < 1e-12 and period == pytest.approx(2e-3, rel=1e-3)
    # against the signal itself at the new times (the spline's error over a 4-sample gap)
    assert np.max(np.abs(rec.q - _sine(rec.t))) < 1e-6
    assert rec.source.endswith("(resampled)")


def test_a_gap_too_long_to_fill_is_refused_naming_it(tmp_path):
    t = np.concatenate([np.arange(100) * 2e-3, 0.3 + np.arange(100) * 2e-3])
    bag = write_joint_states(tmp_path / "robot", _stamps(t), list(NAMES), _sine(t))
    with pytest.raises(StateError, match=r"topic /joint_states: no sample for 0.102 s after t = 0.198 s \(51.0 "
                                         r"median periods"):
        Recording.load(bag)


def test_repeated_messages_are_dropped_and_counted(tmp_path):
    t = np.arange(50) * 1e-2
    rows = np.concatenate([np.arange(50), [20, 30]])
    order = np.argsort(rows, kind="stable")
    stamps, q = _stamps(t)[rows[order]], _sine(t)[rows[order]]
    rec, notes = _load(write_joint_states(tmp_path / "robot", stamps, list(NAMES), q))
    assert len(rec) == 50 and notes == [f"{tmp_path / 'robot'} topic /joint_states: 2 message(s) repeating the "
                                        "previous one (same stamp and values) dropped"]


def test_unstamped_messages_take_the_receive_time_and_say_so(tmp_path):
    t = np.arange(30) * 1e-2
    bag = write_joint_states(tmp_path / "robot", np.zeros(30, dtype=np.int64), list(NAMES), _sine(t),
                             received_ns=_stamps(t))
    rec, notes = _load(bag)
    assert np.max(np.abs(rec.t - t)) <= 0.5e-9
    assert notes == [f"{bag} topic /joint_states: times from the bag's receive time (every header.stamp is zero)"]


def test_names_reordered_between_messages_and_sqlite3_storage(tmp_path):
    t = np.arange(20) * 1e-2
    q = _sine(t)
    names = [list(NAMES) if i % 2 else list(reversed(NAMES)) for i in range(20)]
    rows = [q[i] if i % 2 else q[i, ::-1] for i in range(20)]
    bag = write_joint_states(tmp_path / "robot", _stamps(t), names, rows, storage="sqlite3")
    rec, notes = _load(bag, joints=NAMES)
    np.testing.assert_array_equal(rec.q, q)
    assert notes == []


# ---------------------------------------------------------------------- bad bags
def _bag(tmp_path, **kwargs):
    t = np.arange(10) * 1e-2
    args = {"stamps_ns": _stamps(t), "names": list(NAMES), "position": _sine(t), **kwargs}
    return write_joint_states(tmp_path / "robot", args.pop("stamps_ns"), args.pop("names"), args.pop("position"),
                              **args)


def test_a_bag_without_the_topic_names_bag_topic_and_what_it_holds(tmp_path):
    bag = _bag(tmp_path, topic="/arm/joint_states")
    with pytest.raises(TrajectoryFileError, match=r"robot: no topic /joint_states in the bag \(it holds "
                                                  r"/arm/joint_states \(sensor_msgs/msg/JointState\); --topic"):
        Recording.load(bag)
    assert len(Recording.load(bag, topic="/arm/joint_states")) == 10


def test_another_message_type_on_the_topic(tmp_path):
    bag = _bag(tmp_path, msgtype="std_msgs/msg/String")
    with pytest.raises(TrajectoryFileError, match="topic /joint_states carries std_msgs/msg/String, expected "
                                                  "sensor_msgs/msg/JointState"):
        Recording.load(bag)


def test_arrays_of_unequal_length(tmp_path):
    rows = [np.array([0.1, 0.2])] * 9 + [np.array([0.1])]
    with pytest.raises(TrajectoryFileError, match="topic /joint_states: message 9 has 2 names but 1 position values"):
        Recording.load(_bag(tmp_path, position=rows))
    with pytest.raises(TrajectoryFileError, match="message 0 has 2 names but 3 effort values"):
        Recording.load(_bag(tmp_path / "b", effort=np.ones((10, 3))))


def test_a_missing_joint_names_it_and_the_message(tmp_path):
    with pytest.raises(TrajectoryFileError, match="topic /joint_states: message 0 has no joint elbow "):
        Recording.load(_bag(tmp_path), joints=("joint1", "elbow"))


def test_stamps_going_back_and_a_repeated_stamp_with_other_values(tmp_path):
    received = _stamps(np.arange(10) * 1e-2)  # the bag's order: as received
    stamps = received.copy()
    stamps[6] = stamps[4]
    with pytest.raises(TrajectoryFileError, match="topic /joint_states: stamps go back at message 6"):
        Recording.load(_bag(tmp_path, stamps_ns=stamps, received_ns=received))
    stamps = received.copy()
    stamps[5] = stamps[4]
    with pytest.raises(TrajectoryFileError, match="messages 4 and 5 have the same stamp .* but different values"):
        Recording.load(_bag(tmp_path / "b", stamps_ns=stamps, received_ns=received))


def test_effort_in_some_messages_only(tmp_path):
    bag = write_joint_states(tmp_path / "robot", _stamps(np.arange(4) * 0.1), list(NAMES), np.zeros((4, 2)),
                             effort=[np.ones(2), np.ones(2), np.zeros(0), np.ones(2)])
    with pytest.raises(TrajectoryFileError, match="effort is recorded in some messages but not others "
                                                  r"\(message 2 lacks it"):
        Recording.load(bag)


@pytest.mark.parametrize("cut", ["truncated", "corrupt", "empty"])
def test_a_truncated_or_corrupt_mcap_file(tmp_path, cut):
    data = mcap_file(_bag(tmp_path)).read_bytes()
    bad = tmp_path / "bad.mcap"
    if cut == "truncated":
        bad.write_bytes(data[: len(data) // 2])
    elif cut == "corrupt":
        middle = len(data) // 2
        bad.write_bytes(data[:middle] + bytes(range(256)) * 4 + data[middle + 1024:])
    else:
        bad.write_bytes(b"")
    with pytest.raises(TrajectoryFileError, match=r"bad\.mcap: "):
        Recording.load(bad)
    with pytest.raises(TrajectoryFileError, match=r"bad\.mcap: "):
        Trajectory.load(bad)


def test_bounded_reading_refuses_a_bag_over_its_limits(tmp_path):
    bag = _bag(tmp_path)
    with pytest.raises(TrajectoryFileError, match="declares 10 messages, over the limit of 5 "
                                                  r"\(max_messages= raises it\)"):
        Recording.load(bag, max_messages=5)
    with pytest.raises(TrajectoryFileError, match=r"bytes, over the limit of 100 bytes \(max_bytes= raises it\)"):
        Recording.load(bag, max_bytes=100)


def test_zstd_chunks_are_read_and_count_decompressed_against_the_limit(tmp_path):
    t = np.arange(2000) * 1e-3
    bag = write_joint_states(tmp_path / "robot", _stamps(t), list(NAMES), _sine(t), zstd=True)
    assert np.array_equal(Recording.load(bag).q, _sine(t))
    packed = mcap_file(bag).stat().st_size
    with pytest.raises(TrajectoryFileError, match=r"robot\.mcap: the chunk at byte \d+ decompresses to \d+ bytes, over "
                                                  "what is left of the limit"):
        Recording.load(bag, max_bytes=packed * 2)


def test_not_a_bag(tmp_path):
    with pytest.raises(TrajectoryFileError, match="no such bag"):
        Recording.load(tmp_path / "missing.mcap")
    (tmp_path / "folder").mkdir()
    (tmp_path / "folder" / "metadata.yaml").write_text("rosbag2_bagfile_information: 3\n")
    with pytest.raises(TrajectoryFileError, match="folder: is not a readable ROS 2 bag"):
        Recording.load(tmp_path / "folder")


def test_without_rosbags_the_error_names_the_extra(monkeypatch):
    from twolink_pin.simulation import rosbag_io

    for name in [m for m in sys.modules if m == "rosbags" or m.startswith("rosbags.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "rosbags", None)  # import rosbags now raises ImportError
    with pytest.raises(DependencyError, match=r"pip install 'twolink-pin\[ros\]'") as info:
        rosbag_io.rosbags()
    assert info.value.extra == "ros"


# ---------------------------------------------------------------------- out
@pytest.fixture(scope="module")
def paper_run():
    arm = load_arm(TwoLinkParameters.paper(), springs={"joint1": Spring(40.0, 0.3)})
    return arm, simulate(arm, [0.3, 0.2], [0.0, 0.0], 1.0, samples=101,
                         torque=lambda t, q, v: np.array([np.sin(3 * t), 0.2]))


def test_a_run_round_trips_through_mcap(paper_run, tmp_path):
    _, run = paper_run
    back = Trajectory.load(run.save(tmp_path / "run.mcap"))
    assert np.max(np.abs(back.t - run.t)) <= 0.5e-9
    for name, values in run.arrays().items():
        if name != "t":
            np.testing.assert_allclose(back.arrays()[name], values, rtol=0, atol=1e-12, err_msg=name)
    assert back.metadata == run.metadata
    assert (back.success, back.message, back.nfev) == (run.success, run.message, run.nfev)
    assert back.arm().joint_names == NAMES
    rec = Recording.load(tmp_path / "run.mcap")  # a run's bag reads with its exact derivatives
    assert rec.v is not None and np.array_equal(rec.tau, run.tau)


def test_the_bag_holds_joint_states_and_tf_a_viewer_plays(paper_run, tmp_path):
    """Read with rosbags' own reader: JointState at every sample with effort = motor torque,
    and the links' TF poses equal to the closed-form planar kinematics."""
    from rosbags.highlevel import AnyReader

    arm, run = paper_run
    path = run.save(tmp_path / "run.mcap")
    p = arm.parameters
    with AnyReader([path]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        assert topics["/joint_states"] == "sensor_msgs/msg/JointState"
        assert topics["/tf"] == "tf2_msgs/msg/TFMessage"
        assert topics["/robot_description"] == "std_msgs/msg/String"
        states, tfs = [], []
        for conn, stamp, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/joint_states":
                states.append((stamp, msg))
            elif conn.topic == "/tf":
                tfs.append(msg)
            elif conn.topic == "/robot_description":
                assert msg.data == arm.urdf
    assert len(states) == len(tfs) == len(run)
    for i in (0, 37, 100):
        stamp, js = states[i]
        assert js.name == list(NAMES) and stamp == round(run.t[i] * 1e9)
        assert js.header.stamp.sec * 10**9 + js.header.stamp.nanosec == stamp
        np.testing.assert_array_equal(js.effort, run.tau[i])
        frames = {t.child_frame_id: t for t in tfs[i].transforms}
        assert {t.header.frame_id for t in tfs[i].transforms} == {"base_link"}
        points = cf.joint_positions(p, run.q[i])  # (x, z) of joint 1, joint 2, tip
        for link, point in zip(("link1", "link2", "tip"), points):
            tr = frames[link].transform.translation
            assert (tr.x, tr.z) == pytest.approx(tuple(point), abs=1e-12) and tr.y == pytest.approx(0, abs=1e-12)
        r = frames["link2"].transform.rotation  # link 2's x axis points from joint 2 to the tip
        x_axis = (1 - 2 * (r.y**2 + r.z**2), 2 * (r.x * r.y + r.w * r.z), 2 * (r.x * r.z - r.w * r.y))
        along = (points[2] - points[1]) / p.l2
        assert x_axis == pytest.approx((along[0], 0.0, along[1]), abs=1e-12)


def test_simulate_and_control_write_mcap_from_the_cli(tmp_path, capsys):
    out = tmp_path / "run.mcap"
    assert main(["simulate", "paper", "--t-final", "0.5", "--samples", "51", "--out", str(out)]) == 0
    assert len(Trajectory.load(out)) == 51
    ctrl = tmp_path / "pd.mcap"
    assert main(["control", "paper", "--controller", "pd", "--t-final", "0.5", "--out", str(ctrl)]) == 0
    assert Trajectory.load(ctrl).metadata.has_torque
    assert list(tmp_path.iterdir()) and not [p for p in tmp_path.iterdir() if "partial" in p.name]


def test_optimal_writes_mcap_from_the_cli(tmp_path, capsys):
    pytest.importorskip("crocoddyl")
    out = tmp_path / "move.mcap"
    assert main(["optimal", "paper", "--task", "move:0,0:1,-0.5:1", "--springs", "none,designed", "--knots", "25",
                 "--max-iterations", "60", "--out", str(out)]) == 0
    run = Trajectory.load(out)
    assert run.metadata.extra["optimal"]["label"] == "designed"  # nested metadata comes back
    np.testing.assert_allclose(run.q[-1], [1.0, -0.5], atol=1e-3)


def test_a_robot_log_is_no_run(driver_bag):
    with pytest.raises(TrajectoryFileError, match=r"0 messages on /twolink/trajectory, not the one header of a run"):
        Trajectory.load(driver_bag)


def test_a_wrong_out_suffix_lists_mcap(tmp_path, capsys):
    assert main(["simulate", "paper", "--out", str(tmp_path / "run.bag")]) == 1
    assert "expected a .npz, .csv or .mcap file name" in capsys.readouterr().err
