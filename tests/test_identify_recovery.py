"""Identification recovers known parameters: exactly from noiseless samples with exact
derivatives (the paper's arm, free; a 6-joint UR5, driven), and within its standard
errors from noisy angles (coverage over seeds)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from twolink_pin import Spring, TwoLinkParameters, load_arm, simulate
from twolink_pin.identify import Recording, excitation_motion, identify

P = TwoLinkParameters.paper("printed")
SPRINGS = [Spring(40.0, 0.3), Spring(15.0, -0.2)]
DAMPING = [0.2, 0.1]


@pytest.fixture(scope="module")
def true_arm():
    return load_arm(P, springs=SPRINGS, damping=DAMPING)


@pytest.fixture(scope="module")
def source_arm():
    return load_arm(P)  # what the user starts from: no springs, no damping


@pytest.fixture(scope="module")
def free_run(true_arm):
    return simulate(true_arm, [math.pi / 3, math.pi / 4], [0.0, 0.0], 10.0, samples=2001)


def test_the_planar_base_parameters_are_the_textbook_ones(free_run, source_arm, true_arm):
    # Independent truth: for the planar 2R arm the motion sees Izz1 + l1^2 m2 and mx1 + l1 m2
    # (Izz about the joint: I + m lc^2), mx2 = m2 lc2 and Izz2 = I2 + m2 lc2^2.
    result = identify(source_arm, Recording.from_trajectory(free_run), known={"mx2": 0.5}, derivatives="recorded")
    by_name = {e.name: e.value for e in result.estimates}
    assert by_name["Izz[joint1] + m[joint2]"] == pytest.approx(P.I1 + P.m1 * P.lc1**2 + P.m2 * P.l1**2, rel=1e-8)
    assert by_name["mx[joint1] + m[joint2]"] == pytest.approx(P.m1 * P.lc1 + P.m2 * P.l1, rel=1e-8)
    assert by_name["Izz[joint2]"] == pytest.approx(P.I2 + P.m2 * P.lc2**2, rel=1e-8)


def test_noiseless_free_motion_with_exact_derivatives_recovers_everything(free_run, source_arm, true_arm):
    result = identify(source_arm, Recording.from_trajectory(free_run), known={"mx2": 0.5}, derivatives="recorded")
    truth = result.values_for(true_arm)
    values = np.array([e.value for e in result.estimates])
    np.testing.assert_allclose(values, truth, rtol=1e-8, atol=1e-8)
    for j, rest in enumerate(result.rest_angles):
        assert rest.value == pytest.approx(SPRINGS[j].rest_angle, abs=1e-8)
    np.testing.assert_allclose(result.stiffness, [40.0, 15.0], rtol=1e-8)
    np.testing.assert_allclose(result.damping, DAMPING, rtol=1e-8)


def test_the_identified_arm_carries_the_identified_values(free_run, source_arm):
    result = identify(source_arm, Recording.from_trajectory(free_run), known={"k1": 40.0}, derivatives="recorded")
    arm = result.arm()
    np.testing.assert_allclose(arm.stiffness, [40.0, 15.0], rtol=1e-8)
    np.testing.assert_allclose(arm.rest_angles, [0.3, -0.2], atol=1e-8)
    np.testing.assert_allclose(arm.damping, DAMPING, rtol=1e-8)
    q, v = np.array([0.4, -0.3]), np.array([1.0, 0.5])
    np.testing.assert_allclose(arm.forward_dynamics(q, v), load_arm(P, springs=SPRINGS, damping=DAMPING)
                               .forward_dynamics(q, v), rtol=1e-7)


def test_a_driven_ur5_on_an_excitation_motion_is_recovered_exactly_with_friction():
    springs = [Spring(k, q0) for k, q0 in zip([5, 8, 3, 1, 0.5, 0.2], [0.1, -0.2, 0.3, 0.0, 0.5, -0.4])]
    arm = load_arm("erd:ur5", springs=springs, damping=[0.5, 0.4, 0.3, 0.1, 0.1, 0.05])
    friction = np.array([1.0, 2.0, 1.5, 0.3, 0.2, 0.1])
    motion = excitation_motion(load_arm("erd:ur5"), 4.0, friction=True, trials=1, iterations=30, samples=201)
    model = load_arm("erd:ur5")  # (warns that the UR5's joint limits are not enforced)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a well-excited motion: no excitation warning
        result = identify(model, motion.recording(arm, coulomb=friction), friction=True, derivatives="recorded")
    assert all(e.status == "identified" for e in result.estimates)
    np.testing.assert_allclose([e.value for e in result.estimates], result.values_for(arm, coulomb=friction),
                               rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(result.coulomb, friction, rtol=1e-8)
    np.testing.assert_allclose([r.value for r in result.rest_angles], [s.rest_angle for s in springs], atol=1e-8)


SEEDS = 40
NOISE = 1e-4  # [rad]


def test_two_sigma_intervals_of_parameters_and_rest_angles_cover_the_truth(free_run, source_arm, true_arm):
    # 40 seeds x (11 parameters + 2 rest angles) = 520 intervals. Were they independent, the
    # count inside at p = 0.9545 would be binomial: mean 496, sd 4.8 (0.9 %), 3 sd =
    # [0.927, 0.982]; the band [0.91, 0.99] is a little wider for the correlation of one
    # seed's intervals.
    # It fails standard errors 20 % too small (p = 0.89) or 50 % too large (p = 0.995).
    rec = Recording.from_trajectory(free_run).without_derivatives()
    inside = []
    for seed in range(SEEDS):
        result = identify(source_arm, rec.with_noise(NOISE, seed), known={"mx2": 0.5})
        truth = result.values_for(true_arm)[:-1]
        est = np.array([e.value for e in result.estimates])[:-1]
        se = np.array([e.std_error for e in result.estimates])[:-1]
        rest = np.array([[r.value, r.std_error] for r in result.rest_angles])
        inside.append(np.concatenate([np.abs(est - truth) <= 2 * se,
                                      np.abs(rest[:, 0] - [s.rest_angle for s in SPRINGS]) <= 2 * rest[:, 1]]))
    share = float(np.mean(inside))
    assert 0.91 <= share <= 0.99, share


def test_standard_errors_hold_with_angle_and_torque_noise_together_in_both_modes():
    # Independent truth: the arm that made the log. A driven excitation log with angle noise 1e-4 rad
    # and torque noise 0.05 N m at once; the torque noise's variance used to be the residual's minus
    # what the angle noise explains, clipped at zero (k1 inside 2 SE in 62 % of seeds, SE(k1) varying
    # tenfold). 40 seeds per mode: at p = 0.9545 the share of one parameter inside is binomial with sd
    # 3.3 %, so >= 0.9 fails standard errors 25 % too small; the SE of k1 must not vary between seeds
    # of the same noise by more than its own sampling (a few %), and must match the spread of the estimates.
    from twolink_pin.identify.coverage import coverage, driven_log, truth_arm

    arm = truth_arm()
    log = driven_log(arm, duration=4.0, samples=801)
    for mode in ("source", "identify"):
        c = coverage(arm, log, mode, 1e-4, 0.05, seeds=SEEDS)
        assert c.share_k1 >= 0.9 and 0.9 <= c.share <= 0.995, (mode, c.share_k1, c.share)
        assert 0.6 <= c.rms_z <= 1.2, (mode, c.rms_z)
        assert c.se_k1.max() < 1.3 * c.se_k1.min(), (mode, c.se_k1.min(), c.se_k1.max())
        assert 0.7 <= np.std(c.k1, ddof=1) / np.mean(c.se_k1) <= 1.3, mode  # SE = the empirical spread
