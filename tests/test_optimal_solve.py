"""Optimal motions with Crocoddyl: open-loop replay, torque limits, co-design, tasks and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_pin import ParameterError, StateError, TwoLinkParameters, load_arm
from twolink_pin.control.optimal import move, parse_task, swing_up

ARM = load_arm(TwoLinkParameters.paper("printed"))


@pytest.fixture(scope="module")
def croc():
    return pytest.importorskip("crocoddyl")


@pytest.fixture(scope="module")
def swing(croc):
    from twolink_pin.control.optimal import solve_optimal

    return solve_optimal(ARM, swing_up(2.0), knots=80, max_iterations=100)


def test_the_swing_up_reaches_upright_at_rest(swing):
    assert swing.converged and swing.status == "solved"
    assert swing.goal_error < 1e-3
    np.testing.assert_allclose(swing.x[0], [-math.pi / 2, 0, 0, 0])


def test_the_solution_replayed_open_loop_by_simulate_reaches_its_final_state(swing):
    from twolink_pin.control.optimal import replay, rollout

    run = replay(ARM, swing, feedback=False)
    end = np.concatenate([run.q[-1], run.v[-1]])
    # Crocoddyl integrates with RK4 at the knots' step; halving the step estimates that error (Richardson)
    rk4_error = np.linalg.norm(rollout(ARM, swing, substeps=2)[-1] - swing.x[-1]) * 16.0 / 15.0
    assert np.linalg.norm(rollout(ARM, swing)[-1] - swing.x[-1]) < 1e-12  # the rollout is the solver's own
    assert 1e-9 < rk4_error < 1e-3
    assert np.linalg.norm(end - swing.x[-1]) < 2.0 * rk4_error
    np.testing.assert_allclose(run.tau[0], swing.u[0])
    # the replay's ledger: work done by the motors = change of energy (no damping)
    assert run.input_work[-1] == pytest.approx(float(run.energy.total[-1] - run.energy.total[0]), rel=1e-6)


@pytest.mark.parametrize("knots", [500, 1000])
def test_the_replay_restarts_at_each_torque_step_and_ends_at_the_exact_motion(croc, knots):
    # Independent truth: the solver's own RK4 rolled out at h and h/2; Richardson's
    # extrapolation x_h - (x_h - x_h/2) 16/15 is the exact end to O(h^5). Integrating across the
    # torque's jumps instead (one run with max_step = h) ends 10^4 RK4 errors away at 500 knots.
    from twolink_pin.control.optimal import replay, rollout, solve_optimal

    result = solve_optimal(ARM, move([0.0, 0.0], [1.2, -0.6], 1.0), knots=knots, max_iterations=3)
    x_h, x_half = rollout(ARM, result)[-1], rollout(ARM, result, substeps=2)[-1]
    rk4_error = (x_h - x_half) * 16.0 / 15.0
    run = replay(ARM, result, feedback=False, samples_per_step=1)
    end = np.concatenate([run.q[-1], run.v[-1]])
    assert np.linalg.norm(end - (x_h - rk4_error)) < 0.05 * np.linalg.norm(rk4_error)
    np.testing.assert_array_equal(run.t, result.t)
    np.testing.assert_array_equal(run.tau, np.vstack([result.u, result.u[-1:]]))  # u_k from t_k on


def _riccati_gains(arm, result):  # noqa: ANN001, ANN202
    """The time-varying LQR gains of the problem linearised by central finite differences of one
    RK4 step of Arm.forward_dynamics: cost h/2 |u|^2 per step and w_T/2 |x_N - goal|^2 at the end
    (the Gauss-Newton Riccati recursion Crocoddyl's FDDP runs), gains u = u_k - K_k (x - x_k)."""
    from twolink_pin.control.optimal.solve import TERMINAL_WEIGHT

    nv, h = arm.nv, result.dt

    def f(x, u):  # noqa: ANN001, ANN202
        return np.concatenate([x[nv:], arm.forward_dynamics(x[:nv], x[nv:], u)])

    def step(x, u):  # noqa: ANN001, ANN202
        k1 = f(x, u)
        k2 = f(x + h / 2 * k1, u)
        k3 = f(x + h / 2 * k2, u)
        return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + f(x + h * k3, u))

    eps = 1e-6
    value = TERMINAL_WEIGHT * np.eye(2 * nv)
    gains = []
    for k in reversed(range(result.u.shape[0])):
        x, u = result.x[k], result.u[k]
        a = np.column_stack([(step(x + e, u) - step(x - e, u)) / (2 * eps) for e in eps * np.eye(2 * nv)])
        b = np.column_stack([(step(x, u + e) - step(x, u - e)) / (2 * eps) for e in eps * np.eye(nv)])
        quu = h * np.eye(nv) + b.T @ value @ b
        gain = np.linalg.solve(quu, b.T @ value @ a)
        value = a.T @ value @ a - gain.T @ quu @ gain
        gains.append(gain)
    return np.array(gains[::-1])


def test_the_saved_gains_are_the_riccati_gains_of_the_finite_difference_linearisation(swing):
    assert swing.gains.shape == (80, 2, 4)
    np.testing.assert_allclose(swing.gains, _riccati_gains(ARM, swing), rtol=1e-4,
                               atol=1e-6 * np.max(np.abs(swing.gains)))


def test_the_feedback_replay_reaches_the_goal_where_the_open_loop_replay_misses_it(croc):
    # The slender-rod arm with springs designed for the swing-up: played open loop, the torques
    # drift by the RK4 error and the arm's sensitivity (6e-3 rad, 4e-2 rad/s: outside the tolerance).
    from twolink_pin.control.optimal import GoalError, replay, solve_optimal, spring_set

    task = swing_up(2.0)
    rod = load_arm(TwoLinkParameters.paper("slender-rod"))
    arm = rod.replace(springs=list(spring_set(rod, task, "designed")))
    result = solve_optimal(arm, task)
    assert result.status == "solved", result.reason
    ends = {}
    for feedback in (False, True):
        run = replay(arm, result, feedback=feedback)
        ends[feedback] = GoalError.of(np.concatenate([run.q[-1], run.v[-1]]), task.x_goal)
    assert not ends[False].within(result.tolerance)
    assert ends[True].within(result.tolerance)
    assert ends[True].angle < 1e-4 and ends[True].velocity < 1e-3


def test_the_status_is_solved_only_when_the_goal_is_reached(croc):
    from twolink_pin.control.optimal import solve_optimal

    quick = solve_optimal(ARM, swing_up(1e-6))  # converges at once, to a motion that does not move
    assert quick.converged and quick.status == "missed the goal"
    assert "3.1 rad" in quick.reason and "0.002 rad" in quick.reason
    loose = solve_optimal(ARM, swing_up(1e-6), goal_tolerance=4.0)  # the same numbers, a tolerance of 4 rad
    assert loose.status == "solved"
    with pytest.raises(StateError, match="shorter than"):
        solve_optimal(ARM, swing_up(1e-300))
    with pytest.raises(StateError, match="goal tolerance"):
        solve_optimal(ARM, swing_up(1.0), goal_tolerance=[1e-3, -1.0])


def test_boxfddp_keeps_each_joints_torque_within_its_limit(croc):
    from twolink_pin.control.optimal import solve_optimal

    task = move([0.0, 0.0], [1.0, -0.5], 1.0)
    free = solve_optimal(ARM, task, knots=25)
    limit = 0.8 * np.max(np.abs(free.u), axis=0)  # 80 % of what the unconstrained optimum uses, per joint
    boxed = solve_optimal(ARM, task, knots=25, torque_limit=limit, max_iterations=100)
    assert np.all(np.max(np.abs(boxed.u), axis=0) <= limit * (1 + 1e-9))
    assert np.any(np.isclose(np.max(np.abs(boxed.u), axis=0), limit, rtol=1e-6))  # the limit is active
    assert boxed.converged and boxed.goal_error < 1e-3


def test_co_design_lowers_the_effort_round_by_round(croc):
    from twolink_pin.control.optimal import co_design

    task = move([0.0, 0.0], [1.0, -0.5], 1.0)
    design = co_design(ARM, task, knots=25, max_rounds=3, max_iterations=60)
    efforts = [r.effort for r in design.rounds]
    assert all(b <= a * (1 + 1e-6) for a, b in zip(efforts, efforts[1:]))
    assert efforts[-1] < 0.5 * efforts[0]  # springs carry gravity: most of the effort of the move
    assert design.best.effort == min(efforts)
    assert design.row.replay_error < 1e-3


def test_the_designed_springs_lower_a_moves_effort(croc):
    from twolink_pin.control.optimal import compare_springs

    comparison = compare_springs(ARM, move([0.0, 0.0], [1.0, -0.5], 1.0), choices=("none", "designed"),
                                 codesign=False, knots=25, max_iterations=60)
    assert comparison.saving("designed") > 0.5
    assert "| designed |" in comparison.table()


@pytest.mark.parametrize("text, error, match", [
    ("move:0,0:1,1:0", StateError, "duration"), ("swing-up:-1", StateError, "duration"),
    ("move:0,0:1:1", StateError, "2 angles"), ("jump:1", ParameterError, "expected move"),
    ("move:0,0:1,x:1", ParameterError, "not a number"),
])
def test_bad_tasks_get_the_librarys_errors(text, error, match):
    with pytest.raises(error, match=match):
        parse_task(text, 2)


def test_a_task_parsed_from_the_command_line():
    task = parse_task("move:0,pi/4:pi/2,0:1.5", 2)
    np.testing.assert_allclose(task.x_start, [0, math.pi / 4, 0, 0])
    np.testing.assert_allclose(task.x_goal, [math.pi / 2, 0, 0, 0])
    assert task.duration == 1.5


def test_bad_solver_input(croc):
    from twolink_pin.control.optimal import solve_optimal, spring_set

    with pytest.raises(StateError, match="joint"):
        solve_optimal(ARM, move([0.0], [1.0], 1.0))
    with pytest.raises(ParameterError, match="infeasible"):
        solve_optimal(ARM, move([0.0, 0.0], [0.0, 0.0], 1.0), torque_limit=1.0)
    with pytest.raises(StateError, match="initial_torques"):
        solve_optimal(ARM, swing_up(1.0), knots=10, initial_torques=np.zeros((3, 2)))
    with pytest.raises(ParameterError, match="springs must be one of"):
        spring_set(ARM, swing_up(1.0), "stiff")


def test_a_task_beyond_the_knot_limit_is_refused_before_crocoddyl_sees_it(croc):
    from twolink_pin.control.optimal import solve_optimal

    with pytest.raises(StateError, match="knots"):
        solve_optimal(ARM, swing_up(1e6))
