"""LQR on the linearised arm against linear theory, its region of attraction, and its bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_pin import ParameterError, StateError, TwoLinkParameters, load_arm, simulate
from twolink_pin.control import LQR, Controller, region_of_attraction, simulate_closed_loop_batch
from twolink_pin.reproduce.shipped import PAPER_SPRINGS

UPRIGHT = [math.pi / 2, 0.0]


@pytest.fixture(scope="module")
def arm():
    return load_arm(TwoLinkParameters.paper("printed"))


def _decay_rate(arm, lqr, direction, amplitude, t_final):
    """Slope of log |x - x_ref| of the nonlinear closed loop started along ``direction``."""
    x0 = lqr.x_ref + amplitude * direction
    run = simulate(arm, x0[:2], x0[2:], t_final, samples=41, torque=lqr, rtol=1e-11, atol=1e-14)
    dist = np.linalg.norm(np.hstack([run.q, run.v]) - lqr.x_ref, axis=1)
    keep = run.t >= 0.25 * t_final
    return np.polyfit(run.t[keep], np.log(dist[keep]), 1)[0]


def test_small_perturbations_decay_at_the_closed_loop_eigenvalues_of_the_unstable_upright_pose(arm):
    lqr = LQR(arm, UPRIGHT, Q=1.0, R=0.01)
    values, vectors = np.linalg.eig(lqr.closed_loop)
    assert np.all(np.abs(values.imag) < 1e-12)  # four real modes: each decays alone along its eigenvector
    order = np.argsort(values.real)
    slow, fast = order[-1], order[0]
    rate_slow = _decay_rate(arm, lqr, vectors[:, slow].real, 1e-5, 6.0)
    rate_fast = _decay_rate(arm, lqr, vectors[:, fast].real, 1e-4, 0.4)
    assert rate_slow == pytest.approx(values[slow].real, rel=1e-3)
    assert rate_fast == pytest.approx(values[fast].real, rel=1e-2)
    assert lqr.decay_rate == pytest.approx(-values[slow].real)


def test_lqr_about_a_pose_held_by_a_constant_torque_holds_it(arm):
    q_ref = [0.3, 0.8]  # not an equilibrium: the holding torque G(q) is the feed-forward
    lqr = LQR(arm, q_ref, Q=10.0, R=0.01)
    np.testing.assert_allclose(lqr.tau_ref, arm.gravity_torque(q_ref), rtol=1e-12)
    run = simulate(arm, [0.35, 0.75], [0.0, 0.0], 8.0, samples=9, torque=lqr)
    start = np.linalg.norm([0.05, -0.05])
    end = np.linalg.norm(np.concatenate([run.q[-1] - q_ref, run.v[-1]]))
    bound = 10.0 * start * math.exp(-lqr.decay_rate * 8.0)  # the slowest mode's envelope, with room for transients
    assert end < bound and end > 1e-3 * bound  # it decays as the slowest mode predicts, neither slower nor much faster


def test_the_springs_change_the_gain_not_the_decay_theory():
    arm = load_arm(TwoLinkParameters.paper("printed"), springs=list(PAPER_SPRINGS))
    free = LQR(load_arm(TwoLinkParameters.paper("printed")), UPRIGHT)
    sprung = LQR(arm, UPRIGHT)
    assert np.all(np.abs(sprung.tau_ref) < 1e-12)  # the preloaded spring holds upright alone
    assert not np.allclose(free.K, sprung.K)


def test_batched_law_is_the_single_law_row_by_row(arm, rng):
    lqr = LQR(arm, UPRIGHT, torque_limit=5.0)
    q, v = rng.normal(size=(6, 2)), rng.normal(size=(6, 2))
    batch = lqr.batch(0.0, q, v)
    np.testing.assert_allclose(batch, [lqr(0.0, q[i], v[i]) for i in range(6)], rtol=1e-14)
    assert np.max(np.abs(batch)) <= 5.0


def test_closed_loop_batch_agrees_with_simulate_to_rk4_accuracy(arm):
    lqr = LQR(arm, UPRIGHT)
    q0, v0 = np.array([[1.4, 0.2]]), np.array([[0.1, -0.3]])
    batch = simulate_closed_loop_batch(arm, lqr, q0, v0, 2.0, dt=0.002, samples=3)
    run = simulate(arm, q0[0], v0[0], 2.0, t_eval=batch.t, torque=lqr)
    np.testing.assert_allclose(batch.q[:, 0], run.q, atol=1e-8)
    np.testing.assert_allclose(batch.tau[:, 0], run.tau, atol=1e-6)


def test_region_of_attraction_shrinks_under_a_torque_limit(arm):
    x_ref = np.array([*UPRIGHT, 0.0, 0.0])
    radii = [0.02, 0.1, 0.5, 1.0]
    free = region_of_attraction(arm, LQR(arm, UPRIGHT), x_ref, radii=radii, starts=16, t_final=6.0, dt=0.01)
    tight = region_of_attraction(arm, LQR(arm, UPRIGHT, torque_limit=2.0), x_ref, radii=radii, starts=16,
                                 t_final=6.0, dt=0.01)
    assert free.caught[0] == 1.0 and tight.caught[0] == 1.0  # near the pose both catch every start
    assert tight.radius < free.radius
    assert tight.caught[-1] < 1.0


@pytest.mark.parametrize("kwargs, name", [
    ({"Q": np.eye(3)}, "Q"), ({"R": -1.0}, "R"), ({"R": [1.0, 2.0, 3.0]}, "R"), ({"Q": [1, 1, 1, math.nan]}, "Q"),
    ({"tau_ref": [1.0, 0.0]}, "tau_ref"), ({"torque_limit": 0.0}, "torque_limit"),
])
def test_bad_lqr_input_names_the_argument(arm, kwargs, name):
    with pytest.raises(ParameterError) as info:
        LQR(arm, UPRIGHT, **kwargs)
    assert info.value.name == name and name in str(info.value)


def test_an_infeasible_torque_limit_is_refused(arm):
    need = abs(arm.gravity_torque([0.0, 0.0])[0])
    with pytest.raises(ParameterError, match="infeasible"):
        LQR(arm, [0.0, 0.0], torque_limit=0.5 * need)


def test_bad_region_arguments_are_refused(arm):
    lqr = LQR(arm, UPRIGHT)
    with pytest.raises(StateError, match="radii"):
        region_of_attraction(arm, lqr, [*UPRIGHT, 0, 0], radii=[0.5, 0.1])
    with pytest.raises(StateError, match="x_ref"):
        region_of_attraction(arm, lqr, [0.0, 0.0], radii=[0.1])


def test_a_closed_loop_batch_beyond_its_work_limit_is_refused_before_it_starts(arm):
    with pytest.raises(StateError, match="motion-steps"):
        simulate_closed_loop_batch(arm, LQR(arm, UPRIGHT), [UPRIGHT] * 10, [[0.0, 0.0]] * 10, 1e9, dt=0.01)


class _Forcing(Controller):
    """A law that depends on time as much as on the state: tau = A sin(w t) - kd v."""

    name = "forcing"

    def law_batch(self, t, q, v):
        return np.array([2.0, -1.0]) * math.sin(7.0 * t) - 0.5 * v

    def target(self, t):
        return np.zeros(2)


def test_the_closed_loop_batch_is_fourth_order_with_the_law_at_each_stage_s_time(arm):
    """Against the adaptive integrator at rtol 1e-12: RK4's error falls 16-fold when the
    step halves only if every stage evaluates the law at its own time (at the step's
    start it would fall 2-fold)."""
    controller = _Forcing(arm)
    q0, v0 = np.array([[0.3, -0.2]]), np.array([[0.1, 0.4]])
    exact = simulate(arm, q0[0], v0[0], 1.0, samples=2, torque=controller, rtol=1e-12, atol=1e-14)
    errors = []
    for dt in (0.02, 0.01):
        batch = simulate_closed_loop_batch(arm, controller, q0, v0, 1.0, dt=dt)
        errors.append(np.max(np.abs(np.concatenate([batch.q[-1, 0] - exact.q[-1], batch.v[-1, 0] - exact.v[-1]]))))
    assert errors[1] < 1e-6
    assert 12.0 < errors[0] / errors[1] < 20.0
