"""simulate(): conservation, the energy ledger, linearised frequencies, agreement with an
independent SciPy integration of the closed form, and failure reporting."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

from tests.conftest import random_parameters, random_springs
from twolink_pin import SimulationError, Spring, StateError, TwoLinkParameters, load_arm, simulate
from twolink_pin.reference import closed_form
from twolink_pin.reproduce.shipped import PAPER_SPRINGS

Q0 = (math.pi / 3, math.pi / 4)


def closed_form_run(p, q0, v0, t, *, stiffness=None, rest=None, damping=None):
    """The equations of docs/model.md §2 integrated with solve_ivp, independently of simulate()."""

    def rhs(_t, x):
        a = closed_form.forward_dynamics(p, x[:2], x[2:], stiffness=stiffness, rest_angle=rest, damping=damping)
        return np.concatenate([x[2:], a])

    sol = scipy.integrate.solve_ivp(rhs, (0.0, t[-1]), np.concatenate([q0, v0]), method="DOP853",
                                    t_eval=t, rtol=1e-12, atol=1e-12)
    assert sol.success
    return sol.y[:2].T, sol.y[2:].T


def test_energy_conserved_over_the_papers_run_at_default_tolerances():
    p = TwoLinkParameters.paper("printed")
    tr = simulate(load_arm(p), Q0, (0, 0), 10.0, samples=921)
    assert tr.success and len(tr) == 921
    energy = closed_form.energy(p, tr.q, tr.v)  # recomputed independently of the Arm
    e = energy.total
    # Relative to the energy scale of the motion, max(|E(0)|, max T): E(0) alone depends on
    # where V = 0 is put (here E(0) = 17.5 J while T reaches 36.8 J).
    scale = max(abs(e[0]), np.max(energy.kinetic))
    assert np.max(np.abs(e - e[0])) / scale <= 1e-9
    assert tr.energy_drift() <= 1e-9


def test_ledger_balances_with_damping_and_an_input_torque():
    arm = load_arm(TwoLinkParameters.paper("slender-rod"), springs=[Spring(5.0, 0.3), Spring(2.0, -0.1)],
                   damping=[0.3, 0.15])
    tau = lambda t, q, v: np.array([1.5 * np.sin(2.0 * t), -0.4 * np.cos(3.0 * t)])  # noqa: E731
    tr = simulate(arm, Q0, (0.5, -1.0), 5.0, samples=5001, torque=tau)
    assert tr.energy_drift() <= 1e-8
    assert tr.dissipated[-1] > 1.0 and abs(tr.input_work[-1]) > 0.1  # both terms matter
    # The ledger states against quadrature of their integrands over the samples.
    d = arm.damping
    power_d = np.sum(d * tr.v**2, axis=1)
    power_tau = np.sum(tr.tau * tr.v, axis=1)
    assert np.allclose(tr.tau, [tau(t, None, None) for t in tr.t], rtol=0, atol=1e-15)
    assert scipy.integrate.simpson(power_d, x=tr.t) == pytest.approx(tr.dissipated[-1], rel=1e-6)
    assert scipy.integrate.simpson(power_tau, x=tr.t) == pytest.approx(tr.input_work[-1], rel=1e-6)


def test_small_oscillation_runs_at_the_linearised_frequencies():
    p = TwoLinkParameters.paper("printed")
    arm = load_arm(p, springs=list(PAPER_SPRINGS))
    q_eq = np.array([math.pi / 2, 0.0])  # G(q_eq) = 0 and the springs are at rest
    k = np.array([s.stiffness for s in PAPER_SPRINGS])
    # dG/dq written out from docs/model.md §2, at q_eq.
    a, b = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g, p.m2 * p.lc2 * p.g
    s1, s12 = math.sin(q_eq[0]), math.sin(q_eq.sum())
    dg = np.array([[-a * s1 - b * s12, -b * s12], [-b * s12, -b * s12]])
    m = closed_form.mass_matrix(p, q_eq)
    w2, modes = np.linalg.eig(np.linalg.solve(m, np.diag(k) + dg))
    assert np.all(w2.real > 0)
    for i in range(2):
        omega = math.sqrt(w2[i].real)
        mode = modes[:, i].real / np.max(np.abs(modes[:, i].real))
        periods = 12
        t_final = periods * 2 * math.pi / omega
        tr = simulate(arm, q_eq + 1e-4 * mode, (0, 0), t_final, samples=20001)
        x = tr.q[:, int(np.argmax(np.abs(mode)))] - q_eq[int(np.argmax(np.abs(mode)))]
        idx = np.flatnonzero(np.sign(x[:-1]) != np.sign(x[1:]))
        crossings = tr.t[idx] - x[idx] * (tr.t[idx + 1] - tr.t[idx]) / (x[idx + 1] - x[idx])
        measured = math.pi / np.mean(np.diff(crossings))  # half a period between crossings
        assert measured == pytest.approx(omega, rel=1e-4)


@pytest.mark.parametrize("reading", ["printed", "slender-rod"])
def test_papers_run_matches_an_independent_closed_form_integration_up_to_the_horizon(reading):
    p = TwoLinkParameters.paper(reading)
    t = np.linspace(0.0, 4.0, 401)  # within the predictability horizon (> 12 s from 1e-9 errors)
    tr = simulate(load_arm(p), Q0, (0, 0), 4.0, t_eval=t)
    q, v = closed_form_run(p, np.array(Q0), np.zeros(2), t)
    assert np.max(np.abs(tr.q - q)) < 1e-7
    assert np.max(np.abs(tr.v - v)) < 1e-6


def test_arms_with_springs_rest_angles_and_damping_match_the_closed_form(rng):
    for _ in range(3):
        p = random_parameters(rng)
        springs = random_springs(rng)
        damping = rng.uniform(0.0, 1.0, size=2)
        arm = load_arm(p, springs=list(springs), damping=damping)
        q0, v0 = rng.uniform(-2, 2, size=2), rng.uniform(-1, 1, size=2)
        t = np.linspace(0.0, 2.0, 201)
        tr = simulate(arm, q0, v0, 2.0, t_eval=t)
        q, v = closed_form_run(p, q0, v0, t, stiffness=[s.stiffness for s in springs],
                               rest=[s.rest_angle for s in springs], damping=damping)
        assert np.max(np.abs(tr.q - q)) < 1e-7 * max(1.0, np.max(np.abs(q)))
        assert np.max(np.abs(tr.v - v)) < 1e-6 * max(1.0, np.max(np.abs(v)))


def test_sampled_accelerations_and_energies_are_the_arms():
    arm = load_arm(TwoLinkParameters.paper("point-mass"), springs=[Spring(4.0, 0.5), Spring(1.0, -0.3)],
                   damping=[0.2, 0.1])
    tau = lambda t, q, v: np.array([np.cos(t), 0.5])  # noqa: E731
    tr = simulate(arm, Q0, (0, 0), 1.0, samples=21, torque=tau)
    for i in range(len(tr)):
        assert np.allclose(tr.a[i], arm.forward_dynamics(tr.q[i], tr.v[i], tr.tau[i]), rtol=1e-13, atol=1e-12)
        e = arm.energy(tr.q[i], tr.v[i])
        assert [x[i] for x in tr.energy] == pytest.approx(list(e), rel=1e-13, abs=1e-13)


def test_samples_are_evenly_spaced_and_include_both_ends():
    tr = simulate(load_arm(TwoLinkParameters.paper("printed")), Q0, (0, 0), 10.0, samples=921)
    assert np.array_equal(tr.t, np.linspace(0.0, 10.0, 921))
    assert np.array_equal(tr.q[0], Q0) and tr.message.startswith("The solver successfully")


def test_non_finite_torque_stops_the_run_naming_time_and_quantity():
    arm = load_arm(TwoLinkParameters.paper("printed"))
    with pytest.raises(SimulationError, match=r"t = 0\.5\d* s: tau became non-finite") as info:
        simulate(arm, (0, 0), (0, 0), 2.0, torque=lambda t, q, v: np.array([np.inf if t > 0.5 else 0.0, 0.0]))
    err = info.value
    assert err.quantity == "tau" and 0.5 < err.time < 0.6
    partial = err.partial
    assert partial is not None and partial.t[-1] <= err.time and not partial.success
    assert np.all(np.isfinite(partial.q)) and np.all(np.isfinite(partial.energy.total))


def test_a_solver_that_gives_up_reports_success_false_without_nan():
    arm = load_arm(TwoLinkParameters.paper("printed"))
    # tau1 = 50 v1^3 makes v1 blow up in finite time: RK45 cannot get past it.
    tr = simulate(arm, (0, 0), (1, 0), 2.0, method="RK45", rtol=1e-6, atol=1e-9,
                  torque=lambda t, q, v: np.array([50.0 * v[0] ** 3, 0.0]))
    assert not tr.success
    assert "step size" in tr.message
    assert tr.t[-1] < 2.0
    assert all(np.all(np.isfinite(x)) for x in (tr.q, tr.v, tr.a, tr.energy.total))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"samples": 5, "t_eval": [0, 1]}, "samples or t_eval"),
        ({"samples": 1}, "samples must be an integer >= 2"),
        ({"t_eval": [0.0, 3.0]}, r"within \[0, 2.0\]"),
        ({"method": "Euler"}, "unknown method 'Euler'"),
        ({"rtol": -1.0}, "rtol must be finite and > 0"),
        ({"atol": True}, "atol must be a number"),
        ({"torque": lambda t, q, v: np.zeros(3)}, r"torque\(t, q, v\) must return shape \(2,\)"),
    ],
)
def test_bad_arguments_raise_state_error(kwargs, match):
    arm = load_arm(TwoLinkParameters.paper("printed"))
    with pytest.raises(StateError, match=match):
        simulate(arm, (0, 0), (0, 0), 2.0, **kwargs)


def test_bad_initial_state_and_time_raise_state_error():
    arm = load_arm(TwoLinkParameters.paper("printed"))
    with pytest.raises(StateError, match=r"q0 must have shape \(2,\)"):
        simulate(arm, (0, 0, 0), (0, 0), 1.0)
    with pytest.raises(StateError, match="v0 has non-finite entries at joint"):
        simulate(arm, (0, 0), (np.nan, 0), 1.0)
    with pytest.raises(StateError, match="t_final must be finite and > 0"):
        simulate(arm, (0, 0), (0, 0), 0.0)
