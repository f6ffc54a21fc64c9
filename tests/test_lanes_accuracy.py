"""The RK4 kernel on SIMD lanes (``integrate_rk4_lanes``, its own sin and cos) against
independent paths: the NumPy closed form stepped by the Python RK4 (libm's sin and cos)
for motions that are not chaotic (1e-12 over 10 s), and, for chaotic ones, the flip map
(agreement defined as the fraction of cells whose first-flip times differ by more than
one step, or that flip in one map only); a motion past the sin and cos's range runs
alone on libm and still agrees."""

from __future__ import annotations

import math

import numpy as np

from twolink_pin import Spring, TwoLinkParameters, load_arm, simulate_batch
from twolink_pin.benchmarks.flip_map import disagreeing_fraction
from twolink_pin.simulation.batch import StepObserver
from twolink_pin.simulation.compiled.two_link import LANE_TRIG_BOUND, LANES


def test_non_chaotic_motions_agree_with_the_numpy_closed_form_to_1e_12_over_10_s():
    arm = load_arm(TwoLinkParameters.paper("slender-rod")).replace(
        springs=(Spring(40.0, 0.3), Spring(15.0, -0.2)), damping=(0.05, 0.02))
    rng = np.random.default_rng(2)
    b = 2 * LANES + 3  # two full blocks and a part-filled one
    q0, v0 = rng.uniform(-0.3, 0.3, (b, 2)), rng.uniform(-0.5, 0.5, (b, 2))
    tau = rng.uniform(-0.5, 0.5, (b, 2))
    kw = dict(dt=1e-3, samples=11, tau=tau, progress=False)
    ours = simulate_batch(arm, q0, v0, 10.0, backend="compiled", **kw)
    ref = simulate_batch(arm, q0, v0, 10.0, backend="closed-form", **kw)
    for field in ("q", "v", "dissipated", "work"):
        scale = max(1.0, float(np.max(np.abs(getattr(ref, field)))))
        assert np.max(np.abs(getattr(ours, field) - getattr(ref, field))) <= 1e-12 * scale, field
    assert np.max(np.abs(ours.energy.total - ref.energy.total)) <= 1e-12 * max(1.0, np.max(np.abs(ref.energy.total)))


def test_the_flip_map_agrees_but_for_a_small_fraction_of_chaotic_cells():
    arm = load_arm(TwoLinkParameters.paper("printed"))
    n = 24
    g1, g2 = np.meshgrid(np.linspace(-math.pi, math.pi, n), np.linspace(-math.pi, math.pi, n), indexing="ij")
    q0 = np.stack([g1.ravel(), g2.ravel()], axis=1)
    v0 = np.zeros_like(q0)
    maps = {}
    for backend in ("compiled", "closed-form"):
        observer = StepObserver(q0, v0, peaks=False)
        simulate_batch(arm, q0, v0, 10.0, dt=0.01, samples=2, observe=observer, backend=backend, progress=False)
        maps[backend] = np.nanmin(observer.flip_time, axis=1)
    fraction = disagreeing_fraction(maps["compiled"], maps["closed-form"], 0.01)
    assert np.sum(~np.isnan(maps["closed-form"])) > n * n // 4  # the map has flips to disagree on
    assert fraction <= 0.02, fraction


def test_the_agreement_measure_counts_cells_off_by_more_than_a_step():
    a = np.array([1.0, 2.0, np.nan, 3.0, np.nan])
    assert disagreeing_fraction(a, a, 0.01) == 0.0
    assert disagreeing_fraction(a, a + np.array([0.005, 0.0, 0.0, 0.0, 0.0]), 0.01) == 0.0
    assert disagreeing_fraction(a, a + np.array([0.02, 0.0, 0.0, 0.0, 0.0]), 0.01) == 0.2
    assert disagreeing_fraction(a, np.array([1.0, 2.0, 5.0, np.nan, np.nan]), 0.01) == 0.4


def test_a_motion_past_the_sin_and_cos_range_runs_alone_on_libm_and_agrees():
    arm = load_arm(TwoLinkParameters.paper("slender-rod"))
    q0 = np.array([[LANE_TRIG_BOUND - 50.0, 0.3], [0.1, 0.2], [-LANE_TRIG_BOUND + 0.5, 0.0]])
    v0 = np.array([[1000.0, 0.0], [0.0, 0.0], [-1000.0, 0.0]])
    kw = dict(dt=1e-3, samples=3, progress=False)
    ours = simulate_batch(arm, q0, v0, 0.1, backend="compiled", **kw)
    ref = simulate_batch(arm, q0, v0, 0.1, backend="closed-form", **kw)
    assert np.all(np.abs(ours.q[-1, [0, 2], 0]) > LANE_TRIG_BOUND)  # they did cross
    np.testing.assert_allclose(ours.q, ref.q, rtol=1e-14, atol=0)
    np.testing.assert_allclose(ours.v, ref.v, rtol=0, atol=1e-9 * np.max(np.abs(ref.v)))
