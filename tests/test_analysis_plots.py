"""A grid of poses is drawn over its two angles, not against a pose index."""

from __future__ import annotations

import numpy as np

from twolink_pin import TwoLinkParameters, load_arm
from twolink_pin.analysis import pose_grid, poses, torque_profile
from twolink_pin.analysis.plots import grid_axes, plot_torques


def test_a_pose_grid_is_recognised_by_its_axes() -> None:
    grid = pose_grid([(0.0, np.pi), (-1.0, 1.0)], [4, 3])
    a, b = grid_axes(np.asarray(grid.q))
    np.testing.assert_array_equal(a, np.linspace(0.0, np.pi, 4))
    np.testing.assert_array_equal(b, np.linspace(-1.0, 1.0, 3))
    assert grid_axes(np.asarray(grid.q)[::-1]) is None  # not in the grid's order
    assert grid_axes(np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 1.0]])) is None  # a list of poses
    assert grid_axes(np.zeros((4, 3))) is None  # three joints


def test_a_pose_grid_is_drawn_as_maps(tmp_path) -> None:
    arm = load_arm(TwoLinkParameters.paper())
    grid = pose_grid([(0.0, np.pi), (-1.0, 1.0)], [5, 4])
    path = plot_torques([torque_profile(arm, grid)], tmp_path / "maps.png", arm.joint_names, "maps")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    listed = poses([[0.0, 0.0], [1.0, 0.5], [2.0, 1.0]])
    assert plot_torques([torque_profile(arm, listed)], tmp_path / "lines.png", arm.joint_names, "lines").exists()
