"""One bad value, one error, everywhere (issue 21 item 4): the same bad end time, step,
state and gain given to every entry point that takes it raise the same error class with
the same message shape, because each entry point reads it through ``twolink_pin.checks``.

The truth each case is held to is the rule itself, written once here: a time is a real
number (not a bool, not a string), finite and > 0 (StateError, "NAME must be a number"
or "NAME must be finite ..."); a state has one finite number per joint (StateError
naming the joints); a gain is finite (ParameterError naming the gain)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from twolink_pin import (
    ParameterError,
    Spring,
    StateError,
    TwoLinkParameters,
    load_arm,
    simulate,
    simulate_batch,
)
from twolink_pin.analysis.equilibria import find_equilibria
from twolink_pin.analysis.motions import pose_grid, quintic
from twolink_pin.control import JointPD, run_controller
from twolink_pin.control.optimal.tasks import move
from twolink_pin.errors import SolverError
from twolink_pin.identify import Recording
from twolink_pin.simulation.matlab import ode45
from twolink_pin.sweep import grid_study
from twolink_pin.urdf_io.writer import twolink_urdf

ARM = load_arm(TwoLinkParameters.paper())
Q0, V0 = [0.1, 0.2], [0.0, 0.0]

#: Bad times: a bool, a numeric string, NaN, infinities, zero, negative.
BAD_TIMES = (True, "10", math.nan, math.inf, -math.inf, 0.0, -1.0)
#: Bad states: a non-finite entry, the wrong length, not numbers.
BAD_STATES = ([math.nan, 0.2], [0.1, math.inf], [0.1], ["a", "b"])
#: Bad gains: non-finite.
BAD_GAINS = (math.nan, math.inf)


def _pd(kp: Any = 100.0) -> JointPD:
    return JointPD(ARM, [1.0, 0.0], kp, 20.0)


#: Entry point -> a call taking the bad end time [s].
T_FINAL: dict[str, Callable[[Any], object]] = {
    "simulate": lambda t: simulate(ARM, Q0, V0, t, samples=3),
    "simulate_batch": lambda t: simulate_batch(ARM, Q0, V0, t, dt=0.01),
    "run_controller": lambda t: run_controller(ARM, _pd(), Q0, V0, t, samples=3),
    "sweep": lambda t: grid_study(ARM, ["q1=0,1"], t_final=t, dt=0.01),
    "optimal": lambda t: move([0.0, 0.0], [1.0, 0.0], t),
}
#: Entry point -> a call taking the bad step [s].
DT: dict[str, Callable[[Any], object]] = {
    "simulate_batch": lambda dt: simulate_batch(ARM, Q0, V0, 1.0, dt=dt),
    "sweep": lambda dt: grid_study(ARM, ["q1=0,1"], t_final=1.0, dt=dt),
}
#: Entry point -> a call taking the bad initial (or recorded) angles [rad].
STATE: dict[str, Callable[[Any], object]] = {
    "simulate": lambda q: simulate(ARM, q, V0, 1.0, samples=3),
    "simulate_batch": lambda q: simulate_batch(ARM, q, V0, 1.0, dt=0.01),
    "run_controller": lambda q: run_controller(ARM, _pd(), q, V0, 1.0, samples=3),
    "sweep": lambda q: grid_study(ARM, ["q2=0,1"], t_final=1.0, dt=0.01, q0=q),
    "optimal": lambda q: move(q, [1.0, 0.0], 1.0),
    "quintic motion": lambda q: quintic(q, [0.0, 0.0], 1.0),
    "identify": lambda q: Recording(t=[0.0, 0.1, 0.2], q=[q, Q0, Q0], joint_names=ARM.joint_names),
}
#: Entry point -> a call taking the bad gain.
GAIN: dict[str, Callable[[Any], object]] = {
    "run_controller (JointPD kp)": lambda k: _pd(kp=k),
    "arm spring (load_arm)": lambda k: load_arm(TwoLinkParameters.paper(), damping={"joint1": k}),
    "arm gravity (load_arm)": lambda k: load_arm(TwoLinkParameters.paper(), gravity=k),
    "spring rest angle (Spring)": lambda k: Spring(1.0, k),
    "arm parameter (TwoLinkParameters)": lambda k: TwoLinkParameters.paper().replace(m1=k),
    "URDF damping (twolink_urdf)": lambda k: twolink_urdf(TwoLinkParameters.paper(), damping=[k, 0.0]),
}

_TIME_MESSAGE = r"must be (a number|finite)"


def _cases(table: dict[str, Callable[[Any], object]], values: tuple) -> list:
    return [pytest.param(name, value, id=f"{name}-{value!r}") for name in table for value in values]


@pytest.mark.parametrize(("entry", "value"), _cases(T_FINAL, BAD_TIMES))
def test_a_bad_end_time_is_one_error_everywhere(entry: str, value: Any) -> None:
    with pytest.raises(StateError, match=_TIME_MESSAGE) as info:
        T_FINAL[entry](value)
    assert info.value.name in ("t_final", "duration")


@pytest.mark.parametrize(("entry", "value"), _cases(DT, BAD_TIMES))
def test_a_bad_step_is_one_error_everywhere(entry: str, value: Any) -> None:
    with pytest.raises(StateError, match=_TIME_MESSAGE) as info:
        DT[entry](value)
    assert info.value.name == "dt"


@pytest.mark.parametrize(("entry", "value"), _cases(STATE, BAD_STATES))
def test_a_bad_state_is_one_error_everywhere(entry: str, value: Any) -> None:
    with pytest.raises(StateError) as info:
        STATE[entry](value)
    message = str(info.value)
    assert (info.value.name or "").startswith("q"), message
    assert any(word in message for word in ("non-finite", "not finite", "shape", "number")), message


@pytest.mark.parametrize(("entry", "value"), _cases(GAIN, BAD_GAINS))
def test_a_bad_gain_is_one_error_everywhere(entry: str, value: Any) -> None:
    with pytest.raises(ParameterError, match=r"must be finite|finite and >= 0"):
        GAIN[entry](value)


def test_good_values_of_every_kind_pass_the_same_checks() -> None:
    # the checks can fail only where the value is bad: numpy scalars and ints are numbers
    for t in (np.float64(0.5), 1, np.int64(1)):
        assert simulate(ARM, Q0, V0, t, samples=3).success
        simulate_batch(ARM, Q0, V0, t, dt=0.01 if t != 0.5 else 0.005)
        move([0.0, 0.0], [1.0, 0.0], t)


def _solve_with(u0: Any) -> object:
    from twolink_pin.control.optimal import solve_optimal, swing_up

    return solve_optimal(ARM, swing_up(1.0), knots=4, initial_torques=u0)


#: Entry point -> a call taking a bad array: (the call, the array's name, the error class).
ARRAYS: dict[str, tuple[Callable[[Any], object], str, type]] = {
    "pose_grid bounds": (lambda x: pose_grid([[0.0, x], [0.0, 1.0]], 3), "bounds", StateError),
    "simulate t_eval": (lambda x: simulate(ARM, Q0, V0, 1.0, t_eval=[0.0, x]), "t_eval", StateError),
    "ode45 y0": (lambda x: ode45(lambda t, y: -y, [0.0, 1.0], [1.0, x]), "y0", SolverError),
    "ode45 tspan": (lambda x: ode45(lambda t, y: -y, [0.0, x], [1.0]), "tspan", SolverError),
    "find_equilibria bounds": (lambda x: find_equilibria(ARM, bounds=[[0.0, x], [0.0, 1.0]]), "bounds", StateError),
    "solve_optimal initial_torques": (lambda x: _solve_with(np.full((4, 2), x)), "initial_torques", StateError),
}


@pytest.mark.parametrize(("entry", "value"), _cases(ARRAYS, BAD_GAINS))
def test_a_non_finite_array_is_one_error_everywhere(entry: str, value: Any) -> None:
    call, name, error = ARRAYS[entry]
    with pytest.raises(error, match=rf"^{name} must be finite, got \[") as info:
        call(value)
    assert info.value.name == name


def test_a_spring_torque_that_overflows_is_named_before_the_run() -> None:
    """k (q - q0) past float64's range: the batch's step check names the joint and the
    stiffness instead of calling the torque it computed a bad input ``tau``."""
    arm = load_arm(TwoLinkParameters.paper(), springs=[Spring(1.7e308, 0.0), Spring(0.0, 0.0)])
    assert "torques overflow float64" in arm.fast_path  # the load's proof says why it takes Pinocchio
    with pytest.raises(StateError, match=r"overflows float64 at joint\(s\) joint1: stiffness \[1\.7e\+308"):
        simulate_batch(arm, [[1.5, 0.2]], [[0.0, 0.0]], t_final=1.0, dt=1e-3)
    # The same proof passes a stiff spring whose torques stay finite.
    assert load_arm(TwoLinkParameters.paper(), springs=[Spring(1e300, 0.0), Spring(0.0, 0.0)]).fast_path.startswith(
        "compiled")
