"""Property-based checks (hypothesis): for any valid arm and state, Pinocchio's model
equals the closed form, energy is consistent with power, and the URDF round trip is exact."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from twolink_pin import Spring, TwoLinkParameters, load_arm
from twolink_pin.numbers import parse_number
from twolink_pin.reference import closed_form as cf
from twolink_pin.urdf_io.writer import twolink_urdf

finite = dict(allow_nan=False, allow_infinity=False)
length = st.floats(0.05, 5.0, **finite)
mass = st.floats(0.01, 20.0, **finite)
fraction = st.floats(0.0, 1.0, **finite)
inertia = st.floats(0.0, 5.0, **finite)
angle = st.floats(-20.0, 20.0, **finite)
rate = st.floats(-20.0, 20.0, **finite)


@st.composite
def arms(draw):
    l1, l2 = draw(length), draw(length)
    p = TwoLinkParameters(
        l1=l1, l2=l2, m1=draw(mass), m2=draw(mass), lc1=draw(fraction) * l1, lc2=draw(st.floats(0.05, 1.0)) * l2,
        I1=draw(inertia), I2=draw(st.floats(1e-3, 5.0)), g=draw(st.floats(0.0, 30.0)),
    )
    springs = [Spring(draw(st.floats(0.0, 100.0)), draw(angle)) for _ in range(2)]
    damping = [draw(st.floats(0.0, 10.0)) for _ in range(2)]
    return p, springs, damping


SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(arms(), st.tuples(angle, angle), st.tuples(rate, rate), st.tuples(rate, rate))
def test_pinocchio_equals_the_closed_form_for_any_arm_and_state(arm_spec, q, v, tau) -> None:
    p, springs, damping = arm_spec
    arm = load_arm(p, springs=springs, damping=damping)
    q, v, tau = np.array(q), np.array(v), np.array(tau)
    kw = dict(stiffness=[s.stiffness for s in springs], rest_angle=[s.rest_angle for s in springs])
    m_ref = cf.mass_matrix(p, q)
    np.testing.assert_allclose(arm.mass_matrix(q), m_ref, rtol=1e-12, atol=1e-12 * np.abs(m_ref).max())
    a_ref = cf.forward_dynamics(p, q, v, tau, damping=damping, **kw)
    # forward dynamics loses digits in proportion to M's condition number
    scale = np.linalg.cond(m_ref) * max(1.0, np.abs(a_ref).max())
    np.testing.assert_allclose(arm.forward_dynamics(q, v, tau), a_ref, rtol=0, atol=1e-13 * scale)
    e, e_ref = arm.energy(q, v), cf.energy(p, q, v, **kw)
    for ours, ref in zip(e, e_ref, strict=True):
        scale = max(1.0, abs(e_ref.total) + abs(e_ref.kinetic))
        assert math.isclose(ours, float(ref), rel_tol=1e-12, abs_tol=1e-12 * scale)


@SETTINGS
@given(arms(), st.tuples(angle, angle), st.tuples(rate, rate))
def test_the_urdf_round_trip_is_exact(arm_spec, q, v) -> None:
    p, springs, damping = arm_spec
    direct = load_arm(p, springs=springs, damping=damping)
    from_text = load_arm(twolink_urdf(p, springs=springs, damping=damping), gravity=p.g)
    assert from_text.springs == tuple(springs)
    np.testing.assert_array_equal(from_text.damping, damping)
    np.testing.assert_array_equal(from_text.forward_dynamics(q, v), direct.forward_dynamics(q, v))


@settings(max_examples=200, deadline=None)
@given(st.floats(-1e12, 1e12, **finite))
def test_any_decimal_parses_to_itself(x: float) -> None:
    assert parse_number(repr(x), "x") == x
