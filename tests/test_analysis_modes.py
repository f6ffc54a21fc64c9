"""Linearisation, modes and RK4 step advice against finite differences, simulation and closed forms."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from twolink_pin import PhysicsWarning, StateError, TwoLinkParameters, load_arm
from twolink_pin.analysis import (
    check_time_step,
    find_equilibria,
    linearise,
    modal_analysis,
    rk4_stability_radius,
    time_step_advice,
)
from twolink_pin.model.parameters import Spring
from twolink_pin.reproduce.shipped import PAPER_SPRINGS
from twolink_pin.simulation.motion import simulate
from twolink_pin.simulation.time_step import rk4_amplification

from .analysis_models import pendulum_urdf

PAPER = TwoLinkParameters.paper("printed")
UPRIGHT = np.array([math.pi / 2, 0.0])


def _fd_jacobian(f, x, eps=1e-6):
    return np.column_stack([(f(x + eps * e) - f(x - eps * e)) / (2 * eps) for e in np.eye(len(x))])


@pytest.mark.parametrize("source", ["paper", "erd:double_pendulum_simple"])
def test_linearisation_matches_finite_differences_of_forward_dynamics(source):
    src = PAPER if source == "paper" else source
    arm = load_arm(src, springs=[Spring(7.0, 0.4), Spring(3.0, -0.8)], damping=[0.3, 0.15])
    rng = np.random.default_rng(0)
    q, v, tau = rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2), rng.uniform(-2, 2, 2)
    lin = linearise(arm, q, v, tau)
    nv = 2

    def f(x):
        return np.concatenate([x[nv:], arm.forward_dynamics(x[:nv], x[nv:], tau)])

    np.testing.assert_allclose(lin.A, _fd_jacobian(f, np.concatenate([q, v])), atol=1e-6)
    b_fd = _fd_jacobian(lambda t: np.concatenate([v, arm.forward_dynamics(q, v, t)]), tau)
    np.testing.assert_allclose(lin.B, b_fd, atol=1e-7)
    np.testing.assert_allclose(lin.drift[nv:], arm.forward_dynamics(q, v, tau))
    assert not lin.is_equilibrium


def test_at_rest_the_stiffness_block_is_minus_inverse_mass_times_hessian():
    arm = load_arm(PAPER, springs=PAPER_SPRINGS)
    q = np.array([0.7, -0.4])
    lin = linearise(arm, q)
    assert lin.is_equilibrium  # held by its default torque
    ma = modal_analysis(arm, q)
    np.testing.assert_allclose(lin.A[2:, :2], -np.linalg.solve(lin.mass_matrix, ma.stiffness), atol=1e-10)


def test_spring_pendulum_frequency_matches_closed_form():
    m, lc, inertia, k = 1.3, 0.4, 0.05, 2.0
    g = 9.81
    arm = load_arm(pendulum_urdf(m=m, lc=lc, inertia=inertia, k=k, q0=-math.pi / 2))
    (eq,) = [e for e in find_equilibria(arm, [(-math.pi, math.pi)]) if e.stable]
    np.testing.assert_allclose(eq.q, [-math.pi / 2], atol=1e-12)
    ma = modal_analysis(arm, eq.q)
    omega = math.sqrt((k + m * g * lc) / (inertia + m * lc**2))
    assert ma.modes[0].frequency_hz == pytest.approx(omega / (2 * math.pi), rel=1e-12)
    assert ma.modes[0].damping_ratio == 0.0


def test_spring_pendulum_damping_ratio_matches_closed_form():
    m, lc, inertia, k, d = 1.3, 0.4, 0.05, 2.0, 0.21
    arm = load_arm(pendulum_urdf(m=m, lc=lc, inertia=inertia, k=k, q0=-math.pi / 2), damping=[d])
    ma = modal_analysis(arm, [-math.pi / 2])
    j = inertia + m * lc**2
    omega = math.sqrt((k + m * 9.81 * lc) / j)
    zeta = d / (2 * j * omega)
    mode = ma.modes[0]
    assert mode.damping_ratio == pytest.approx(zeta, rel=1e-10)
    assert mode.damped_frequency_hz == pytest.approx(omega * math.sqrt(1 - zeta**2) / (2 * math.pi), rel=1e-10)


def _peak_frequency(t, x):
    """Frequency [Hz] of the largest FFT peak of x(t), refined by a parabola on log |X|."""
    x = (x - x.mean()) * np.hanning(len(x))
    n = 8 * len(x)
    spec = np.abs(np.fft.rfft(x, n))
    i = int(np.argmax(spec[1:-1])) + 1
    a, b, c = np.log(spec[i - 1 : i + 2])
    shift = 0.5 * (a - c) / (a - 2 * b + c)
    return (i + shift) / (n * (t[1] - t[0]))


@pytest.mark.parametrize("which", [0, 1])
def test_modes_match_the_frequency_of_a_simulated_small_oscillation(which):
    arm = load_arm(PAPER, springs=PAPER_SPRINGS)
    ma = modal_analysis(arm, UPRIGHT)
    mode = ma.modes[which]
    periods = 25
    t_final = periods * mode.period
    run = simulate(arm, UPRIGHT + 1e-4 * mode.shape, [0.0, 0.0], t_final, samples=40 * periods + 1)
    for j in range(2):
        f = _peak_frequency(run.t, run.q[:, j])
        assert f == pytest.approx(mode.frequency_hz, rel=2e-3)
    # started on a mode shape, the arm keeps that shape: q - q_eq stays parallel to it
    dq = run.q - UPRIGHT
    other = ma.modes[1 - which].shape
    m = ma.linear_model.mass_matrix
    # the other mode's coordinate (M-orthogonal projection) stays tiny
    leak = np.abs(dq @ m @ other) / np.max(np.abs(dq @ m @ mode.shape))
    assert np.max(leak) < 1e-3


def test_unstable_pose_has_a_growing_mode():
    arm = load_arm(PAPER)
    ma = modal_analysis(arm, UPRIGHT)
    assert not ma.stable
    assert all(mode.growth_rate > 0 and mode.frequency_hz == 0 for mode in ma.modes)
    rates = sorted(z.real for z in ma.eigenvalues)
    np.testing.assert_allclose(sorted(mode.growth_rate for mode in ma.modes), rates[2:], rtol=1e-10)


def test_rk4_stability_radius_on_the_axes():
    assert rk4_stability_radius(1j) == pytest.approx(2 * math.sqrt(2), rel=1e-13)
    # negative real axis: the real root of R(z) = 1 other than 0, from numpy's polynomial roots
    roots = np.roots([1 / 24, 1 / 6, 1 / 2, 1, 0])
    real = [r.real for r in roots if abs(r.imag) < 1e-12 and r.real < -1e-9]
    assert rk4_stability_radius(-1.0) == pytest.approx(-min(real), rel=1e-12)
    with pytest.raises(StateError, match="growing eigenvalue"):
        rk4_stability_radius(1.0 + 1j)


@pytest.mark.parametrize("theta", [0.55 * math.pi, 0.75 * math.pi, 0.95 * math.pi])
def test_rk4_radius_is_the_boundary_of_the_stability_polynomial(theta):
    u = complex(math.cos(theta), math.sin(theta))
    r = rk4_stability_radius(u)
    assert abs(rk4_amplification(r * u)) == pytest.approx(1.0, abs=1e-12)
    s = np.linspace(1e-3, r * (1 - 1e-9), 2000)
    assert np.all(np.abs(rk4_amplification(s * u)) <= 1.0 + 1e-12)
    assert abs(rk4_amplification(r * 1.001 * u)) > 1.0


def _rk4_linear(a, x0, h, steps):
    x = x0.copy()
    for _ in range(steps):
        k1 = a @ x
        k2 = a @ (x + 0.5 * h * k1)
        k3 = a @ (x + 0.5 * h * k2)
        k4 = a @ (x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def test_largest_stable_step_separates_bounded_from_blowing_up_rk4():
    arm = load_arm(PAPER, springs=PAPER_SPRINGS, damping=[0.2, 0.1])
    advice = time_step_advice(arm, UPRIGHT)
    a = linearise(arm, UPRIGHT).A
    x0 = np.array([1e-3, 1e-3, 0.0, 0.0])
    below = _rk4_linear(a, x0, 0.99 * advice.max_stable_step, 3000)
    above = _rk4_linear(a, x0, 1.01 * advice.max_stable_step, 3000)
    assert np.max(np.abs(below)) < np.max(np.abs(x0)) * 10
    assert np.max(np.abs(above)) > np.max(np.abs(x0)) * 10


def test_accurate_step_meets_its_accuracy_over_one_period():
    arm = load_arm(PAPER, springs=PAPER_SPRINGS)
    advice = time_step_advice(arm, UPRIGHT, accuracy=1e-4)
    ma = modal_analysis(arm, UPRIGHT)
    fast = ma.modes[-1]
    a = linearise(arm, UPRIGHT).A
    lam, vec = np.linalg.eig(a)
    j = int(np.argmin(np.abs(lam - fast.eigenvalue)))
    x0 = np.concatenate([1e-3 * fast.shape, [0.0, 0.0]])
    w0 = np.linalg.solve(vec, x0)[j]
    period = 2 * math.pi / abs(lam[j])
    for h, ok in ((advice.accurate_step, True), (2 * advice.accurate_step, False)):
        steps = round(period / h)
        h = period / steps  # land exactly on one period
        w = np.linalg.solve(vec, _rk4_linear(a, x0, h, steps))[j]
        err = abs(w / (w0 * np.exp(lam[j] * period)) - 1)  # modal coordinate against the exact solution
        assert (err <= 1.2e-4) == ok, (h, err)


def test_check_time_step_warns_only_when_too_coarse():
    arm = load_arm(PAPER, springs=PAPER_SPRINGS)
    advice = time_step_advice(arm, UPRIGHT)
    with pytest.warns(PhysicsWarning, match="exceeds the largest stable RK4 step"):
        check_time_step(arm, 1.1 * advice.max_stable_step, UPRIGHT)
    with pytest.warns(PhysicsWarning, match="too coarse for the fastest mode"):
        check_time_step(arm, 0.9 * advice.max_stable_step, np.tile(UPRIGHT, (40, 1)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_time_step(arm, 1e-3, UPRIGHT)
        check_time_step(arm, 1e-3)
    with pytest.raises(StateError, match="dt must be finite and > 0"):
        check_time_step(arm, 0.0)
    with pytest.raises(StateError, match=r"q must have shape \(2,\) or \(B, 2\)"):
        check_time_step(arm, 1e-3, np.zeros((3, 3)))


def test_damping_ratio_matches_the_decay_of_a_simulated_oscillation():
    # non-proportional damping on the two-link arm: the decay rate -Re(lambda) of the slow
    # mode is read off the peaks of a simulated free oscillation started on its shape
    arm = load_arm(PAPER, springs=PAPER_SPRINGS, damping=[0.4, 0.05])
    ma = modal_analysis(arm, UPRIGHT)
    mode = ma.modes[0]
    sigma = -mode.eigenvalue.real
    t_final = 12 / mode.damped_frequency_hz
    run = simulate(arm, UPRIGHT + 1e-4 * mode.shape, [0.0, 0.0], t_final, samples=4001)
    x = run.q[:, 1] - UPRIGHT[1]
    # the fast mode (excited a little because the damping couples the modes) decays faster; skip 3 periods
    settled = run.t > 3 / mode.damped_frequency_hz
    peaks = [i for i in range(1, len(x) - 1) if x[i] > x[i - 1] and x[i] >= x[i + 1] and settled[i]]
    slope = np.polyfit(run.t[peaks], np.log(x[peaks]), 1)[0]
    assert -slope == pytest.approx(sigma, rel=5e-3)
    assert mode.damping_ratio == pytest.approx(sigma / abs(mode.eigenvalue))


def test_a_conjugate_pair_is_advised_once_and_an_unpaired_member_is_kept() -> None:
    """The step advice of a real matrix's eigenvalues is that of their upper members:
    |R(conj z)| = |R(z)|, so leaving the lower member of each pair out changes nothing,
    while a lone lower eigenvalue (no conjugate given) still counts."""
    from twolink_pin.simulation.time_step import advice_from_eigenvalues

    pairs = advice_from_eigenvalues([-0.1 + 30j, -0.1 - 30j, -2 + 5j, -2 - 5j])
    upper = advice_from_eigenvalues([-0.1 + 30j, -2 + 5j])
    lone = advice_from_eigenvalues([-0.1 - 30j, -2 + 5j])
    assert (pairs.max_stable_step, pairs.accurate_step) == (upper.max_stable_step, upper.accurate_step)
    assert (lone.max_stable_step, lone.accurate_step) == (upper.max_stable_step, upper.accurate_step)
    assert lone.limiting_eigenvalue == -0.1 - 30j
    # Independent: on the imaginary axis RK4 is stable up to |h lambda| = 2 sqrt(2).
    assert advice_from_eigenvalues([30j, -30j]).max_stable_step == pytest.approx(2 * 2**0.5 / 30, rel=1e-12)
