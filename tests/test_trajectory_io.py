"""Trajectory files: exact round trips, refusals of corrupt, pickled and foreign files,
atomic writes, the summary table and the arm rebuilt from metadata."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from twolink_pin import Spring, Trajectory, TrajectoryFileError, TwoLinkParameters, load_arm, simulate
from twolink_pin.errors import OutputPathError
from twolink_pin.reproduce.shipped import paper_urdf, shipped_urdf_path

FIELDS = ("t", "q", "v", "a", "tau", "dissipated", "input_work")


@pytest.fixture(scope="module")
def driven() -> Trajectory:
    """A run where every column is non-trivial: springs, rest angles, damping and a torque."""
    arm = load_arm(TwoLinkParameters.paper("slender-rod"), springs=[Spring(8.0, 0.4), Spring(3.0, -0.2)],
                   damping=[0.2, 0.05])
    return simulate(arm, (math.pi / 3, math.pi / 4), (0.1, -0.3), 1.5, samples=151,
                    torque=lambda t, q, v: np.array([np.sin(3 * t), 0.25 * np.cos(t)]))


def assert_identical(a: Trajectory, b: Trajectory) -> None:
    for name in FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    for x, y in zip(a.energy, b.energy):
        assert np.array_equal(x, y)
    assert (a.success, a.message, a.nfev) == (b.success, b.message, b.nfev)
    assert a.metadata == b.metadata


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_round_trip_keeps_every_number_exactly(driven, tmp_path, suffix):
    path = tmp_path / f"run{suffix}"
    driven.save(path)
    assert_identical(driven, Trajectory.load(path))
    assert_identical(driven, Trajectory.load(path, arm=driven.arm()))
    assert sorted(os.listdir(tmp_path)) == [path.name]  # no temporary file left behind


def test_csv_header_names_every_column_with_its_unit(driven, tmp_path):
    path = tmp_path / "run.csv"
    driven.save(path)
    lines = path.read_text().splitlines()
    assert lines[0] == "# twolink-pin trajectory 1"
    meta = json.loads(lines[1].removeprefix("# metadata: "))
    assert meta["metadata"]["joint_names"] == ["joint1", "joint2"]
    header = lines[2].split(",")
    assert header[:3] == ["t [s]", "q[joint1] [rad]", "q[joint2] [rad]"]
    for column in ("v[joint1] [rad/s]", "a[joint2] [rad/s^2]", "tau[joint1] [N m]", "total [J]", "dissipated [J]"):
        assert column in header
    assert len(lines) == 3 + len(driven)


def test_npz_metadata_is_a_json_string_array(driven, tmp_path):
    path = tmp_path / "run.npz"
    driven.save(path)
    with np.load(path, allow_pickle=False) as data:
        assert data["metadata"].dtype.kind == "U"
        assert json.loads(str(data["metadata"][0]))["metadata"]["stiffness"] == [8.0, 3.0]


def test_arm_rebuilt_from_metadata_replays_the_run(driven):
    arm = driven.arm()
    assert arm.stiffness.tolist() == [8.0, 3.0] and arm.rest_angles.tolist() == [0.4, -0.2]
    assert arm.damping.tolist() == [0.2, 0.05] and arm.gravity == 9.8
    again = simulate(arm, driven.q[0], driven.v[0], 1.5, samples=151,
                     torque=lambda t, q, v: np.array([np.sin(3 * t), 0.25 * np.cos(t)]))
    assert np.allclose(again.q, driven.q, rtol=0, atol=1e-12)


def test_arm_from_a_urdf_file_keeps_its_source_and_springs(tmp_path):
    path = shipped_urdf_path("twolink_springs.urdf")
    arm = load_arm(path, damping=[0.1, 0.0], gravity=9.8)
    tr = simulate(arm, (1.0, 0.5), (0, 0), 0.2, samples=5)
    tr.save(tmp_path / "r.npz")
    rebuilt = Trajectory.load(tmp_path / "r.npz").arm()
    assert rebuilt.source == str(path) and rebuilt.package_dirs == arm.package_dirs
    assert rebuilt.stiffness.tolist() == arm.stiffness.tolist() and rebuilt.damping.tolist() == [0.1, 0.0]
    # When the file is gone, the stored URDF text still rebuilds the same arm.
    moved = tmp_path / "copy.urdf"
    moved.write_text(path.read_text())
    tr2 = simulate(load_arm(moved), (1.0, 0.5), (0, 0), 0.2, samples=5)
    moved.unlink()
    assert tr2.arm().stiffness.tolist() == arm.stiffness.tolist()


def test_summary_lists_every_quantity_with_units(driven):
    text = driven.summary()
    for label in ("q[joint1] [rad]", "v[joint2] [rad/s]", "a[joint1] [rad/s^2]", "tau[joint2] [N m]",
                  "kinetic [J]", "gravity [J]", "spring [J]", "total [J]", "dissipated [J]", "input_work [J]"):
        assert label in text
    row = next(line for line in text.splitlines() if line.startswith("q[joint2] [rad]"))
    numbers = [float(x) for x in row.split()[2:]]
    q2 = driven.q[:, 1]
    assert numbers == pytest.approx([q2.min(), q2.max(), q2[0], q2[-1]], rel=1e-5)
    assert "energy drift=" in text and "success=True" in text


def test_corrupt_npz_is_refused(driven, tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"this is not a zip archive")
    with pytest.raises(TrajectoryFileError, match=r"bad\.npz: is not a readable \.npz archive"):
        Trajectory.load(bad)
    good = tmp_path / "good.npz"
    driven.save(good)
    truncated = tmp_path / "cut.npz"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(TrajectoryFileError, match=r"cut\.npz: is not a readable \.npz archive"):
        Trajectory.load(truncated)


def test_npz_with_a_pickled_object_is_refused(driven, tmp_path):
    good = tmp_path / "good.npz"
    driven.save(good)
    with np.load(good) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["q"] = np.array([{"evil": "pickle"}], dtype=object)
    path = tmp_path / "pickled.npz"
    np.savez(path, **arrays)
    with pytest.raises(TrajectoryFileError, match="holds a pickled object; refused"):
        Trajectory.load(path)


def test_npz_missing_arrays_or_bad_shapes_are_refused(driven, tmp_path):
    good = tmp_path / "good.npz"
    driven.save(good)
    with np.load(good) as data:
        arrays = {k: data[k] for k in data.files}
    del arrays["tau"]
    np.savez(tmp_path / "missing.npz", **arrays)
    with pytest.raises(TrajectoryFileError, match="the archive lacks tau"):
        Trajectory.load(tmp_path / "missing.npz")
    with np.load(good) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["v"] = arrays["v"][:, :1]
    np.savez(tmp_path / "shape.npz", **arrays)
    with pytest.raises(TrajectoryFileError, match=r"'v' has shape \(151, 1\), expected \(151, 2\)"):
        Trajectory.load(tmp_path / "shape.npz")


def test_corrupt_csv_is_refused(driven, tmp_path):
    path = tmp_path / "run.csv"
    driven.save(path)
    lines = path.read_text().splitlines()
    cases = {
        "header.csv": (["t,q"] + lines[1:], "not a twolink-pin trajectory CSV"),
        "meta.csv": ([lines[0], "# metadata: {broken"] + lines[2:], "metadata is not valid JSON"),
        "row.csv": (lines[:5] + [",".join(["abc"] + lines[5].split(",")[1:])] + lines[6:],
                    "data row 3 holds a non-number"),
        "short.csv": (lines[:5] + ["0.1,0.2"] + lines[6:], "data row 3 has 2 fields"),
    }
    for name, (content, match) in cases.items():
        (tmp_path / name).write_text("\n".join(content) + "\n")
        with pytest.raises(TrajectoryFileError, match=match):
            Trajectory.load(tmp_path / name)


def test_a_file_of_another_arm_is_refused(driven, tmp_path):
    path = tmp_path / "run.npz"
    driven.save(path)
    ur5 = load_arm("erd:ur5")
    with pytest.raises(TrajectoryFileError,
                       match=r"recorded on an arm with 2 joints \(joint1, joint2\), but the arm has 6"):
        Trajectory.load(path, arm=ur5)
    renamed = load_arm(paper_urdf().replace('"joint1"', '"shoulder"'))
    with pytest.raises(TrajectoryFileError,
                       match="recorded on joints joint1, joint2, but the arm's joints are shoulder, joint2"):
        Trajectory.load(path, arm=renamed)


def test_missing_file_and_unknown_suffix_are_refused(driven, tmp_path):
    with pytest.raises(TrajectoryFileError, match="nothere.npz: no such file"):
        Trajectory.load(tmp_path / "nothere.npz")
    with pytest.raises(TrajectoryFileError, match=r"unknown trajectory format '\.txt'"):
        driven.save(tmp_path / "run.txt")
    with pytest.raises(OutputPathError, match="does not exist"):
        driven.save(tmp_path / "no" / "run.npz")


def test_an_interrupted_save_leaves_the_old_file_and_no_temporary(driven, tmp_path, monkeypatch):
    path = tmp_path / "run.npz"
    driven.save(path)
    before = path.read_bytes()

    def exploding_savez(fh, **arrays):
        fh.write(b"PK\x03\x04 partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez", exploding_savez)
    with pytest.raises(KeyboardInterrupt):
        driven.save(path)
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["run.npz"]
