"""The closed form of docs/model.md §2 against a sympy Euler-Lagrange derivation from
positions (twolink_pin.reference.symbolic): this is what proves the corrected equations."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from twolink_pin.reference import closed_form as cf
from twolink_pin.reference.symbolic import derive_equations, errata_evidence

from .conftest import random_parameters, random_springs


@pytest.fixture(scope="module")
def model():
    return derive_equations()


def _values(model, p, springs, damping, q, v, a):
    s = model.symbols
    return {
        s["l1"]: p.l1, s["l2"]: p.l2, s["m1"]: p.m1, s["m2"]: p.m2, s["lc1"]: p.lc1, s["lc2"]: p.lc2,
        s["I1"]: p.I1, s["I2"]: p.I2, s["g"]: p.g,
        s["k1"]: springs[0].stiffness, s["k2"]: springs[1].stiffness,
        s["q01"]: springs[0].rest_angle, s["q02"]: springs[1].rest_angle,
        s["d1"]: damping[0], s["d2"]: damping[1],
        s["q1"]: q[0], s["q2"]: q[1], s["dq1"]: v[0], s["dq2"]: v[1], s["ddq1"]: a[0], s["ddq2"]: a[1],
    }


def _num(expr, values) -> np.ndarray:
    return np.array(sp.Matrix(expr).subs(values).evalf(30), dtype=float).reshape(sp.Matrix(expr).shape)


def test_closed_form_matches_the_euler_lagrange_derivation(model, rng) -> None:
    worst = 0.0
    for _ in range(12):
        p = random_parameters(rng)
        springs = random_springs(rng)
        damping = rng.uniform(0.0, 3.0, size=2)
        q, v, a = rng.uniform(-4, 4, 2), rng.uniform(-5, 5, 2), rng.uniform(-10, 10, 2)
        vals = _values(model, p, springs, damping, q, v, a)
        k = [s.stiffness for s in springs]
        q0 = [s.rest_angle for s in springs]
        pairs = [
            (cf.mass_matrix(p, q), _num(model.mass_matrix, vals)),
            (cf.coriolis_vector(p, q, v), _num(model.coriolis, vals).ravel()),
            (cf.gravity_torque(p, q), _num(model.gravity_torque, vals).ravel()),
            (-cf.spring_torque(q, k, q0), _num(model.spring_torque_term, vals).ravel()),
            (
                cf.inverse_dynamics(p, q, v, a, stiffness=k, rest_angle=q0, damping=damping),
                _num(model.lhs, vals).ravel(),
            ),
        ]
        e = cf.energy(p, q, v, stiffness=k, rest_angle=q0)
        pairs += [
            (np.array([e.kinetic]), np.array([float(model.kinetic.subs(vals))])),
            (np.array([e.gravity]), np.array([float(model.gravity.subs(vals))])),
            (np.array([e.spring]), np.array([float(model.spring.subs(vals))])),
        ]
        for ours, reference in pairs:
            scale = max(1.0, float(np.max(np.abs(reference))))
            err = float(np.max(np.abs(ours - reference))) / scale
            worst = max(worst, err)
    assert worst < 1e-13, worst


def test_closed_form_coriolis_matrix_is_christoffel(rng) -> None:
    # dM/dt - 2 C is skew-symmetric, and C v is the Coriolis vector.
    p = random_parameters(rng)
    q, v = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
    c = cf.coriolis_matrix(p, q, v)
    np.testing.assert_allclose(c @ v, cf.coriolis_vector(p, q, v), rtol=1e-13, atol=1e-13)
    h = 1e-6
    mdot = (cf.mass_matrix(p, q + h * v) - cf.mass_matrix(p, q - h * v)) / (2 * h)
    skew = mdot - 2 * c
    np.testing.assert_allclose(skew, -skew.T, atol=1e-8)


def test_closed_form_broadcasts_over_a_batch(rng) -> None:
    p = random_parameters(rng)
    q, v = rng.uniform(-3, 3, (5, 3, 2)), rng.uniform(-3, 3, (5, 3, 2))
    a = cf.forward_dynamics(p, q, v, stiffness=[2.0, 3.0], rest_angle=[0.1, 0.2], damping=[0.5, 0.1])
    assert a.shape == (5, 3, 2)
    one = cf.forward_dynamics(p, q[2, 1], v[2, 1], stiffness=[2.0, 3.0], rest_angle=[0.1, 0.2], damping=[0.5, 0.1])
    np.testing.assert_allclose(a[2, 1], one, rtol=1e-15)


def test_closed_form_forward_and_inverse_dynamics_are_inverse(rng) -> None:
    p = random_parameters(rng)
    q, v, tau = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2), rng.uniform(-9, 9, 2)
    kw = dict(stiffness=[5.0, 1.0], rest_angle=[0.3, -0.2], damping=[0.2, 0.4])
    a = cf.forward_dynamics(p, q, v, tau, **kw)
    np.testing.assert_allclose(cf.inverse_dynamics(p, q, v, a, **kw), tau, rtol=1e-12, atol=1e-12)


def test_errata_1_to_3_are_shown_by_the_derivation() -> None:
    evidence = {e["erratum"]: e for e in errata_evidence()}
    assert set(evidence) == {1, 2, 3}
    # Erratum 1: printed kinetic energy differs at the paper's lc = 0.5 m.
    assert evidence[1]["paper_wrong"] and evidence[1]["at_paper_values"] != 0.0
    # Erratum 2: the stray m2 is wrong in general but vanishes at the paper's m2 = 1 kg.
    assert evidence[2]["paper_wrong"] and evidence[2]["at_paper_values"] == 0.0
    assert "(m2 - 1)" in evidence[2]["difference"]
    # Erratum 3: the derived spring term is +k (q - q0) (restoring), the printed one -k q.
    assert evidence[3]["paper_wrong"]
    model = derive_equations()
    sym = model.symbols
    expected = sp.Matrix([sym["k1"] * (sym["q1"] - sym["q01"]), sym["k2"] * (sym["q2"] - sym["q02"])])
    assert (model.spring_torque_term - expected).applyfunc(sp.simplify) == sp.zeros(2, 1)
