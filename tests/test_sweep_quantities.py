"""The step observer (flip times, peak velocities) and the energy drift, against exact
answers on synthetic motions and against SciPy event location on real ones."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

from twolink_pin import TwoLinkParameters, load_arm
from twolink_pin.reference import closed_form
from twolink_pin.simulation.batch import simulate_batch
from twolink_pin.sweep import StepObserver, energy_drift, grid_study
from twolink_pin.sweep.compute import compute_points


def _drive(observer: StepObserver, times: np.ndarray, q_of_t, rows: slice) -> None:
    for t in times[1:]:
        observer(float(t), q_of_t(t), np.zeros_like(q_of_t(t)), rows)


def test_linear_motion_flips_at_the_exact_crossing_times():
    # link 1 turns at w1 from q1 = 0 (crosses pi/2 at pi/(2 w1)); link 2 is held at
    # absolute angle -pi/2 by q2 = -pi/2 - q1, so it never flips; a third motion turns
    # backwards from q1 = 0 and crosses pi/2 - 2 pi = -3 pi/2 at t = 3 pi / (2 w).
    w = 1.3
    q0 = np.array([[0.0, -math.pi / 2], [0.0, 0.0]])
    times = np.linspace(0.0, 4.0, 401)
    observer = StepObserver(q0, np.zeros_like(q0))

    def q_of_t(t):
        return np.array([[w * t, -math.pi / 2 - w * t], [-w * t, 0.0]])

    _drive(observer, times, q_of_t, slice(0, 2))
    assert observer.flip_time[0, 0] == pytest.approx(math.pi / (2 * w), abs=1e-12)
    assert math.isnan(observer.flip_time[0, 1])
    assert observer.flip_time[1, 0] == pytest.approx(3 * math.pi / (2 * w), abs=1e-12)
    assert observer.flip_time[1, 1] == pytest.approx(3 * math.pi / (2 * w), abs=1e-12)  # theta2 = q1


def test_touching_the_top_and_falling_back_is_not_a_flip():
    q0 = np.array([[0.0, 0.0]])
    times = np.linspace(0.0, 2.0, 201)
    peak = math.pi / 2 - 1e-6
    observer = StepObserver(q0, np.zeros_like(q0))
    _drive(observer, times, lambda t: np.array([[peak * math.sin(math.pi * t / 2.0), 0.0]]), slice(0, 1))
    assert np.all(np.isnan(observer.flip_time))


def test_only_the_first_flip_is_kept_and_rows_are_independent():
    q0 = np.zeros((4, 2))
    times = np.linspace(0.0, 10.0, 1001)
    rates = np.array([1.0, 2.0, 3.0, 0.0])
    observer = StepObserver(q0, np.zeros_like(q0))
    for t in times[1:]:  # two chunks of rows, as simulate_batch may call it
        q = np.stack([rates * t, np.zeros(4)], axis=1)
        observer(float(t), q[:2], np.zeros((2, 2)), slice(0, 2))
        observer(float(t), q[2:], np.zeros((2, 2)), slice(2, 4))
    np.testing.assert_allclose(observer.flip_time[:3, 0], (math.pi / 2) / rates[:3], atol=1e-12)
    assert math.isnan(observer.flip_time[3, 0])


def _event_flip_times(p: TwoLinkParameters, q0, t_final: float) -> np.ndarray:
    """First flip of each link by SciPy event location on the closed form (independent)."""

    def rhs(t, x):
        return np.concatenate([x[2:], closed_form.forward_dynamics(p, x[:2], x[2:])])

    def link(i):
        def event(t, x):
            theta = x[0] if i == 0 else x[0] + x[1]
            return math.sin((theta - math.pi / 2) / 2)
        return event

    events = [link(0), link(1)]
    sol = scipy.integrate.solve_ivp(rhs, (0.0, t_final), [*q0, 0.0, 0.0], method="DOP853", rtol=1e-11,
                                    atol=1e-11, events=events)
    return np.array([te[0] if te.size else np.nan for te in sol.t_events])


def test_flip_times_agree_with_scipy_event_location():
    p = TwoLinkParameters.paper("printed")
    arm = load_arm(p)
    study = grid_study(arm, ["q1=0.2,0.6,2.6", "q2=-0.4,0.0,0.4"], t_final=3.0, dt=1e-3, keep=["flip_time"])
    values = study.space.values(study.region((0, 0)))
    out = compute_points(study, values, 9)["flip_time"]
    flipped = 0
    for i in range(9):
        expected = _event_flip_times(p, (values["q1"][i], values["q2"][i]), 3.0)
        np.testing.assert_array_equal(np.isnan(out[i]), np.isnan(expected))
        ok = ~np.isnan(expected)
        np.testing.assert_allclose(out[i][ok], expected[ok], atol=2e-5)
        flipped += int(ok.sum())
    assert flipped >= 3  # the check is not vacuous


def test_peak_velocity_is_the_max_over_every_step():
    arm = load_arm(TwoLinkParameters.paper("printed"))
    q0 = np.array([[0.3, 1.0], [-1.0, 2.0]])
    v0 = np.array([[0.5, 0.0], [0.0, -3.0]])
    observer = StepObserver(q0, v0, flips=False)
    simulate_batch(arm, q0, v0, 2.0, dt=0.01, samples=2, observe=observer, progress=False)
    every = simulate_batch(arm, q0, v0, 2.0, dt=0.01, samples=201, progress=False)
    np.testing.assert_array_equal(observer.peak_velocity, np.abs(every.v).max(axis=0))


def test_energy_drift_is_the_largest_departure_from_the_initial_energy():
    p = TwoLinkParameters.paper("printed")
    arm = load_arm(p)
    study = grid_study(arm, ["q1=0.2,1.0"], t_final=2.0, dt=0.02, keep=["energy_drift", "final_state"], samples=11,
                       q0=[0.0, 0.7])
    values = study.space.values(study.region((0,)))
    out = compute_points(study, values, 2)
    traj = simulate_batch(arm, np.array([[0.2, 0.7], [1.0, 0.7]]), np.zeros((2, 2)), 2.0, dt=0.02, samples=11,
                          progress=False)
    e = closed_form.energy(p, traj.q, traj.v).total
    np.testing.assert_allclose(out["energy_drift"], np.abs(e - e[0]).max(axis=0), rtol=1e-9, atol=1e-12)
    assert np.all(out["energy_drift"] > 0) and np.all(out["energy_drift"] < 1e-2)  # rk4 at 20 ms: small, not zero
    np.testing.assert_array_equal(energy_drift(np.array([[1.0, 2.0], [1.5, 1.0], [0.0, 2.5]])), [1.0, 1.0])
