"""Prescribed motions check their sizes and rates before allocating: the sample and pose
limits and their keyword, exact pose-grid counts, durations whose rates overflow."""

from __future__ import annotations

import numpy as np
import pytest

from twolink_pin.analysis import motions
from twolink_pin.errors import StateError


def test_a_pose_grid_is_counted_exactly_before_it_is_made():
    with pytest.raises(StateError, match="1000000000 x 1000000000 has 1000000000000000000 poses"):
        motions.pose_grid([[0.0, 1.0], [0.0, 1.0]], 10**9)
    with pytest.raises(StateError, match="over the limit of 99"):
        motions.pose_grid([[0.0, 1.0], [0.0, 1.0]], [10, 10], max_samples=99)
    assert len(motions.pose_grid([[0.0, 1.0], [0.0, 1.0]], [10, 10], max_samples=100)) == 100


def test_the_sample_limit_and_its_keyword():
    with pytest.raises(StateError, match=r"samples = 1000001 is over the limit of 1000000"):
        motions.quintic([0.0], [1.0], 1.0, samples=motions.MAX_SAMPLES + 1)
    assert len(motions.quintic([0.0], [1.0], 1.0, samples=20, max_samples=20)) == 20
    with pytest.raises(StateError, match="needs 5e\\+09 samples"):
        motions.sinusoid([0.0], 1.0, 1e6, 100.0)
    with pytest.raises(StateError, match="poses = 11 is over the limit of 10"):
        motions.poses(np.zeros((11, 2)), max_samples=10)


def test_rates_that_overflow_are_refused_naming_the_argument():
    with pytest.raises(StateError, match="duration = 1e-300 makes the quintic's peak"):
        motions.quintic([0.0, 0.0], [1.0, 0.0], 1e-300)
    with pytest.raises(StateError, match="frequency_hz = 1e\\+300"):
        motions.sinusoid([0.0], 1.0, 1e300, 1.0)


def test_a_very_slow_quintic_is_computed_without_overflow():
    m = motions.quintic([0.0, 0.0], [1.0, 0.0], 1e300, samples=11)
    assert np.all(np.isfinite(m.a)) and np.max(np.abs(m.v)) == pytest.approx(1.875e-300, rel=1e-12)
    assert m.q[-1].tolist() == [1.0, 0.0]
