"""Pinocchio's model (through Arm) against the closed form of docs/model.md §2, for
random parameters and states, springs with rest angles and damping included."""

from __future__ import annotations

import numpy as np
import pytest

from twolink_pin import Spring, TwoLinkParameters, load_arm
from twolink_pin.reference import closed_form as cf
from twolink_pin.reproduce.shipped import shipped_urdf_path

from .conftest import random_parameters, random_springs

N_ARMS = 15
N_STATES = 8


def _rel(ours: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(np.asarray(ours) - ref)) / max(1.0, float(np.max(np.abs(ref)))))


def _cases(rng):
    for _ in range(N_ARMS):
        p = random_parameters(rng)
        springs = random_springs(rng)
        damping = rng.uniform(0.0, 2.0, size=2)
        arm = load_arm(p, springs=list(springs), damping=list(damping))
        kw = dict(stiffness=[s.stiffness for s in springs], rest_angle=[s.rest_angle for s in springs])
        for _ in range(N_STATES):
            q = rng.uniform(-2 * np.pi, 2 * np.pi, 2)
            v = rng.uniform(-6, 6, 2)
            yield p, arm, kw, damping, q, v


def test_mass_matrix_coriolis_gravity_match(rng) -> None:
    worst = {"M": 0.0, "Cv": 0.0, "C": 0.0, "G": 0.0}
    for p, arm, _, _, q, v in _cases(rng):
        worst["M"] = max(worst["M"], _rel(arm.mass_matrix(q), cf.mass_matrix(p, q)))
        worst["Cv"] = max(worst["Cv"], _rel(arm.coriolis_matrix(q, v) @ v, cf.coriolis_vector(p, q, v)))
        worst["C"] = max(worst["C"], _rel(arm.coriolis_matrix(q, v), cf.coriolis_matrix(p, q, v)))
        worst["G"] = max(worst["G"], _rel(arm.gravity_torque(q), cf.gravity_torque(p, q)))
    assert max(worst.values()) < 1e-12, worst


def test_forward_and_inverse_dynamics_match_with_springs_and_damping(rng) -> None:
    worst_fd = worst_id = 0.0
    for p, arm, kw, damping, q, v in _cases(rng):
        tau = rng.uniform(-20, 20, 2)
        a_ref = cf.forward_dynamics(p, q, v, tau, damping=damping, **kw)
        worst_fd = max(worst_fd, _rel(arm.forward_dynamics(q, v, tau), a_ref))
        a = rng.uniform(-10, 10, 2)
        tau_ref = cf.inverse_dynamics(p, q, v, a, damping=damping, **kw)
        worst_id = max(worst_id, _rel(arm.inverse_dynamics(q, v, a), tau_ref))
    assert worst_fd < 1e-11 and worst_id < 1e-12, (worst_fd, worst_id)


def test_energies_match(rng) -> None:
    worst = 0.0
    for p, arm, kw, _, q, v in _cases(rng):
        ours = arm.energy(q, v)
        ref = cf.energy(p, q, v, **kw)
        for a, b in zip(ours, ref):
            worst = max(worst, abs(a - float(b)) / max(1.0, abs(float(b))))
    assert worst < 1e-12, worst


def test_joint_and_tip_positions_match_and_lie_in_the_xz_plane(rng) -> None:
    for p, arm, _, _, q, _ in _cases(rng):
        points = arm.joint_positions(q)
        ref = cf.joint_positions(p, q)
        np.testing.assert_allclose(points[:, [0, 2]], ref, rtol=0, atol=1e-12)
        np.testing.assert_allclose(points[:, 1], 0.0, atol=1e-12)


def test_inverse_dynamics_undoes_forward_dynamics(rng) -> None:
    for _, arm, _, _, q, v in _cases(rng):
        tau = rng.uniform(-30, 30, 2)
        round_trip = arm.inverse_dynamics(q, v, arm.forward_dynamics(q, v, tau))
        np.testing.assert_allclose(round_trip, tau, rtol=1e-11, atol=1e-10)


def _fd_jacobian(f, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h
        cols.append((f(x + e) - f(x - e)) / (2 * h))
    return np.array(cols).T


def test_forward_dynamics_derivatives_match_finite_differences(rng) -> None:
    count = 0
    for _, arm, _, _, q, v in _cases(rng):
        tau = rng.uniform(-10, 10, 2)
        da_dq, da_dv, da_dtau = arm.forward_dynamics_derivatives(q, v, tau)
        for ours, fd in (
            (da_dq, _fd_jacobian(lambda x: arm.forward_dynamics(x, v, tau), q)),
            (da_dv, _fd_jacobian(lambda x: arm.forward_dynamics(q, x, tau), v)),
            (da_dtau, _fd_jacobian(lambda x: arm.forward_dynamics(q, v, x), tau)),
        ):
            np.testing.assert_allclose(ours, fd, rtol=1e-6, atol=1e-6 * max(1.0, np.abs(fd).max()))
        count += 1
    assert count == N_ARMS * N_STATES


def test_derivatives_include_the_spring_and_damper() -> None:
    # With gravity off and the arm at rest, da/dq = -M^-1 K and da/dv = -M^-1 D exactly.
    p = TwoLinkParameters.paper("printed").replace(g=0.0)
    arm = load_arm(p, springs=[Spring(7.0, 0.4), Spring(3.0, -0.2)], damping=[0.5, 1.5])
    q = np.array([0.4, -0.2])
    da_dq, da_dv, minv = arm.forward_dynamics_derivatives(q, np.zeros(2))
    minv_ref = np.linalg.inv(cf.mass_matrix(p, q))
    np.testing.assert_allclose(minv, minv_ref, rtol=1e-13)
    np.testing.assert_allclose(da_dq, -minv_ref @ np.diag([7.0, 3.0]), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(da_dv, -minv_ref @ np.diag([0.5, 1.5]), rtol=1e-12, atol=1e-14)


def test_paper_initial_energy_from_the_shipped_urdf() -> None:
    # The paper's total energy (docs/model.md §4): 17.4636 J at q = (pi/3, pi/4), rest, with g = 9.8.
    arm = load_arm(shipped_urdf_path("twolink.urdf"), gravity=9.8)
    e = arm.energy([np.pi / 3, np.pi / 4], [0.0, 0.0])
    assert round(e.total, 4) == 17.4636
    assert e.kinetic == 0.0 and e.spring == 0.0


def test_energy_rate_equals_input_power_minus_damping_loss(rng) -> None:
    # Power balance, independent of both models' equations: dE/dt = tau.v - v.D v.
    p = random_parameters(rng)
    springs = random_springs(rng)
    damping = rng.uniform(0.1, 1.0, 2)
    arm = load_arm(p, springs=list(springs), damping=list(damping))
    q, v, tau = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-5, 5, 2)
    a = arm.forward_dynamics(q, v, tau)
    h = 1e-6
    e_plus = arm.energy(q + h * v + 0.5 * h * h * a, v + h * a).total
    e_minus = arm.energy(q - h * v + 0.5 * h * h * a, v - h * a).total
    de_dt = (e_plus - e_minus) / (2 * h)
    assert de_dt == pytest.approx(tau @ v - v @ (damping * v), rel=1e-6, abs=1e-7)
