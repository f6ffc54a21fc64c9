"""Free-motion physics behind the identification, and the validation of a held-out part."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_pin import Spring, TwoLinkParameters, load_arm, simulate
from twolink_pin.identify import Recording, identify, validate

P = TwoLinkParameters.paper("printed")


def test_scaling_every_parameter_alike_leaves_a_free_motion_unchanged():
    # Why a free motion needs one known quantity, whatever the gravity: twice the masses,
    # inertias, stiffness and damping give the same angles.
    arm = load_arm(P, springs=[Spring(40.0, 0.3), Spring(15.0, -0.2)], damping=[0.2, 0.1])
    double = load_arm(P.replace(m1=2 * P.m1, m2=2 * P.m2, I1=2 * P.I1, I2=2 * P.I2),
                      springs=[Spring(80.0, 0.3), Spring(30.0, -0.2)], damping=[0.4, 0.2])
    a = simulate(arm, [1.0, 0.5], [0.0, 0.0], 2.0, samples=201)
    b = simulate(double, [1.0, 0.5], [0.0, 0.0], 2.0, samples=201)
    np.testing.assert_allclose(a.q, b.q, atol=1e-8)


@pytest.fixture(scope="module")
def runs():
    arm = load_arm(P, springs=[Spring(40.0, 0.3), Spring(15.0, -0.2)], damping=[0.2, 0.1])
    rec = Recording.from_trajectory(simulate(arm, [math.pi / 3, math.pi / 4], [0.0, 0.0], 10.0, samples=1001))
    return arm, rec.split(0.3)


def test_the_identified_arm_predicts_the_held_out_part(runs):
    _, (fit, held_out) = runs
    identified = identify(load_arm(P), fit, known={"mx2": 0.5}, derivatives="recorded").arm()
    check = validate(identified, held_out, lyapunov=False)
    assert check.within_whole_part and check.rms_error < 1e-6
    assert check.t[0] == pytest.approx(held_out.t[0])


def test_a_wrong_arm_loses_the_prediction_and_says_when(runs):
    _, (_, held_out) = runs
    wrong = load_arm(P, springs=[Spring(30.0, 0.3), Spring(15.0, -0.2)], damping=[0.2, 0.1])
    check = validate(wrong, held_out, tolerance=0.05, lyapunov=False)
    assert not check.within_whole_part
    first = int(np.flatnonzero(check.error > 0.05)[0])
    assert check.horizon == pytest.approx(check.t[first] - check.t[0])
    assert "stays within 0.05 rad for" in check.describe()


def test_a_plain_csv_log_is_read_with_its_torques(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("# a hardware log\nt [s],q[joint1] [rad],q[joint2] [rad],tau[joint1] [N m],tau[joint2] [N m]\n"
                    "0.0,0.1,0.2,1.0,2.0\n0.01,0.11,0.21,1.5,2.5\n0.02,0.12,0.22,1.0,2.0\n")
    rec = Recording.load(path)
    assert rec.joint_names == ("joint1", "joint2") and rec.tau is not None and not rec.free
    np.testing.assert_allclose(rec.q[:, 1], [0.2, 0.21, 0.22])
