"""Computed torque along a reference motion: the error decays at the PD rate exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_pin import ParameterError, Spring, StateError, TwoLinkParameters, load_arm, simulate
from twolink_pin.analysis import poses, quintic, sinusoid
from twolink_pin.control import ComputedTorque, Reference, run_controller


@pytest.fixture(scope="module")
def arm():
    return load_arm(TwoLinkParameters.paper("slender-rod"), springs=[Spring(40.0, math.pi / 2), Spring(15.0, -0.2)],
                    damping=[0.3, 0.1])


def test_the_reference_reproduces_a_quintic_between_its_samples():
    coarse, fine = quintic([0.0, 0.5], [1.0, -1.0], 2.0, samples=9), quintic([0.0, 0.5], [1.0, -1.0], 2.0, samples=801)
    ref = Reference(coarse)
    for i in (37, 201, 555):
        q, v, a = ref(float(fine.t[i]))
        np.testing.assert_allclose(q, fine.q[i], atol=1e-13)
        np.testing.assert_allclose(v, fine.v[i], atol=1e-12)
        np.testing.assert_allclose(a, fine.a[i], atol=1e-10)


def test_tracking_error_decays_at_the_critically_damped_pd_rate(arm):
    w = 6.0  # [rad/s]
    motion = sinusoid([0.3, 0.6], [0.4, 0.5], [0.5, 0.8], 3.0, samples=601)
    ct = ComputedTorque(arm, motion, kp=w**2, kd=2 * w)
    assert np.allclose(ct.error_eigenvalues(), -w)
    e0, de0 = np.array([0.05, -0.08]), np.array([0.0, 0.0])
    q_ref0, v_ref0, _ = ct.reference(0.0)
    run = simulate(arm, q_ref0 - e0, v_ref0 * 0.0 + (v_ref0 - de0), 3.0, samples=31, torque=ct, rtol=1e-11,
                   atol=1e-13)
    for t, q in zip(run.t, run.q):
        e = ct.reference(float(t))[0] - q
        expected = (e0 + (de0 + w * e0) * t) * math.exp(-w * t)  # e'' + 2w e' + w^2 e = 0
        # the reference's quintic Hermite is C2 but its third derivative jumps: errors of 1e-6 rad
        np.testing.assert_allclose(e, expected, atol=1e-6)


def test_a_quintic_move_is_tracked_to_the_integrators_accuracy(arm):
    motion = quintic([-0.5, 0.2], [1.0, 1.2], 1.5)
    run, report = run_controller(arm, ComputedTorque(arm, motion, kp=100.0, kd=20.0), motion.q[0], None, 2.0,
                                 samples=101)
    assert report.error_max.max() < 1e-7
    assert report.peak_torque.min() > 0.0 and report.rms_torque.min() > 0.0


def test_bad_computed_torque_input(arm):
    motion = quintic([0.0, 0.0], [1.0, 1.0], 1.0)
    with pytest.raises(ParameterError, match="kp"):
        ComputedTorque(arm, motion, kp=[0.0, 1.0], kd=1.0)
    with pytest.raises(StateError, match="timed motion"):
        ComputedTorque(arm, poses([[0.0, 0.0], [1.0, 1.0]]), kp=1.0, kd=1.0)
    with pytest.raises(StateError, match="joint"):
        ComputedTorque(arm, quintic([0.0], [1.0], 1.0), kp=1.0, kd=1.0)
    with pytest.raises(ParameterError, match="infeasible"):
        ComputedTorque(arm, motion, kp=1.0, kd=1.0, torque_limit=1e-3)
