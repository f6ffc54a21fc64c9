"""Motions and torque profiles: against the closed form, finite differences and energy balance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_pin import StateError, TwoLinkParameters, load_arm
from twolink_pin.analysis import (
    compare_torques,
    from_trajectory,
    pose_grid,
    quintic,
    sinusoid,
    torque_profile,
)
from twolink_pin.analysis.torques import positive_part_integral
from twolink_pin.reference import closed_form as cf
from twolink_pin.reproduce.shipped import PAPER_SPRINGS
from twolink_pin.simulation.motion import simulate

PAPER = TwoLinkParameters.paper("printed")


def _fd(x, t):
    return np.gradient(x, t, axis=0, edge_order=2)


@pytest.mark.parametrize("make", [
    lambda: quintic([0.2, -0.5], [1.4, 0.9], 1.5, samples=3001),
    lambda: sinusoid([0.5, 0.0], [0.4, 0.8], [0.7, 1.1], 2.0, phase=[0.0, 1.0], samples=3001),
])
def test_motion_derivatives_match_finite_differences(make):
    m = make()
    # second-order differences on 3001 samples: error ~ h^2 |q'''| / 6 ~ 2e-5 rad/s
    np.testing.assert_allclose(m.v, _fd(m.q, m.t), atol=1e-4)
    np.testing.assert_allclose(m.a, _fd(m.v, m.t), atol=1e-3)
    assert m.weights.sum() == pytest.approx(1.0)


def test_quintic_is_rest_to_rest():
    m = quintic([0.2, -0.5], [1.4, 0.9], 1.5)
    np.testing.assert_allclose(m.q[[0, -1]], [[0.2, -0.5], [1.4, 0.9]], atol=1e-15)
    np.testing.assert_allclose(m.v[[0, -1]], 0.0, atol=1e-15)
    np.testing.assert_allclose(m.a[[0, -1]], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.max(np.abs(m.v), axis=0), 1.875 * np.array([1.2, 1.4]) / 1.5, rtol=1e-4)


def test_torques_match_closed_form_inverse_dynamics():
    arm = load_arm(PAPER, springs=PAPER_SPRINGS, damping=[0.3, 0.1])
    m = sinusoid([0.5, 0.0], [0.4, 0.8], [0.7, 1.1], 2.0)
    comp = compare_torques(arm, m)
    k = np.array([s.stiffness for s in PAPER_SPRINGS])
    q0 = np.array([s.rest_angle for s in PAPER_SPRINGS])
    tau = cf.inverse_dynamics(PAPER, m.q, m.v, m.a, stiffness=k, rest_angle=q0, damping=[0.3, 0.1])
    tau_free = cf.inverse_dynamics(PAPER, m.q, m.v, m.a, damping=[0.3, 0.1])
    np.testing.assert_allclose(comp.with_springs.tau, tau, atol=1e-10)
    np.testing.assert_allclose(comp.without_springs.tau, tau_free, atol=1e-10)
    np.testing.assert_allclose(comp.with_springs.peak, np.max(np.abs(tau), axis=0))
    rms = np.sqrt(np.trapezoid(tau**2, m.t, axis=0) / 2.0)
    np.testing.assert_allclose(comp.with_springs.rms, rms, rtol=1e-12)


@pytest.mark.parametrize("springs", [None, PAPER_SPRINGS])
def test_net_work_equals_the_change_of_mechanical_energy(springs):
    # No damping: int tau . v dt = E(T) - E(0) (kinetic + gravity + spring), exactly in the limit.
    arm = load_arm(PAPER, springs=springs)
    m = quintic([math.pi / 3, math.pi / 4], [-0.4, 1.2], 1.2, samples=4001)
    prof = torque_profile(arm, m)
    e0, e1 = arm.energy(m.q[0], m.v[0]).total, arm.energy(m.q[-1], m.v[-1]).total
    assert prof.net_work.sum() == pytest.approx(e1 - e0, abs=1e-5)
    assert np.all(prof.positive_work >= prof.net_work - 1e-12)
    np.testing.assert_allclose(prof.positive_work - (prof.absolute_work - prof.positive_work), prof.net_work,
                               atol=1e-10)


def test_damping_work_is_spent_by_the_motors():
    arm = load_arm(PAPER, damping=[0.5, 0.5])
    m = sinusoid([0.0, 0.0], [0.3, 0.3], 1.0, 3.0, samples=6001)  # whole periods: E(T) = E(0)
    prof = torque_profile(arm, m)
    # whole periods of the same frequency: E(T) = E(0), so the net work is what damping took out
    dissipated = 0.5 * np.trapezoid(m.v**2, m.t, axis=0)
    np.testing.assert_allclose(prof.net_work, dissipated, atol=1e-6)
    assert np.all(dissipated > 0.1)


def test_positive_part_integral_of_a_piecewise_linear_function():
    rng = np.random.default_rng(0)
    t = np.sort(rng.uniform(0, 3, 40))
    p = rng.normal(size=(40, 2))
    fine = np.linspace(t[0], t[-1], 2_000_001)
    dense = np.column_stack([np.interp(fine, t, p[:, j]) for j in range(2)])
    np.testing.assert_allclose(positive_part_integral(p, t), np.trapezoid(np.maximum(dense, 0), fine, axis=0),
                               atol=1e-6)


def test_a_free_recorded_motion_needs_no_torque():
    arm = load_arm(PAPER, springs=PAPER_SPRINGS)
    run = simulate(arm, [1.0, 0.5], [0.0, 0.0], 2.0, samples=201)
    prof = torque_profile(arm, from_trajectory(run))
    assert np.max(np.abs(prof.tau)) < 1e-9


def test_poses_do_no_work_and_cost_their_holding_torque():
    arm = load_arm(PAPER, springs=PAPER_SPRINGS)
    m = pose_grid([(0.0, math.pi), (-1.0, 1.0)], [5, 3])
    assert len(m) == 15 and not m.timed
    prof = torque_profile(arm, m, springs=False)
    g = cf.gravity_torque(PAPER, m.q)
    np.testing.assert_allclose(prof.rms, np.sqrt(np.mean(g**2, axis=0)), rtol=1e-12)
    np.testing.assert_array_equal(prof.positive_work, 0.0)


def test_a_motion_with_the_wrong_joint_count_is_refused():
    arm = load_arm(PAPER)
    m = quintic([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], 1.0)
    with pytest.raises(StateError, match=r"the motion has 3 joint\(s\) but the arm .* has 2 \(joint1, joint2\)"):
        torque_profile(arm, m)
    with pytest.raises(StateError, match=r"q_end must have shape \(2,\)"):
        quintic([0.0, 0.0], [1.0], 1.0)
    with pytest.raises(StateError, match="duration must be finite and > 0"):
        quintic([0.0, 0.0], [1.0, 1.0], -1.0)
    with pytest.raises(StateError, match="samples must be an integer >= 2"):
        sinusoid([0.0], [1.0], 1.0, 1.0, samples=1)
    with pytest.raises(StateError, match="pose grid range for joint 2 is empty"):
        pose_grid([(0.0, 1.0), (1.0, 0.0)], 3)
