"""The compiled two-link kernels against their readable references: the closed form
(bit for bit), and MATLAB's ode45 in Python (the same steps, bit for bit)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_pin import TwoLinkParameters
from twolink_pin.errors import SolverError
from twolink_pin.reference import closed_form
from twolink_pin.simulation.compiled.ode45 import ode45_two_link
from twolink_pin.simulation.compiled.two_link import derivative, packed_parameters
from twolink_pin.simulation.matlab import ode45


def _random_arm(rng):
    l1, l2 = rng.uniform(0.3, 2, 2)
    p = TwoLinkParameters(l1=l1, l2=l2, m1=rng.uniform(0.2, 3), m2=rng.uniform(0.2, 3), lc1=rng.uniform(0.1, 1) * l1,
                          lc2=rng.uniform(0.1, 1) * l2, I1=rng.uniform(0, 0.5), I2=rng.uniform(0, 0.5), g=9.81)
    passive = {"stiffness": rng.uniform(0, 20, 2), "rest_angle": rng.uniform(-2, 2, 2),
               "damping": rng.uniform(0, 0.5, 2)}
    return p, passive


def test_the_compiled_derivative_is_the_closed_form_to_the_bit(rng):
    out = np.empty(4)
    for _ in range(50):
        p, passive = _random_arm(rng)
        f = closed_form.state_derivative(p, **passive)
        c = packed_parameters(p, **passive)
        for _ in range(20):
            x = rng.normal(size=4) * 3
            derivative(c, x, out)
            np.testing.assert_array_equal(out, f(0.0, x))
        x = rng.normal(size=4)
        np.testing.assert_allclose(out[2:] if derivative(c, x, out) is None else None,
                                   closed_form.forward_dynamics(p, x[:2], x[2:], **passive), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("case", range(8))
def test_the_compiled_ode45_takes_the_python_solvers_steps(case):
    rng = np.random.default_rng(100 + case)
    p, passive = _random_arm(rng)
    y0 = np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2)])
    rtol = 10.0 ** -rng.uniform(3, 8)
    atol = 10.0 ** -rng.uniform(3, 10)
    options = [{}, {"refine": 1}, {"max_step": 0.05}, {"initial_step": 0.3}, {"refine": 7}][case % 5]
    tspan = [0.0, 3.0] if case != 5 else [2.0, -1.0]  # one run backwards
    ours = ode45_two_link(packed_parameters(p, **passive), tspan, y0, rtol=rtol, atol=atol, **options)
    ref = ode45(closed_form.state_derivative(p, **passive), tspan, y0, rtol=rtol, atol=atol, **options)
    assert (ours.stats.nsteps, ours.stats.nfailed, ours.stats.nfevals) == (ref.stats.nsteps, ref.stats.nfailed,
                                                                           ref.stats.nfevals)
    np.testing.assert_array_equal(ours.t_steps, ref.t_steps)
    np.testing.assert_array_equal(ours.h_steps, ref.h_steps)
    refine = options.get("refine", 4)
    np.testing.assert_array_equal(ours.y[::refine], ref.y[::refine])  # the step ends, to the bit
    np.testing.assert_allclose(ours.t, ref.t, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(ours.y, ref.y, rtol=1e-13, atol=1e-12)  # the interpolant: a loop, not a matmul


def test_the_papers_run_through_the_compiled_solver():
    p = TwoLinkParameters.paper("slender-rod")
    run = ode45_two_link(packed_parameters(p), [0, 10], [math.pi / 3, math.pi / 4, 0, 0], rtol=1e-4, atol=1e-8)
    assert len(run.t) == 921 and run.stats.nsteps == 230
    assert [round(float(x), 4) for x in run.y[-1, :2]] == [-9.8314, 6.6568]


def test_bad_input_is_refused():
    c = packed_parameters(TwoLinkParameters.paper("printed"))
    y0 = [1.0, 0.5, 0.0, 0.0]
    for kwargs in ({"tspan": [0, 1, 2]}, {"tspan": [1, 1]}, {"y0": [1, 2, 3]}, {"y0": [math.nan, 0, 0, 0]},
                   {"rtol": 0}, {"atol": -1}, {"refine": 0}, {"max_step": 0}, {"equations": "typeset"}):
        args = {"tspan": [0, 1], "y0": y0} | kwargs
        with pytest.raises(SolverError):
            ode45_two_link(c, args.pop("tspan"), args.pop("y0"), **args)
    # det M = m1 lc1^2 m2 lc2^2 + (m2 l1 lc2 sin q2)^2 with no inertia: singular at lc1 = 0, q2 = 0
    bad = TwoLinkParameters(l1=1, l2=1, m1=1, m2=1, lc1=0, lc2=1, I1=0, I2=0, g=9.81)
    with pytest.raises(SolverError, match="non-finite"):
        ode45_two_link(packed_parameters(bad), [0, 1], [0.3, 0.0, 0.0, 0.0])
