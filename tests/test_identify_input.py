"""Identification refuses bad input with the library's errors, names what is wrong, and
reports what a motion does not excite or fix instead of fitting it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_pin import Spring, StateError, TwoLinkParameters, load_arm
from twolink_pin.errors import ExcitationWarning, IdentificationError
from twolink_pin.identify import Recording, identify

P = TwoLinkParameters.paper("printed")
NAMES = ("joint1", "joint2")


@pytest.fixture(scope="module")
def arm():
    return load_arm(P)


def test_too_few_samples():
    with pytest.raises(StateError, match="too few"):
        Recording(t=[0.0, 0.1], q=np.zeros((2, 2)), joint_names=NAMES)


def test_repeated_and_unsorted_times():
    with pytest.raises(StateError, match="repeated at sample 2"):
        Recording(t=[0.0, 0.1, 0.1, 0.2], q=np.zeros((4, 2)), joint_names=NAMES)
    with pytest.raises(StateError, match="not increasing at sample 2"):
        Recording(t=[0.0, 0.2, 0.1, 0.3], q=np.zeros((4, 2)), joint_names=NAMES)


def test_nan_in_the_log_names_joint_and_sample():
    q = np.zeros((5, 2))
    q[3, 1] = math.nan
    with pytest.raises(StateError, match=r"q\[joint2\] is not finite at sample 3"):
        Recording(t=np.arange(5.0), q=q, joint_names=NAMES)


def test_joint_count_mismatch(arm):
    rec = Recording(t=np.arange(50.0), q=np.zeros((50, 3)), joint_names=("a", "b", "c"))
    with pytest.raises(StateError, match="3 joint"):
        identify(arm, rec, known={"k1": 1.0})


def test_a_free_motion_without_a_known_quantity_is_refused(arm):
    rec = Recording(t=np.linspace(0, 1, 101), q=np.random.default_rng(0).normal(size=(101, 2)), joint_names=NAMES)
    with pytest.raises(IdentificationError, match="common factor"):
        identify(arm, rec)


def test_a_grouped_mass_does_not_fix_the_scale(arm):
    rec = Recording(t=np.linspace(0, 1, 101), q=np.random.default_rng(0).normal(size=(101, 2)), joint_names=NAMES)
    for name in ("m1", "m2"):
        with pytest.raises(IdentificationError, match=r"does not fix that factor.*k\[joint1\]"):
            identify(arm, rec, known={name: 1.0})


def test_an_unknown_parameter_name(arm):
    rec = Recording(t=np.linspace(0, 1, 101), q=np.zeros((101, 2)), joint_names=NAMES)
    with pytest.raises(IdentificationError, match="'zz9' is not a parameter"):
        identify(arm, rec, known={"zz9": 1.0})


def _held_joint2(true_arm):
    """A driven motion of the paper's arm with joint 2 held at 0.5 rad: its spring torque
    is then a constant, which cannot be told apart from the k q0 offset."""
    t = np.linspace(0.0, 5.0, 501)
    q = np.column_stack([0.8 * np.sin(2 * np.pi * 0.4 * t) + 0.3 * np.sin(2 * np.pi * 1.1 * t), np.full_like(t, 0.5)])
    v = np.column_stack([0.8 * 2 * np.pi * 0.4 * np.cos(2 * np.pi * 0.4 * t)
                         + 0.3 * 2 * np.pi * 1.1 * np.cos(2 * np.pi * 1.1 * t), np.zeros_like(t)])
    a = np.column_stack([-0.8 * (2 * np.pi * 0.4) ** 2 * np.sin(2 * np.pi * 0.4 * t)
                         - 0.3 * (2 * np.pi * 1.1) ** 2 * np.sin(2 * np.pi * 1.1 * t), np.zeros_like(t)])
    tau = np.array([true_arm.inverse_dynamics(q[i], v[i], a[i]) for i in range(len(t))])
    return Recording(t=t, q=q, joint_names=NAMES, tau=tau, v=v, a=a, source="joint2 held")


def test_a_spring_the_motion_does_not_excite_is_reported_not_fitted(arm):
    true_arm = load_arm(P, springs=[Spring(40.0, 0.3), Spring(15.0, -0.2)], damping=[0.2, 0.1])
    with pytest.warns(ExcitationWarning, match=r"does not excite .*k\[joint2\]"):
        result = identify(arm, _held_joint2(true_arm), inertia="source", derivatives="recorded")
    status = {e.name: e.status for e in result.estimates}
    assert status["k[joint2]"] == "not excited"
    assert status["k[joint1]"] == "identified"
    assert math.isnan(result.estimate("k[joint2]").std_error)
    assert result.rest_angles[1].status == "not excited"
    assert result.estimate("k[joint1]").value == pytest.approx(40.0, rel=1e-8)


def test_a_spring_holding_link_1_upright_is_flagged_as_weakly_excited(arm):
    # With q0 = pi/2 link 1 swings about the upright, where cos q1 ~ 0: its gravity
    # column nearly equals a combination of the spring's q1 and constant columns.
    from twolink_pin import simulate

    true_arm = load_arm(P, springs=[Spring(40.0, math.pi / 2), Spring(15.0, 0.0)], damping=[0.2, 0.1])
    run = simulate(true_arm, [math.pi / 3, math.pi / 4], [0.0, 0.0], 10.0, samples=1001)
    noisy = Recording.from_trajectory(run).with_noise(1e-4, 0)
    with pytest.warns(ExcitationWarning, match=r"hardly excites .*k\[joint1\]"):
        result = identify(arm, noisy, known={"mx2": 0.5})
    assert result.estimate("k[joint1]").status == "weak"
    assert result.estimate("k[joint2]").status == "identified"
