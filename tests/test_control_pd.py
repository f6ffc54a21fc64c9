"""Joint PD with gravity and spring compensation: the hold its gains predict, the sag
without the spring term, saturation, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from twolink_pin import ParameterError, SimulationError, Spring, StateError, TwoLinkParameters, load_arm, simulate
from twolink_pin.control import Controller, JointPD, run_controller

Q_REF = np.array([0.4, 0.9])


@pytest.fixture(scope="module")
def arm():
    return load_arm(TwoLinkParameters.paper("printed"), springs=[Spring(40.0, math.pi / 2), Spring(15.0, 0.0)],
                    damping=[0.2, 0.1])


def test_full_compensation_holds_the_pose_and_the_error_follows_the_gains_linear_model(arm):
    pd = JointPD(arm, Q_REF, kp=[120.0, 60.0], kd=[30.0, 12.0])
    e0 = np.array([0.01, -0.02])
    run = simulate(arm, Q_REF - e0, [0.0, 0.0], 1.5, samples=7, torque=pd, rtol=1e-11, atol=1e-13)
    a = pd.error_dynamics()
    for t, q, v in zip(run.t, run.q, run.v):
        predicted = scipy.linalg.expm(a * t) @ np.concatenate([e0, [0.0, 0.0]])
        # nonlinear terms are O(|e|^2): 1e-4 rad^2 against errors of 1e-2 rad
        np.testing.assert_allclose(Q_REF - q, predicted[:2], atol=2e-4 * np.linalg.norm(e0) / 0.02)
    late = simulate(arm, Q_REF - e0, [0.0, 0.0], 12.0, samples=2, torque=pd)
    assert np.max(np.abs(late.q[-1] - Q_REF)) < 1e-9  # the compensated pose is an exact equilibrium


def test_without_the_spring_term_the_arm_sags_by_k_over_kp(arm):
    kp = np.array([400.0, 300.0])
    pd = JointPD(arm, Q_REF, kp=kp, kd=[40.0, 20.0], compensate="gravity")
    run = simulate(arm, Q_REF, [0.0, 0.0], 15.0, samples=2, torque=pd)
    sag = Q_REF - run.q[-1]
    k = arm.stiffness
    wind_up = Q_REF - arm.rest_angles
    np.testing.assert_allclose(sag, k * wind_up / (kp + k), rtol=1e-7)  # (Kp + K)^-1 K (q_ref - q0), exact
    np.testing.assert_allclose(sag, pd.predicted_sag(), rtol=1e-7)
    assert np.all(np.abs(sag - k / kp * wind_up) < (k / kp) ** 2 * np.abs(wind_up) * 1.01)  # ~K/Kp to second order
    full = JointPD(arm, Q_REF, kp=kp, kd=[40.0, 20.0])
    assert np.all(full.predicted_sag() == 0.0)


def test_a_step_beyond_the_torque_limit_is_reported_and_the_torque_clipped(arm):
    hold = arm.gravity_torque(Q_REF) - arm.spring_torque(Q_REF)
    limit = np.abs(hold) + 3.0
    pd = JointPD(arm, Q_REF, kp=200.0, kd=30.0, torque_limit=limit)
    start = Q_REF - 0.3 * np.sign(hold)  # the PD term adds to the holding torque: |law| = |hold| + 60 N m at t = 0
    run, report = run_controller(arm, pd, start, None, 4.0, samples=401, max_step=0.01)
    assert np.all(np.abs(run.tau) <= limit + 1e-12)
    assert report.saturation is not None and report.saturation.hit
    assert report.saturation.first_time[0] == 0.0 and np.all(report.saturation.demanded_peak > limit)
    assert "hit on joint joint1" in report.table()
    assert report.error_final.max() < 1e-3  # still settles once inside the limit
    small, quiet = run_controller(arm, JointPD(arm, Q_REF, kp=200.0, kd=30.0, torque_limit=limit), Q_REF - 1e-3,
                                  None, 1.0, samples=51)
    assert quiet.saturation is not None and not quiet.saturation.hit and "never reached" in quiet.table()


def test_the_report_work_matches_the_runs_ledger(arm):
    run, report = run_controller(arm, JointPD(arm, Q_REF, kp=100.0, kd=20.0), Q_REF - 0.2, None, 3.0, samples=3001)
    assert report.net_work_sampled == pytest.approx(report.net_work, rel=1e-4, abs=1e-6)
    assert np.all(report.absolute_work >= np.abs(report.positive_work)) and np.all(report.positive_work >= 0)


class _NaNController(Controller):
    name = "nan"

    def target(self, t):
        return Q_REF

    def law_batch(self, t, q, v):
        return np.full_like(q, math.nan)


def test_a_controller_returning_nan_stops_the_run_with_the_librarys_error(arm):
    with pytest.raises(SimulationError, match="nan returned a non-finite torque") as info:
        simulate(arm, Q_REF, [0.0, 0.0], 1.0, torque=_NaNController(arm))
    assert info.value.quantity == "tau"


@pytest.mark.parametrize("kwargs, name, text", [
    ({"kp": -5.0}, "kp", "-5.0"), ({"kp": [1.0, 2.0, 3.0]}, "kp", "2 entries"),
    ({"kd": [[1.0, 2.0], [0.0, 1.0]]}, "kd", "symmetric"), ({"kd": -0.1}, "kd", "-0.1"),
    ({"kp": "stiff"}, "kp", "stiff"),
    ({"compensate": "springs"}, "compensate", "springs"),
    ({"torque_limit": -1.0}, "torque_limit", "-1.0"), ({"torque_limit": 0.1}, "torque_limit", "infeasible"),
])
def test_bad_pd_input_gets_a_parameter_error_naming_the_value(arm, kwargs, name, text):
    args = {"kp": 100.0, "kd": 10.0, **kwargs}
    with pytest.raises(ParameterError) as info:
        JointPD(arm, Q_REF, **args)
    assert info.value.name == name and text in str(info.value)


def test_a_reference_of_the_wrong_shape_is_a_state_error(arm):
    with pytest.raises(StateError, match="q_ref"):
        JointPD(arm, [0.1, 0.2, 0.3], kp=1.0, kd=1.0)
