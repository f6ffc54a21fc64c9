"""Excitation motions stay within the joint limits and bounds, and condition the
identification better than where the optimisation starts."""

from __future__ import annotations

import numpy as np
import pytest

from twolink_pin import TwoLinkParameters, load_arm
from twolink_pin.identify import excitation_motion


@pytest.fixture(scope="module")
def ur5():
    return load_arm("erd:ur5")


def test_the_motion_is_a_consistent_sum_of_sinusoids(ur5):
    motion = excitation_motion(ur5, 4.0, trials=1, iterations=5, samples=4001)
    dt = motion.t[1] - motion.t[0]
    # velocities and accelerations are the derivatives of the angles (central differences)
    np.testing.assert_allclose(np.gradient(motion.q, dt, axis=0)[1:-1], motion.v[1:-1], atol=1e-4)
    np.testing.assert_allclose(np.gradient(motion.v, dt, axis=0)[1:-1], motion.a[1:-1], atol=1e-3)
    np.testing.assert_allclose(motion.q[0], motion.q[-1], atol=1e-12)  # one period


def test_the_motion_respects_the_amplitude_and_the_velocity_limits(ur5):
    motion = excitation_motion(ur5, 3.0, amplitude=0.5, trials=2, iterations=40)
    assert np.all(np.abs(motion.q - motion.centre) <= 0.5 + 1e-12)
    assert np.all(np.abs(motion.v) <= ur5.model.velocityLimit + 1e-12)
    assert np.all(motion.q >= ur5.model.lowerPositionLimit) and np.all(motion.q <= ur5.model.upperPositionLimit)


def test_optimising_lowers_the_condition_number():
    arm = load_arm(TwoLinkParameters.paper("printed"))
    start = excitation_motion(arm, 4.0, trials=1, iterations=1, seed=3)
    optimised = excitation_motion(arm, 4.0, trials=1, iterations=300, seed=3)
    assert optimised.condition_number < 0.7 * start.condition_number
