"""The Crocoddyl action model of the spring-attached arm: its dynamics are the arm's, its
derivatives those of its own calc (central finite differences)."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from twolink_pin import Spring, TwoLinkParameters, load_arm
from twolink_pin.errors import DependencyError


@pytest.fixture(scope="module")
def arm():
    return load_arm(TwoLinkParameters.paper("slender-rod"), springs=[Spring(40.0, math.pi / 2), Spring(15.0, -0.3)],
                    damping=[0.4, 0.2])


def _model(arm, terminal=False):
    pytest.importorskip("crocoddyl")
    from twolink_pin.control.optimal.model import SpringArmActionModel

    goal = np.array([1.0, -0.5, 0.2, 0.1])
    weights = np.array([3.0, 2.0, 0.5, 0.25])
    return SpringArmActionModel(arm, goal, 0.0 if terminal else 0.7, weights * (100.0 if terminal else 1.0))


def _calc(model, data, x, u):
    model.calc(data, x, u)
    return data.xout.copy(), float(data.cost)


def test_the_models_acceleration_is_the_arms_forward_dynamics(arm, rng):
    model = _model(arm)
    data = model.createData()
    for _ in range(5):
        x, u = rng.normal(size=4) * 2, rng.normal(size=2) * 10
        model.calc(data, x, u)
        np.testing.assert_allclose(data.xout, arm.forward_dynamics(x[:2], x[2:], u), rtol=1e-12, atol=1e-12)


def test_the_derivatives_match_central_differences_of_calc(arm, rng):
    model = _model(arm)
    data = model.createData()
    eps = 1e-6
    for _ in range(5):
        x, u = rng.normal(size=4) * 2, rng.normal(size=2) * 10
        model.calcDiff(data, x, u)
        fx, fu, lx, lu = data.Fx.copy(), data.Fu.copy(), data.Lx.copy(), data.Lu.copy()
        lxx, luu = data.Lxx.copy(), data.Luu.copy()
        for i in range(4):
            dx = np.zeros(4)
            dx[i] = eps
            (ap, cp), (am, cm) = _calc(model, data, x + dx, u), _calc(model, data, x - dx, u)
            np.testing.assert_allclose(fx[:, i], (ap - am) / (2 * eps), rtol=1e-6, atol=1e-6)
            assert lx[i] == pytest.approx((cp - cm) / (2 * eps), rel=1e-6, abs=1e-6)
        for i in range(2):
            du = np.zeros(2)
            du[i] = eps
            (ap, cp), (am, cm) = _calc(model, data, x, u + du), _calc(model, data, x, u - du)
            np.testing.assert_allclose(fu[:, i], (ap - am) / (2 * eps), rtol=1e-6, atol=1e-8)
            assert lu[i] == pytest.approx((cp - cm) / (2 * eps), rel=1e-6, abs=1e-6)
        # the cost is quadratic: its Hessian is the difference of gradients
        model.calcDiff(data, x + np.array([eps, 0, 0, 0]), u)
        np.testing.assert_allclose((data.Lx[0] - lx[0]) / eps, lxx[0, 0], rtol=1e-6)
        model.calcDiff(data, x, u + np.array([0, eps]))
        np.testing.assert_allclose((data.Lu[1] - lu[1]) / eps, luu[1, 1], rtol=1e-6)


def test_the_spring_and_damper_terms_are_in_the_derivatives(arm, rng):
    model = _model(arm)
    free = _model(arm.replace(springs=[Spring(0.0, 0.0)] * 2, damping=[0.0, 0.0]))
    data, data_free = model.createData(), free.createData()
    x, u = rng.normal(size=4), rng.normal(size=2)
    model.calcDiff(data, x, u - arm.passive_torque(x[:2], x[2:]))  # same total joint torque
    free.calcDiff(data_free, x, u)
    minv = np.asarray(data.Fu)
    np.testing.assert_allclose(data.Fx[:, :2], data_free.Fx[:, :2] - minv * arm.stiffness, atol=1e-9)
    np.testing.assert_allclose(data.Fx[:, 2:], data_free.Fx[:, 2:] - minv * arm.damping, atol=1e-9)


def test_a_terminal_node_has_no_control_cost(arm, rng):
    model = _model(arm, terminal=True)
    data = model.createData()
    x = rng.normal(size=4)
    model.calc(data, x)
    dx = x - np.array([1.0, -0.5, 0.2, 0.1])
    assert data.cost == pytest.approx(0.5 * np.dot(np.array([3.0, 2.0, 0.5, 0.25]) * 100.0 * dx, dx), rel=1e-12)


def test_without_crocoddyl_the_library_says_how_to_install_it(monkeypatch):
    from twolink_pin.control.optimal import require_crocoddyl

    monkeypatch.setitem(sys.modules, "crocoddyl", None)  # import crocoddyl now raises ImportError
    with pytest.raises(DependencyError, match=r"pip install 'twolink-pin\[optimal\]'") as info:
        require_crocoddyl()
    assert info.value.package == "crocoddyl" and info.value.extra == "optimal"
