"""Equilibria and statics: against closed forms, sign-change scans and finite differences."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from twolink_pin import PhysicsWarning, StateError, TwoLinkParameters, load_arm
from twolink_pin.analysis import (
    classify,
    find_equilibria,
    holding_torque,
    potential_hessian,
    static_residual,
)
from twolink_pin.model.parameters import Spring
from twolink_pin.reference import closed_form as cf
from twolink_pin.reproduce.shipped import PAPER_SPRINGS

from .analysis_models import pendulum_urdf

PAPER = TwoLinkParameters.paper("printed")


def test_two_link_without_springs_finds_exactly_the_closed_form_equilibria():
    # G = 0  <=>  cos q1 = 0 and cos(q1 + q2) = 0  <=>  q1 = pi/2 + n pi, q2 = m pi.
    arm = load_arm(PAPER)
    box = [(-7.0, 7.0), (-6.5, 6.5)]
    found = find_equilibria(arm, box)
    q1s = [math.pi / 2 + n * math.pi for n in range(-3, 3) if -7 <= math.pi / 2 + n * math.pi <= 7]
    q2s = [m * math.pi for m in range(-3, 4) if -6.5 <= m * math.pi <= 6.5]
    expected = sorted(itertools.product(q1s, q2s))
    got = sorted(tuple(e.q) for e in found)
    assert len(got) == len(expected) == 4 * 5
    np.testing.assert_allclose(np.array(got), np.array(expected), atol=1e-9)
    for e in found:
        hanging = math.isclose(math.sin(e.q[0]), -1.0, abs_tol=1e-9) and math.isclose(math.cos(e.q[1]), 1.0,
                                                                                    abs_tol=1e-9)
        assert e.stable == hanging
        # closed-form Hessian of V = a sin q1 + b sin(q1 + q2)
        a = (PAPER.m1 * PAPER.lc1 + PAPER.m2 * PAPER.l1) * PAPER.g
        b = PAPER.m2 * PAPER.lc2 * PAPER.g
        s1, s12 = math.sin(e.q[0]), math.sin(e.q[0] + e.q[1])
        h = np.array([[-a * s1 - b * s12, -b * s12], [-b * s12, -b * s12]])
        np.testing.assert_allclose(e.hessian, h, atol=1e-9)
        assert e.index == int(np.sum(np.linalg.eigvalsh(h) < 0))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_equilibrium_balances_to_1e_10(seed):
    rng = np.random.default_rng(seed)
    springs = [Spring(float(rng.uniform(0, 30)), float(rng.uniform(-3, 3))) for _ in range(2)]
    arm = load_arm(PAPER.replace(I1=0.2, m2=1.7), springs=springs)
    tau = rng.uniform(-3, 3, 2)
    found = find_equilibria(arm, [(-5, 5), (-5, 5)], tau=tau)
    assert found
    for e in found:
        r = cf.gravity_torque(arm.parameters, e.q) + arm.stiffness * (e.q - arm.rest_angles) - tau
        assert np.max(np.abs(r)) <= 1e-10
        assert e.residual <= 1e-10


@pytest.mark.parametrize("k,q0", [(0.0, 0.0), (2.0, -1.2), (0.8, 3.0), (40.0, 0.5)])
def test_one_joint_equilibria_match_a_dense_sign_change_scan(k, q0):
    m, lc, g = 1.3, 0.4, 9.81
    arm = load_arm(pendulum_urdf(m=m, lc=lc, k=k, q0=q0))
    lo, hi = -9.0, 9.0
    found = find_equilibria(arm, [(lo, hi)])
    # independent: roots of m g lc cos q + k (q - q0) by a dense scan and bisection
    x = np.linspace(lo, hi, 200001)
    f = m * g * lc * np.cos(x) + k * (x - q0)
    roots = x[:-1][np.sign(f[:-1]) != np.sign(f[1:])]
    assert len(found) == len(roots) > 0
    np.testing.assert_allclose(sorted(e.q[0] for e in found), roots, atol=1e-4)
    for e in found:
        slope = -m * g * lc * math.sin(e.q[0]) + k
        assert e.stable == (slope > 0)


def test_paper_arm_with_paper_springs_has_one_stable_equilibrium_upright():
    arm = load_arm(PAPER, springs=PAPER_SPRINGS)
    found = find_equilibria(arm, [(-2 * math.pi, 2 * math.pi)] * 2)
    assert len(found) == 1
    np.testing.assert_allclose(found[0].q, [math.pi / 2, 0.0], atol=1e-12)
    assert found[0].stable


def test_hessian_is_the_finite_difference_of_the_holding_torque():
    arm = load_arm(PAPER, springs=PAPER_SPRINGS)
    rng = np.random.default_rng(3)
    for q in rng.uniform(-4, 4, (5, 2)):
        eps = 1e-6
        fd = np.column_stack([(static_residual(arm, q + eps * e) - static_residual(arm, q - eps * e)) / (2 * eps)
                              for e in np.eye(2)])
        np.testing.assert_allclose(potential_hessian(arm, q), fd, atol=1e-7)


def test_hessian_on_a_six_joint_arm_is_the_finite_difference_of_gravity():
    arm = load_arm("erd:ur5", springs=[Spring(3.0, 0.1)] * 6)
    q = np.random.default_rng(4).uniform(-2, 2, 6)
    eps = 1e-6
    fd = np.column_stack([(static_residual(arm, q + eps * e) - static_residual(arm, q - eps * e)) / (2 * eps)
                          for e in np.eye(6)])
    np.testing.assert_allclose(potential_hessian(arm, q), fd, atol=1e-6)


def test_holding_torque_is_gravity_plus_spring_of_the_closed_form():
    arm = load_arm(PAPER, springs=PAPER_SPRINGS)
    q = np.array([0.3, -1.1])
    hold = holding_torque(arm, q)
    g = cf.gravity_torque(PAPER, q)
    np.testing.assert_allclose(hold.without_springs, g, atol=1e-12)
    np.testing.assert_allclose(hold.with_springs, g + np.array([40.0, 15.0]) * (q - [math.pi / 2, 0]), atol=1e-12)
    np.testing.assert_allclose(hold.spring_share, -np.array([40.0, 15.0]) * (q - [math.pi / 2, 0]), atol=1e-12)


def test_classify_a_non_equilibrium_reports_its_residual():
    arm = load_arm(PAPER)
    e = classify(arm, [0.0, 0.0])
    np.testing.assert_allclose(e.residual, max(abs(cf.gravity_torque(PAPER, [0.0, 0.0]))))


def test_an_empty_range_is_refused():
    arm = load_arm(PAPER)
    with pytest.raises(StateError, match=r"bounds for joint 'joint2' is empty: \[1, 1\] rad"):
        find_equilibria(arm, [(-1, 1), (1, 1)])
    with pytest.raises(StateError, match=r"bounds for joint 'joint1' is empty"):
        find_equilibria(arm, [(2, 1), (0, 1)])
    with pytest.raises(StateError, match=r"one \(lo, hi\) pair per joint \(2"):
        find_equilibria(arm, [(0, 1), (0, 1), (0, 1)])
    with pytest.raises(StateError, match=r"tau must have shape \(2,\)"):
        find_equilibria(arm, tau=[1.0])


def test_a_continuum_of_equilibria_is_flagged():
    arm = load_arm(PAPER, gravity=0.0)
    with pytest.warns(PhysicsWarning, match="degenerate"):
        found = find_equilibria(arm, [(-1, 1), (-1, 1)])
    assert all(e.kind == "degenerate" for e in found)
