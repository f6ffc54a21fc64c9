"""Public methods that the rest of the library does not call, each held against an
independent value (the closed form of docs/model.md §2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import twolink_pin
from twolink_pin import ParameterError, Spring, StateError, TwoLinkParameters, load_arm
from twolink_pin.reference import closed_form
from twolink_pin.reproduce.shipped import shipped_urdf_path
from twolink_pin.sweep.grid import PointList

P = TwoLinkParameters.paper("slender-rod")


@pytest.fixture(scope="module")
def arm():
    return load_arm(P, springs=[Spring(40.0, math.pi / 2), Spring(15.0, -0.2)], damping=[0.3, 0.1])


def test_passive_torque_is_spring_plus_damping(arm, rng):
    for _ in range(5):
        q, v = rng.normal(size=2) * 2, rng.normal(size=2) * 3
        expected = closed_form.spring_torque(q, [40.0, 15.0], [math.pi / 2, -0.2]) + closed_form.damping_torque(
            v, [0.3, 0.1])
        np.testing.assert_allclose(arm.passive_torque(q, v), expected, rtol=1e-14, atol=1e-14)


def test_nonlinear_effects_are_coriolis_plus_gravity_without_springs(arm, rng):
    for _ in range(5):
        q, v = rng.normal(size=2) * 2, rng.normal(size=2) * 3
        expected = closed_form.coriolis_vector(P, q, v) + closed_form.gravity_torque(P, q)
        np.testing.assert_allclose(arm.nonlinear_effects(q, v), expected, rtol=1e-12, atol=1e-12)


def test_tip_position_is_the_closed_form_tip_in_the_x_z_plane(arm, rng):
    for _ in range(5):
        q = rng.normal(size=2) * 2
        tip, base = arm.tip_position(q), arm.joint_positions(q)[0]
        x, z = closed_form.joint_positions(P, q)[2]
        np.testing.assert_allclose(tip - base, [x, 0.0, z], atol=1e-12)


def test_is_planar_two_link_is_what_the_model_is_not_where_it_came_from(arm):
    assert arm.is_planar_two_link
    assert load_arm(shipped_urdf_path("twolink.urdf")).is_planar_two_link
    assert load_arm(shipped_urdf_path("twolink.urdf")).parameters is None


def test_point_list_from_an_array():
    points = PointList.from_array(["q1", "q2"], np.array([[0.0, 1.0], [2.0, 3.0]]))
    assert points.shape == (2,) and points.table == ((0.0, 1.0), (2.0, 3.0))
    with pytest.raises(ParameterError, match="non-finite"):
        PointList.from_array(["q1", "q2"], [[0.0, math.nan]])


def test_public_names_are_exported():
    for name in twolink_pin.__all__:
        assert hasattr(twolink_pin, name), name
    assert "simulate" in twolink_pin.__all__


def test_fast_dynamics_still_name_bad_input(arm):
    good = np.array([0.3, 0.4])
    with pytest.raises(StateError, match=r"q has non-finite entries at joint\(s\) joint1"):
        arm.forward_dynamics(np.array([math.nan, 0.4]), good)
    with pytest.raises(StateError, match=r"v has non-finite entries at joint\(s\) joint2"):
        arm.forward_dynamics(good, np.array([0.0, math.inf]))
    with pytest.raises(StateError, match=r"tau has non-finite"):
        arm.forward_dynamics(good, good, np.array([math.nan, 0.0]))
    with pytest.raises(StateError, match=r"a has non-finite"):
        arm.inverse_dynamics(good, good, np.array([0.0, -math.inf]))
    with pytest.raises(StateError, match=r"shape \(2,\)"):
        arm.forward_dynamics(np.zeros(3), good)
    # other dtypes and lists are converted, and give the same numbers
    np.testing.assert_array_equal(arm.forward_dynamics([0, 1], [0, 0]), arm.forward_dynamics(np.array([0.0, 1.0]),
                                                                                            np.zeros(2)))
    np.testing.assert_allclose(arm.forward_dynamics(np.float32([0.3, 0.4]), good),
                               arm.forward_dynamics(np.float32([0.3, 0.4]).astype(float), good))


def test_results_are_independent_arrays(arm):
    a1 = arm.forward_dynamics(np.array([0.3, 0.4]), np.zeros(2))
    kept = a1.copy()
    arm.forward_dynamics(np.array([1.3, -0.4]), np.ones(2))
    np.testing.assert_array_equal(a1, kept)  # not a view of Pinocchio's data.ddq
    tau = arm.inverse_dynamics(np.zeros(2), np.zeros(2), a1)
    np.testing.assert_allclose(arm.forward_dynamics(np.zeros(2), np.zeros(2), tau), a1, atol=1e-10)
