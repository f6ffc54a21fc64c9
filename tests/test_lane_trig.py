"""The batch kernels' own sin and cos (:func:`~twolink_pin.simulation.compiled.two_link.lane_sincos`)
against libm (``np.sin``, ``np.cos``: glibc's, within 1 ulp) over every angle the kernels
can see: small and moderate angles, a wound-up spring's 1e6 rad and more, the points
nearest the multiples of pi/2 (where the reduction cancels most), up to
:data:`~twolink_pin.simulation.compiled.two_link.LANE_TRIG_BOUND` and past it, where the
reduction is no longer exact."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from twolink_pin.simulation.compiled.two_link import LANE_TRIG_BOUND, lane_floor, lane_sincos_array

#: The stated bound: absolute error against libm, for |x| <= LANE_TRIG_BOUND.
ABSOLUTE = 2.5e-16


def _errors(x: np.ndarray) -> tuple[float, float]:
    sin, cos = np.empty_like(x), np.empty_like(x)
    lane_sincos_array(x, sin, cos)
    return float(np.max(np.abs(sin - np.sin(x)))), float(np.max(np.abs(cos - np.cos(x))))


def _near_quadrants(top: float, rng: np.random.Generator, n: int) -> np.ndarray:
    """Doubles next to j pi/2 for random j up to ``top / (pi/2)`` (the reduction's worst cancellation)."""
    j = np.floor(rng.uniform(0.0, top / (math.pi / 2), n))
    x = j * (math.pi / 2)
    return np.concatenate([x, np.nextafter(x, np.inf), np.nextafter(x, -np.inf)])


@pytest.mark.parametrize("top", [math.pi / 4, 4.0, 50.0, 1e3, 1e6, 1e8, LANE_TRIG_BOUND])
def test_within_the_bound_it_is_libm_to_one_ulp_of_one(top):
    rng = np.random.default_rng(int(top) % 2**31)
    x = rng.uniform(-top, top, 200_000)
    x = np.concatenate([x, _near_quadrants(top, rng, 20_000), -_near_quadrants(top, rng, 20_000)])
    if top == LANE_TRIG_BOUND:  # the boundary itself, and the doubles next to it
        x = np.concatenate([x, [top, -top, np.nextafter(top, 0.0), np.nextafter(-top, 0.0)]])
    sin_error, cos_error = _errors(x)
    assert sin_error <= ABSOLUTE and cos_error <= ABSOLUTE, (top, sin_error, cos_error)


def test_the_polynomials_alone_are_within_half_an_ulp_relative_near_zero():
    x = np.geomspace(1e-300, math.pi / 4, 100_000)
    sin, cos = np.empty_like(x), np.empty_like(x)
    lane_sincos_array(np.concatenate([x]), sin, cos)
    assert np.max(np.abs(sin / np.sin(x) - 1.0)) <= 2.3e-16
    np.testing.assert_array_equal(lane_sincos_array_of(0.0), (0.0, 1.0))


def lane_sincos_array_of(value: float) -> tuple[float, float]:
    sin, cos = np.empty(1), np.empty(1)
    lane_sincos_array(np.array([value]), sin, cos)
    return float(sin[0]), float(cos[0])


def test_non_finite_angles_give_nan_as_libm():
    for value in (math.nan, math.inf, -math.inf):
        assert all(math.isnan(r) for r in lane_sincos_array_of(value))


def test_past_the_bound_the_reduction_is_wrong_so_the_kernels_must_not_use_it():
    """Why the bound is where it is: well past it the exact reduction fails (this is the
    reason a caller needs libm there; a test that fails if the reduction were exact everywhere)."""
    rng = np.random.default_rng(3)
    x = rng.uniform(1e15, 1e16, 10_000)
    sin_error, cos_error = _errors(x)
    assert max(sin_error, cos_error) > 1e-6


def test_lane_floor_is_numpy_floor():
    rng = np.random.default_rng(4)
    x = np.concatenate([rng.uniform(-10, 10, 1000), rng.uniform(-1e17, 1e17, 1000), np.arange(-5.0, 5.0, 0.5),
                        [2.0**51 - 0.5, -(2.0**51) + 0.5, 2.0**52, -0.0, 0.0, math.inf, -math.inf]])
    np.testing.assert_array_equal(lane_floor_array(x), np.floor(x))
    assert math.isnan(lane_floor_array(np.array([math.nan]))[0])


@numba.njit
def lane_floor_array(x):  # noqa: ANN001, ANN201
    """:func:`lane_floor` of each entry (it is inlined into compiled callers only)."""
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = lane_floor(x[i])
    return out
