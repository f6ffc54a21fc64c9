"""The RK4 step advice's methods against independent scans and roots, and the batch step
check's verdict against the advice it stands for.

The advice rests on three facts of RK4's stability polynomial, each held here to a scan
far finer than the code's: the stability boundary crosses every ray of the left
half-plane once below r = 3, inside the bracket the code searches; the period error's
first crossing of an accuracy lies in the cell of the code's scan; and below an error of
MONOTONE_ERROR the error never falls back once past a level (at 1e-2 it can, the reason
for the scan)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from numpy.polynomial import polynomial as npoly

from twolink_pin import PhysicsWarning, StateError, TwoLinkParameters, load_arm
from twolink_pin.analysis import check_time_step, linearise, rk4_stability_radius, time_step_advice
from twolink_pin.model.linearisation import rest_state_matrices
from twolink_pin.model.parameters import Spring
from twolink_pin.model.statics import gravity_stiffness, potential_hessian, static_residual
from twolink_pin.reproduce.shipped import PAPER_SPRINGS
from twolink_pin.simulation.time_step import (
    MONOTONE_ERROR,
    RK4_RADIUS_BRACKET,
    STEP_SCAN,
    advice_from_eigenvalues,
)

LEFT_RAYS = np.exp(1j * np.linspace(math.pi / 2, math.pi, 721))  # the lower half mirrors these


def _squared_modulus_minus_one(u: complex) -> np.ndarray:
    """Coefficients (r^0 .. r^8) of |R(r u)|^2 - 1, as numpy's polynomial product of R and conj(R)."""
    r = np.array([u**k / math.factorial(k) for k in range(5)])
    c = npoly.polymul(r, np.conj(r)).real
    c[0] -= 1.0
    return c


def _period_error(s: np.ndarray, u: complex) -> np.ndarray:
    """Relative error of RK4 after one period on the mode u (|u| = 1) with steps s (h |lambda|),
    stepped as R(s u)^(2 pi / s) against exp(2 pi u)."""
    z = s * u
    growth = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    return np.abs(np.exp(2 * math.pi / s * np.log(growth) - 2 * math.pi * u) - 1)


def test_the_boundary_crosses_every_left_ray_once_below_three_inside_the_bracket() -> None:
    r = np.linspace(1e-3, 3.0, 30_000)
    lowest, highest = math.inf, 0.0
    for u in LEFT_RAYS:
        values = npoly.polyval(r, _squared_modulus_minus_one(u))
        signs = np.sign(values[np.abs(values) > 1e-13])  # below: rounding of a value near zero
        assert np.count_nonzero(np.diff(signs)) == 1, u
        crossing = r[np.argmax(values > 1e-13)]
        lowest, highest = min(lowest, crossing), max(highest, crossing)
    assert RK4_RADIUS_BRACKET[0] < lowest < 2.62 and 2.95 < highest < RK4_RADIUS_BRACKET[1]


@pytest.mark.parametrize("theta", np.linspace(math.pi / 2, 3 * math.pi / 2, 13))
def test_the_stability_radius_is_the_real_root_numpy_finds(theta: float) -> None:
    u = complex(math.cos(theta), math.sin(theta))
    roots = np.roots(_squared_modulus_minus_one(u)[::-1])
    real = [x.real for x in roots if abs(x.imag) < 1e-7 and RK4_RADIUS_BRACKET[0] <= x.real <= 3.0]
    assert len(real) == 1
    assert rk4_stability_radius(u) == pytest.approx(real[0], rel=1e-12)


def test_a_direction_a_rounding_right_of_the_axis_is_the_axis() -> None:
    """Re(u) up to 1e-9 counts as decaying (the advice's rule): its radius is the axis's."""
    advice = advice_from_eigenvalues([5e-10 + 1j, 5e-10 - 1j])
    assert advice.max_stable_step == pytest.approx(2 * math.sqrt(2), rel=1e-12)


@pytest.mark.parametrize("accuracy", [1e-6, 1e-4, 1e-3, 1e-2, 3e-2, 0.1, 0.3, 0.6, 0.9])
def test_the_accurate_step_is_the_first_crossing_of_a_scan_a_thousand_times_finer(accuracy: float) -> None:
    fine = np.geomspace(STEP_SCAN[0], 1.0, 60 * 1000 + 1)
    for u in LEFT_RAYS[::8]:
        top = 2 * math.sqrt(2)
        errors = _period_error(top * fine, u)
        got = advice_from_eigenvalues([u, np.conj(u)], accuracy).accurate_step
        stable = rk4_stability_radius(u)
        above = np.flatnonzero(errors > accuracy)
        expected = top * fine[above[0]] if above.size else top
        # every finer step below the advice meets the accuracy; the advice is within one fine cell
        assert np.all(errors[top * fine < got * (1 - 1e-12)] <= accuracy), (u, accuracy)
        assert got == pytest.approx(min(expected, stable), rel=2.4e-4), (u, accuracy)


def test_below_the_monotone_error_no_ray_falls_back_and_at_one_percent_one_does() -> None:
    s = np.geomspace(1e-5, 2 * math.sqrt(2), 40_001)

    def falls_back(u: complex, *levels: float) -> bool:
        errors = _period_error(s, u)
        reached = np.maximum.accumulate(errors)
        return any(bool(np.any((errors <= level) & (reached > level))) for level in levels)

    for u in LEFT_RAYS[::2]:
        assert not falls_back(u, MONOTONE_ERROR, MONOTONE_ERROR / 10), u
    # The reason the accurate step is found on a scan: on this ray the error passes 1e-2,
    # falls back below it and passes it again.
    assert falls_back(np.exp(1.7554j), 1e-2)


def test_an_accuracy_below_the_rounding_floor_is_refused_naming_it() -> None:
    with pytest.raises(StateError, match="accuracy 1e-14 is finer than RK4's period error resolves") as info:
        advice_from_eigenvalues([-0.1 + 30j, -0.1 - 30j], accuracy=1e-14)
    assert info.value.name == "accuracy"


def _arm():
    return load_arm(TwoLinkParameters.paper("printed"), springs=PAPER_SPRINGS, damping=[0.1, 0.05])


def test_the_check_warns_exactly_past_the_advised_step_of_the_worst_pose() -> None:
    """The check decides without the advice's root (its scan and a sign); its verdict flips
    where the advice says, to a millionth of the step, at the worst of the poses."""
    arm = _arm()
    poses = np.array([[0.3, -0.4], [1.2, 0.9], [-1.0, 0.2]])
    for accuracy in (1e-2, 1e-4):
        worst = min((time_step_advice(arm, q, accuracy) for q in poses), key=lambda a: a.accurate_step)
        with warnings.catch_warnings():
            warnings.simplefilter("error", PhysicsWarning)
            check_time_step(arm, worst.accurate_step * (1 - 1e-6), poses, accuracy=accuracy)
        with pytest.warns(PhysicsWarning, match=r"too coarse .* at q = \(" + f"{worst.q[0]:.4g}"):
            check_time_step(arm, worst.accurate_step * (1 + 1e-6), poses, accuracy=accuracy)
    stiff = arm.replace(springs=[Spring(4000.0, 0.0), Spring(15.0, 0.0)])
    stable = time_step_advice(stiff, [0.0, 0.0], 1e-2).max_stable_step
    with pytest.warns(PhysicsWarning, match="too coarse") as below:  # the sign of |R|^2 - 1 decides
        check_time_step(stiff, stable * (1 - 1e-9), [0.0, 0.0])
    with pytest.warns(PhysicsWarning, match="exceeds the largest stable RK4 step") as above:
        check_time_step(stiff, stable * (1 + 1e-9), [0.0, 0.0])
    assert len(below) == len(above) == 1


@pytest.mark.parametrize("source", ["paper", "erd:ur5_robot"])
def test_rest_state_matrices_are_the_linearisation_at_rest(source: str) -> None:
    """From M and the potential's Hessian: the matrix ABA's derivatives give at the pose,
    held still (two independent routes through Pinocchio)."""
    arm = _arm() if source == "paper" else load_arm(source).replace(
        springs=[Spring(5.0 + i, 0.1 * i) for i in range(6)], damping=[0.1 + 0.02 * i for i in range(6)])
    poses = np.random.default_rng(3).uniform(-1.5, 1.5, (4, arm.nv))
    got = rest_state_matrices(arm, poses)
    for a, q in zip(got, poses, strict=True):
        expected = linearise(arm, q).A
        np.testing.assert_allclose(a, expected, rtol=1e-10, atol=1e-10 * np.max(np.abs(expected)))


def test_the_pose_functions_take_a_stack_of_poses_row_by_row() -> None:
    arm = _arm()
    poses = np.array([[0.3, -0.4], [1.2, 0.9], [-1.0, 0.2]])
    for batched, single in ((arm.mass_matrix, arm.mass_matrix), (arm.gravity_torque, arm.gravity_torque),
                            (lambda q: gravity_stiffness(arm, q), lambda q: gravity_stiffness(arm, q)),
                            (lambda q: potential_hessian(arm, q), lambda q: potential_hessian(arm, q)),
                            (lambda q: static_residual(arm, q), lambda q: static_residual(arm, q))):
        stacked = batched(poses)
        assert stacked.shape[0] == 3
        for row, q in zip(stacked, poses, strict=True):
            np.testing.assert_array_equal(row, single(q))
        np.testing.assert_array_equal(batched(poses.tolist()), stacked)
    for bad in (np.zeros((3, 3)), np.zeros((0, 2))):
        with pytest.raises(StateError, match=r"q must have shape \(2,\) or \(P, 2\) with P >= 1 \(joints joint1, "):
            arm.mass_matrix(bad)
    with pytest.raises(StateError, match=r"with P >= 1"):
        potential_hessian(arm, np.zeros((0, 2)))
    with pytest.raises(StateError, match=r"q must be finite"):
        arm.gravity_torque([[0.0, math.nan]])
    with pytest.raises(StateError, match=r"overflows float64 at joint\(s\) joint1"):
        rest_state_matrices(arm.replace(springs=[Spring(1.7e308, 0.0), Spring(0.0, 0.0)]), [[1.5, 0.2]])
