"""The fixed-step kernel on SIMD lanes (``integrate_lanes``, its own sin and cos), every
method, against independent paths: the NumPy closed form stepped by the Python
integrators (libm's sin and cos) for motions that are not chaotic (1e-12 over 10 s); a
hand-computed truth, each method's known one-step map on a linear arm (the Taylor
polynomial of its order; symplectic Euler's kick then drift); for chaotic motions the flip
map (agreement defined as the fraction of cells whose first-flip times differ by more
than one step, or that flip in one map only); a motion past the sin and cos's range runs
again on libm and still agrees."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_pin import Spring, TwoLinkParameters, load_arm, simulate_batch
from twolink_pin.benchmarks.flip_map import disagreeing_fraction
from twolink_pin.model.planar import PlanarTwoLink
from twolink_pin.simulation.batch import INTEGRATORS, StepObserver
from twolink_pin.simulation.compiled.batch import integrate
from twolink_pin.simulation.compiled.two_link import LANE_TRIG_BOUND, LANES

METHODS = sorted(INTEGRATORS)


@pytest.mark.parametrize("method", METHODS)
def test_non_chaotic_motions_agree_with_the_numpy_closed_form_to_1e_12_over_10_s(method):
    arm = load_arm(TwoLinkParameters.paper("slender-rod")).replace(
        springs=(Spring(40.0, 0.3), Spring(15.0, -0.2)), damping=(0.05, 0.02))
    rng = np.random.default_rng(2)
    b = 2 * LANES + 3  # two full blocks and a part-filled one
    q0, v0 = rng.uniform(-0.3, 0.3, (b, 2)), rng.uniform(-0.5, 0.5, (b, 2))
    tau = rng.uniform(-0.5, 0.5, (b, 2))
    kw = dict(dt=1e-3, samples=11, tau=tau, method=method, progress=False)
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


@pytest.mark.parametrize("method", METHODS)
def test_a_motion_past_the_sin_and_cos_range_runs_again_on_libm_and_agrees(method):
    arm = load_arm(TwoLinkParameters.paper("slender-rod"))
    q0 = np.array([[LANE_TRIG_BOUND - 50.0, 0.3], [0.1, 0.2], [-LANE_TRIG_BOUND + 0.5, 0.0]])
    v0 = np.array([[1000.0, 0.0], [0.0, 0.0], [-1000.0, 0.0]])
    kw = dict(dt=1e-3 if method == "rk4" else 1e-5, samples=3, method=method, progress=False)  # 1 rad a step: RK4 only
    ours = simulate_batch(arm, q0, v0, 0.1, backend="compiled", **kw)
    ref = simulate_batch(arm, q0, v0, 0.1, backend="closed-form", **kw)
    assert np.all(np.abs(ours.q[-1, [0, 2], 0]) > LANE_TRIG_BOUND)  # they did cross
    np.testing.assert_allclose(ours.q[..., 0], ref.q[..., 0], rtol=1e-14, atol=0)
    np.testing.assert_allclose(ours.q[..., 1], ref.q[..., 1], rtol=0, atol=1e-10)  # 1e4 steps of fused multiply-adds
    np.testing.assert_allclose(ours.v, ref.v, rtol=0, atol=1e-9 * np.max(np.abs(ref.v)))


# A linear arm: no gravity, no coupling (a = 0), so M q'' = -K (q - r) - D q' + tau with
# M = [[2, 1], [1, 1]]: z' = L z for z = (q, q', 1), and one step of each method is a
# known polynomial in h L (any explicit method of order p with p <= 4 stages gives the
# Taylor polynomial of degree p), symplectic Euler the kick (v) then the drift (q).
_M = np.array([[2.0, 1.0], [1.0, 1.0]])
_K, _R, _D = np.array([3.0, 2.0]), np.array([0.2, -0.1]), np.array([0.3, 0.1])
_LINEAR = PlanarTwoLink(m11_0=2.0, a=0.0, b=1.0, delta=0.0, s=1.0, g1=0.0, phi1=0.0, g2=0.0, phi2=0.0, V0=0.0,
                        k1=_K[0], k2=_K[1], r1=_R[0], r2=_R[1], d1=_D[0], d2=_D[1]).packed()


def _one_step_map(method: str, h: float, tau: np.ndarray) -> np.ndarray:
    m_inv = np.linalg.inv(_M)
    hl = np.zeros((5, 5))
    hl[0:2, 2:4] = h * np.eye(2)
    hl[2:4, 0:2] = -h * m_inv @ np.diag(_K)
    hl[2:4, 2:4] = -h * m_inv @ np.diag(_D)
    hl[2:4, 4] = h * m_inv @ (_K * _R + tau)
    eye = np.eye(5)
    if method == "semi-implicit-euler":
        kick, drift = eye.copy(), eye.copy()
        kick[2:4] += hl[2:4]
        drift[0:2] += hl[0:2]
        return drift @ kick
    order = INTEGRATORS[method].order
    return sum((np.linalg.matrix_power(hl, n) / math.factorial(n) for n in range(order + 1)), np.zeros((5, 5)))


def _linear_truth(method: str, h: float, steps: int, q0: np.ndarray, v0: np.ndarray, tau: np.ndarray):
    z = np.stack([np.concatenate([q0[i], v0[i], [1.0]]) for i in range(q0.shape[0])])
    for i in range(z.shape[0]):
        z[i] = np.linalg.matrix_power(_one_step_map(method, h, tau[i]), steps) @ z[i]
    return z[:, 0:2], z[:, 2:4]


def _linear_rates(tau: np.ndarray):
    def rates(q: np.ndarray, v: np.ndarray):
        return np.linalg.solve(_M, (-_K * (q - _R) - _D * v + tau).T).T, None
    return rates


@pytest.mark.parametrize("method", METHODS)
def test_each_method_takes_its_known_step_on_a_linear_arm_in_python_and_on_the_lanes(method):
    rng = np.random.default_rng(7)
    b, h, steps = LANES + 3, 0.05, 3  # a full block and a part-filled one; steps large enough to tell methods apart
    q0, v0, tau = rng.uniform(-1, 1, (b, 2)), rng.uniform(-1, 1, (b, 2)), rng.uniform(-1, 1, (b, 2))
    q_true, v_true = _linear_truth(method, h, steps, q0, v0, tau)
    lanes = integrate(_LINEAR, q0, v0, method=method, steps=steps, stride=steps, t_final=steps * h, tau=tau)
    q, v, rates = q0, v0, _linear_rates(tau)
    for _ in range(steps):
        q, v, _w = INTEGRATORS[method].step(rates, q, v, None, h)
    for q_ours, v_ours in ((lanes.q[-1], lanes.v[-1]), (q, v)):
        np.testing.assert_allclose(q_ours, q_true, rtol=0, atol=1e-14)
        np.testing.assert_allclose(v_ours, v_true, rtol=0, atol=1e-14)
    others = [m for m in METHODS if m != method]  # the truth tells the methods apart at this step
    assert all(np.max(np.abs(_linear_truth(m, h, steps, q0, v0, tau)[0] - q_true)) > 1e-6 for m in others)
