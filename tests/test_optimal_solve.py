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
    assert swing.converged
    assert swing.goal_error < 1e-3
    np.testing.assert_allclose(swing.x[0], [-math.pi / 2, 0, 0, 0])


def test_the_solution_replayed_open_loop_by_simulate_reaches_its_final_state(swing):
    from twolink_pin.control.optimal import replay, rollout

    run = replay(ARM, swing)
    end = np.concatenate([run.q[-1], run.v[-1]])
    # Crocoddyl integrates with RK4 at the knots' step; halving the step estimates that error (Richardson)
    rk4_error = np.linalg.norm(rollout(ARM, swing, substeps=2)[-1] - swing.x[-1]) * 16.0 / 15.0
    assert np.linalg.norm(rollout(ARM, swing)[-1] - swing.x[-1]) < 1e-12  # the rollout is the solver's own
    assert 1e-9 < rk4_error < 1e-3
    assert np.linalg.norm(end - swing.x[-1]) < 2.0 * rk4_error
    np.testing.assert_allclose(run.tau[0], swing.u[0])
    # the replay's ledger: work done by the motors = change of energy (no damping)
    assert run.input_work[-1] == pytest.approx(float(run.energy.total[-1] - run.energy.total[0]), rel=1e-6)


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
