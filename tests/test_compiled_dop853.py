"""The compiled DOP853 (twolink_pin.simulation.compiled.dop853) against SciPy's DOP853 on the same
problem, and ``simulate``'s compiled path against its SciPy path on Pinocchio."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.integrate

from tests.conftest import random_parameters, random_springs
from twolink_pin import TwoLinkParameters, load_arm, simulate
from twolink_pin.errors import StateError
from twolink_pin.reference.closed_form import state_derivative
from twolink_pin.simulation.compiled.dop853 import DOP_FINISHED, DOP_WORK_LIMIT, dop853_two_link
from twolink_pin.simulation.compiled.two_link import packed_parameters


def _scipy_samples(p, passive, y0, t_final, times, rtol, atol, **options):  # noqa: ANN001, ANN202
    """SciPy's DOP853 on the closed form with the damping ledger, sampled as simulate samples:
    the step's end where a time falls on it, else its dense output."""
    f4 = state_derivative(p, **passive)
    d = np.asarray(passive["damping"], dtype=float)

    def f(t: float, x: np.ndarray) -> np.ndarray:
        out = np.empty(6)
        out[:4] = f4(t, x[:4])
        out[4] = float(np.dot(d * x[2:4], x[2:4]))
        out[5] = 0.0
        return out

    solver = scipy.integrate.DOP853(f, 0.0, y0, t_final, rtol=rtol, atol=atol, **options)
    out = [y0.copy()] if times[0] == 0.0 else []
    i = len(out)
    while solver.status == "running":
        solver.step()
        if i < len(times) and times[i] <= solver.t:
            dense = solver.dense_output()
            while i < len(times) and times[i] <= solver.t:
                out.append(solver.y.copy() if times[i] == solver.t else dense(times[i]))
                i += 1
    return np.array(out), solver.nfev


@pytest.mark.parametrize("tolerance", [1e-6, 1e-9, 1e-12])
def test_the_compiled_dop853_takes_scipys_steps(rng: np.random.Generator, tolerance: float) -> None:
    for _ in range(6):
        p = random_parameters(rng)
        springs = random_springs(rng)
        passive = {"stiffness": [s.stiffness for s in springs], "rest_angle": [s.rest_angle for s in springs],
                   "damping": rng.uniform(0.0, 0.5, 2)}
        y0 = np.concatenate([rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2), [0.0, 0.0]])
        times = np.concatenate([[0.0], np.sort(rng.uniform(0, 1.5, 7)), [1.5]])
        expected, nfev = _scipy_samples(p, passive, y0, 1.5, times, tolerance, tolerance)
        run = dop853_two_link(packed_parameters(p, **passive), y0, 1.5, times, rtol=tolerance, atol=tolerance)
        assert run.status == DOP_FINISHED
        assert run.nfev == nfev  # the same steps, rejected ones included, and the same dense outputs
        np.testing.assert_allclose(run.samples, expected, rtol=1e-11, atol=1e-11 * max(1.0, np.abs(expected).max()))


def test_first_and_max_step_are_scipys() -> None:
    p = TwoLinkParameters.paper("slender-rod")
    passive = {"stiffness": [2.0, 1.0], "rest_angle": [0.3, 0.0], "damping": [0.1, 0.0]}
    y0 = np.array([1.0, 0.5, 0.0, 0.0, 0.0, 0.0])
    times = np.linspace(0.0, 2.0, 5)
    for options in ({"first_step": 1e-3}, {"max_step": 0.01}, {"first_step": 0.5, "max_step": 0.2}):
        expected, nfev = _scipy_samples(p, passive, y0, 2.0, times, 1e-8, 1e-8, **options)
        run = dop853_two_link(packed_parameters(p, **passive), y0, 2.0, times, rtol=1e-8, atol=1e-8, **options)
        assert run.nfev == nfev, options
        np.testing.assert_allclose(run.samples, expected, rtol=1e-12, atol=1e-12)


def test_the_work_limit_stops_where_scipy_would() -> None:
    p = TwoLinkParameters.paper("printed")
    c = packed_parameters(p)
    y0 = np.array([math.pi / 3, math.pi / 4, 0.0, 0.0, 0.0, 0.0])
    times = np.linspace(0.0, 10.0, 101)
    full = dop853_two_link(c, y0, 10.0, times, rtol=1e-10, atol=1e-10)
    cut = dop853_two_link(c, y0, 10.0, times, rtol=1e-10, atol=1e-10, max_nfev=full.nfev // 2)
    assert cut.status == DOP_WORK_LIMIT and cut.nfev == full.nfev // 2 + 1
    assert 0 < cut.samples.shape[0] < times.size
    np.testing.assert_array_equal(cut.samples, full.samples[: cut.samples.shape[0]])


def _arm(**kwargs):  # noqa: ANN003, ANN202
    return load_arm(TwoLinkParameters.paper("slender-rod"), **kwargs)


def test_simulate_compiled_equals_simulate_on_pinocchio() -> None:
    from twolink_pin import Spring

    arm = _arm(springs=[Spring(4.0, 0.2), Spring(1.5, -0.3)], damping=[0.2, 0.05], gravity=9.81)
    runs = {b: simulate(arm, [1.0, -0.5], [0.3, 0.0], 3.0, backend=b, rtol=1e-9, atol=1e-9) for b in
            ("scipy", "compiled")}
    a, b = runs["scipy"], runs["compiled"]
    assert a.nfev == b.nfev and a.success and b.success and a.t.shape == b.t.shape
    for name in ("q", "v", "a", "dissipated"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-10, atol=1e-10, err_msg=name)
    np.testing.assert_allclose(b.energy.total + b.dissipated, a.energy.total[0], atol=1e-7)  # the ledger balances


def test_auto_picks_the_compiled_path_only_where_it_applies(monkeypatch: pytest.MonkeyPatch) -> None:
    import twolink_pin.simulation.motion as simulation

    used: list[bool] = []
    real = simulation._simulate_compiled

    def spy(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        used.append(True)
        return real(*args, **kwargs)

    monkeypatch.setattr(simulation, "_simulate_compiled", spy)
    arm = _arm()
    simulate(arm, [0.1, 0.2], [0, 0], 0.5)
    assert used == [True]
    simulate(arm, [0.1, 0.2], [0, 0], 0.5, method="RK45")
    simulate(arm, [0.1, 0.2], [0, 0], 0.5, torque=lambda t, q, v: np.zeros(2))
    simulate(arm, [0.1, 0.2], [0, 0], 0.5, max_seconds=10.0)
    simulate(arm, [0.1, 0.2], [0, 0], 0.5, backend="scipy")
    assert used == [True]
    simulate(load_arm(arm.urdf), [0.1, 0.2], [0, 0], 0.5)  # the same arm read from its URDF text: the same model
    assert used == [True, True]
    spatial = load_arm(arm.urdf.replace('<axis xyz="0.0 0.0 1.0" />\n  </joint>\n  <joint name="tip_joint"',
                                        '<axis xyz="0.0 1.0 0.0" />\n  </joint>\n  <joint name="tip_joint"'))
    simulate(spatial, [0.1, 0.2], [0, 0], 0.5)  # joint 2 about another axis: not the planar chain
    assert used == [True, True]


@pytest.mark.parametrize("kwargs, named", [
    ({"method": "RK45"}, "method 'RK45'"),
    ({"torque": lambda t, q, v: np.zeros(2)}, "input torque"),
    ({"max_seconds": 1.0}, "max_seconds"),
    ({"vectorized": False}, "vectorized"),
])
def test_backend_compiled_where_it_cannot_run_is_refused(kwargs: dict, named: str) -> None:
    with pytest.raises(StateError, match="backend 'compiled' cannot run this") as info:
        simulate(_arm(), [0.1, 0.2], [0, 0], 0.5, backend="compiled", **kwargs)
    assert named in str(info.value)


def test_bad_backend_and_options_are_refused() -> None:
    arm = _arm()
    with pytest.raises(StateError, match="unknown backend 'numba'"):
        simulate(arm, [0.1, 0.2], [0, 0], 0.5, backend="numba")
    for options, name in (({"max_step": 0.0}, "max_step"), ({"max_step": math.nan}, "max_step"),
                          ({"first_step": 2.0}, "first_step"), ({"first_step": -1.0}, "first_step")):
        with pytest.raises(StateError, match=name):
            simulate(arm, [0.1, 0.2], [0, 0], 0.5, backend="compiled", **options)
        with pytest.raises(StateError, match=name):  # the SciPy path refuses them too
            simulate(arm, [0.1, 0.2], [0, 0], 0.5, backend="scipy", **options)


def test_an_unrepresentable_start_is_refused_alike_on_both_paths() -> None:
    """A start of 1e200 rad/s (which used to blow up in the solver) leaves no bits for the
    motion at rtol 1e-10: both paths refuse it up front with the same error."""
    arm = _arm()
    errors = {}
    for backend in ("scipy", "compiled"):
        with pytest.raises(StateError) as info:
            simulate(arm, [0.1, 0.2], [1e200, -1e200], 1.0, backend=backend)
        errors[backend] = info.value
    assert errors["compiled"].name == errors["scipy"].name == "v0"
    assert str(errors["compiled"]) == str(errors["scipy"])
    assert "4.5e+05" in str(errors["compiled"])  # the largest |v0| whose spacing is below rtol


def test_the_rtol_floor_warns_as_scipy_does() -> None:
    arm = _arm()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        simulate(arm, [0.1, 0.2], [0, 0], 0.2, rtol=1e-20, backend="compiled")
    assert any("rtol" in str(w.message) for w in caught)


def test_matlab_ode45_runs_compiled_on_an_undamped_arm_with_the_same_steps() -> None:
    arm = _arm()
    for kwargs in ({}, {"samples": 2}, {"refine": 1, "max_step": 0.05}):
        a = simulate(arm, [1.0, 0.5], [0.0, 0.0], 2.0, method="matlab-ode45", rtol=1e-6, atol=1e-9, backend="scipy",
                     **kwargs)
        b = simulate(arm, [1.0, 0.5], [0.0, 0.0], 2.0, method="matlab-ode45", rtol=1e-6, atol=1e-9,
                     backend="compiled", **kwargs)
        assert a.nfev == b.nfev and a.message == b.message and a.t.shape == b.t.shape, kwargs
        # The step sizes follow an error estimate that cancels to ~rtol of the state: the
        # last-bit difference of the closed form and Pinocchio's ABA shows there ~1e-9.
        np.testing.assert_allclose(b.t, a.t, rtol=0, atol=1e-8)
        np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-7)
        assert np.all(b.dissipated == 0.0) and np.all(b.input_work == 0.0)


def test_matlab_ode45_stays_on_the_python_solver_where_the_kernel_cannot_follow() -> None:
    damped = _arm(damping=[0.1, 0.0])
    with pytest.raises(StateError, match="damped arm"):
        simulate(damped, [1.0, 0.5], [0, 0], 1.0, method="matlab-ode45", backend="compiled")
    with pytest.raises(StateError, match="sample times"):
        simulate(_arm(), [1.0, 0.5], [0, 0], 1.0, method="matlab-ode45", samples=11, backend="compiled")
    run = simulate(damped, [1.0, 0.5], [0, 0], 1.0, method="matlab-ode45")  # auto: the Python solver, ledger kept
    assert run.dissipated[-1] > 0
    # a work limit below what the run needs: the Python solver stops it where the limit falls
    short = simulate(_arm(), [1.0, 0.5], [0, 0], 2.0, method="matlab-ode45", max_nfev=50)
    assert not short.success and short.nfev <= 51 and "max_nfev" in short.message


def test_the_compiled_ode45_reports_bad_options_and_blow_ups_as_the_python_one() -> None:
    arm = _arm()
    for backend in ("scipy", "compiled"):
        with pytest.raises(StateError) as info:
            simulate(arm, [1.0, 0.5], [0, 0], 1.0, method="matlab-ode45", refine=0, backend=backend)
        assert info.value.name == "refine", backend
        with pytest.raises(StateError, match="v0 cannot be represented finely enough"):
            simulate(arm, [1.0, 0.5], [1e200, -1e200], 1.0, method="matlab-ode45", backend=backend)
