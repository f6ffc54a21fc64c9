"""The compiled batch kernels against their readable references: the acceleration
against the NumPy closed form (bit for bit without a torque) and Pinocchio's ABA, each
fixed-step method against the NumPy batch and the Pinocchio batch, the orders of
convergence, the in-loop observers against the NumPy step observer, non-finite motions,
threads and chunks, and every error.  The kernels compile on their first call on a
machine and are cached on disk (``cache=True``), so later runs load them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_pin import Spring, StateError, TwoLinkParameters, load_arm, simulate_batch
from twolink_pin.reference import closed_form
from twolink_pin.simulation.batch import INTEGRATORS, CompiledBackend, StepObserver
from twolink_pin.simulation.compiled.batch import batch_accelerations, integrate
from twolink_pin.simulation.compiled.two_link import derivative, packed_arm, packed_parameters
from twolink_pin.simulation.motion import simulate

from .conftest import random_parameters, random_springs
from .urdf_edits import JOINT2_END, swap

METHODS = sorted(INTEGRATORS)


def _random_arm(rng: np.random.Generator):
    p = random_parameters(rng)
    return load_arm(p).replace(springs=random_springs(rng), damping=rng.uniform(0.0, 0.5, 2))


def _states(rng: np.random.Generator, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return rng.uniform(-math.pi, math.pi, (b, 2)), rng.uniform(-2.0, 2.0, (b, 2)), rng.uniform(-5.0, 5.0, (b, 2))


def _passive(arm) -> dict[str, np.ndarray]:
    return {"stiffness": arm.stiffness, "rest_angle": arm.rest_angles, "damping": arm.damping}


def test_the_acceleration_kernel_is_the_closed_form_and_pinocchio(rng):
    out = np.empty(4)
    for _ in range(20):
        arm = _random_arm(rng)
        p, passive = arm.parameters, _passive(arm)
        c = packed_parameters(p, **passive)
        q, v, tau = _states(rng, 50)
        free = batch_accelerations(c, q, v)
        for i in range(q.shape[0]):  # without a torque: the compiled derivative, bit for bit
            derivative(c, np.concatenate([q[i], v[i]]), out)
            np.testing.assert_array_equal(free[i], out[2:])
        driven = batch_accelerations(c, q, v, tau)
        reference = closed_form.forward_dynamics(p, q, v, tau, **passive)
        aba = np.array([arm.forward_dynamics(q[i], v[i], tau[i]) for i in range(q.shape[0])])
        scale = max(1.0, float(np.max(np.abs(reference))))
        assert np.max(np.abs(driven - reference)) < 1e-12 * scale
        assert np.max(np.abs(driven - aba)) < 1e-11 * scale
        backend = CompiledBackend(arm, threads=1)  # the constants of the model Pinocchio holds:
        # those of the parameters but where its merge of a massless link moved a centre of mass by an ulp
        np.testing.assert_array_equal(backend.acceleration(q, v, tau), batch_accelerations(packed_arm(arm), q, v, tau))
        assert np.max(np.abs(backend.acceleration(q, v, tau) - driven)) < 1e-12 * scale


@pytest.mark.parametrize("method", METHODS)
def test_each_method_matches_the_numpy_and_pinocchio_batches_with_springs_damping_and_torques(method):
    rng = np.random.default_rng(hash(method) % 2**32)
    for _ in range(3):
        arm = _random_arm(rng)
        q0, v0, tau = _states(rng, 16)
        runs = {backend: simulate_batch(arm, q0, v0, 0.2, dt=1e-3, samples=5, method=method, tau=tau,
                                        backend=backend, threads=2, progress=False)
                for backend in ("compiled", "closed-form", "pinocchio")}
        ours = runs["compiled"]
        assert ours.backend == "compiled" and ours.order == INTEGRATORS[method].order and ours.success
        for name in ("closed-form", "pinocchio"):
            ref = runs[name]
            scale = max(1.0, float(np.max(np.abs(ref.v))), float(np.max(np.abs(ref.energy.total))))
            for field in ("q", "v", "dissipated", "work"):
                assert np.max(np.abs(getattr(ours, field) - getattr(ref, field))) < 1e-11 * scale, (name, field)
            for a, b in zip(ours.energy, ref.energy):
                assert np.max(np.abs(a - b)) < 1e-11 * scale, name
            np.testing.assert_array_equal(ours.t, ref.t)


def test_rk4_with_a_torque_matches_simulate_and_balances_the_energy():
    rng = np.random.default_rng(11)
    arm = _random_arm(rng)
    q0, v0, tau = _states(rng, 3)
    batch = simulate_batch(arm, q0, v0, 0.5, dt=1e-4, samples=6, tau=tau, progress=False)
    assert batch.backend == "compiled"
    tol = 1e-9 * max(1.0, float(np.max(np.abs(batch.v))))
    for i in range(3):
        ref = simulate(arm, q0[i], v0[i], 0.5, t_eval=batch.t, rtol=1e-12, atol=1e-12,
                       torque=lambda t, q, v, i=i: tau[i])
        assert np.max(np.abs(batch.q[:, i] - ref.q)) < tol
        assert np.max(np.abs(batch.v[:, i] - ref.v)) < tol
    assert np.max(np.abs(batch.energy_balance())) < tol  # E + W_d - W_tau = E(0)
    assert np.max(np.abs(batch.work[-1])) > 1e-3


@pytest.mark.parametrize("method", METHODS)
def test_each_compiled_method_converges_at_its_order(method):
    arm = load_arm(TwoLinkParameters.paper("slender-rod")).replace(springs=(Spring(20.0, 0.5), Spring(5.0, -0.2)),
                                                                    damping=(0.1, 0.05))
    q0 = np.array([[math.pi / 3, math.pi / 4]])
    v0 = np.zeros((1, 2))
    tau = np.array([[1.5, -0.5]])
    order = INTEGRATORS[method].order
    reference = simulate_batch(arm, q0, v0, 0.5, dt=2.5e-5, tau=tau, progress=False)  # rk4, error ~1e-15
    dts = (2e-3, 1e-3) if order == 4 else (1e-3, 5e-4) if order == 2 else (2e-4, 1e-4)
    errors = []
    for dt in dts:
        run = simulate_batch(arm, q0, v0, 0.5, dt=dt, method=method, tau=tau, progress=False)
        assert run.backend == "compiled"
        errors.append(float(np.max(np.abs(np.concatenate([run.q[-1] - reference.q[-1], run.v[-1] - reference.v[-1]])))))
    observed = math.log2(errors[0] / errors[1])
    assert abs(observed - order) < 0.3, (method, errors, observed)


@pytest.mark.parametrize("method", METHODS)
def test_in_loop_observers_match_the_numpy_step_observer(method):
    rng = np.random.default_rng(5)
    arm = load_arm(TwoLinkParameters.paper("slender-rod"))  # chaotic and fast: many flips in 1 s
    q0 = rng.uniform(-math.pi, math.pi, (40, 2))
    v0 = rng.uniform(-8.0, 8.0, (40, 2))
    dt = 1e-3 if INTEGRATORS[method].order > 1 else 1e-4
    for flips, peaks in ((True, True), (True, False), (False, True)):
        ours, ref = StepObserver(q0, v0, flips=flips, peaks=peaks), StepObserver(q0, v0, flips=flips, peaks=peaks)
        a = simulate_batch(arm, q0, v0, 1.0, dt=dt, method=method, observe=ours, progress=False)
        b = simulate_batch(arm, q0, v0, 1.0, dt=dt, method=method, observe=ref, backend="closed-form", chunk_size=7,
                           progress=False)
        assert a.backend == "compiled" and b.backend == "closed-form"
        np.testing.assert_array_equal(np.isnan(ours.flip_time), np.isnan(ref.flip_time))
        assert (flips and np.sum(~np.isnan(ours.flip_time)) > 10) or (not flips and np.all(np.isnan(ours.flip_time)))
        np.testing.assert_allclose(ours.flip_time, ref.flip_time, rtol=0, atol=1e-9)
        np.testing.assert_allclose(ours.peak_velocity, ref.peak_velocity, rtol=1e-10, atol=0)
        if flips:  # the state the observer carries on with is the same too
            np.testing.assert_allclose(ours._prev_theta, ref._prev_theta, rtol=0, atol=1e-9)
            np.testing.assert_array_equal(ours._prev_level, ref._prev_level)
            np.testing.assert_array_equal(ours._prev_t, ref._prev_t)


def test_an_observer_carries_on_across_runs_as_when_called_per_step():
    arm = load_arm(TwoLinkParameters.paper("slender-rod"))
    rng = np.random.default_rng(9)
    q0, v0 = rng.uniform(-3, 3, (10, 2)), rng.uniform(-3, 3, (10, 2))
    ours, ref = StepObserver(q0, v0), StepObserver(q0, v0)
    simulate_batch(arm, q0, v0, 0.5, dt=1e-3, observe=ours, progress=False)
    simulate_batch(arm, q0, v0, 0.5, dt=1e-3, observe=ref, backend="closed-form", progress=False)
    # a second run from the same initial states sees the observer's state as left
    simulate_batch(arm, q0, v0, 0.5, dt=1e-3, observe=ours, progress=False)
    simulate_batch(arm, q0, v0, 0.5, dt=1e-3, observe=ref, backend="closed-form", progress=False)
    np.testing.assert_allclose(ours.flip_time, ref.flip_time, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours.peak_velocity, ref.peak_velocity, rtol=1e-12)


def test_a_motion_that_blows_up_is_reported_as_on_the_numpy_path():
    arm = load_arm(TwoLinkParameters.paper("slender-rod")).replace(damping=(0.1, 0.1))
    q0 = np.array([[0.1, 0.2], [0.1, 0.2], [0.3, -0.1]])
    v0 = np.array([[0.0, 0.0], [1e200, 1e200], [1e155, 0.0]])
    ours, ref = StepObserver(q0, v0), StepObserver(q0, v0)
    a = simulate_batch(arm, q0, v0, 0.01, dt=1e-3, samples=3, observe=ours, progress=False)
    b = simulate_batch(arm, q0, v0, 0.01, dt=1e-3, samples=3, observe=ref, backend="closed-form", progress=False)
    assert a.finite.tolist() == b.finite.tolist() == [True, False, False] and not a.success
    for x, y in ((a.q, b.q), (a.v, b.v), (a.energy.total, b.energy.total), (ours.flip_time, ref.flip_time)):
        np.testing.assert_array_equal(np.isfinite(x), np.isfinite(y))
    assert np.all(np.isfinite(a.q[:, 0])) and np.max(np.abs(a.q[:, 0] - b.q[:, 0])) < 1e-14


def test_threads_and_kernel_calls_do_not_change_the_result():
    rng = np.random.default_rng(3)
    arm = _random_arm(rng)
    q0, v0, tau = _states(rng, 101)
    kwargs = {"samples": 3, "tau": tau, "progress": False}
    one = simulate_batch(arm, q0, v0, 0.1, dt=1e-3, threads=1, **kwargs)
    two = simulate_batch(arm, q0, v0, 0.1, dt=1e-3, threads=2, chunk_size=17, **kwargs)
    assert one.threads == 1 and two.threads == 2 and two.chunk_size == 17 and one.chunk_size == 101
    for field in ("q", "v", "dissipated", "work", "finite"):
        np.testing.assert_array_equal(getattr(one, field), getattr(two, field))
    np.testing.assert_array_equal(one.energy.total, two.energy.total)


def test_the_python_wrapper_keeps_the_kernel_contract():
    c = packed_parameters(TwoLinkParameters.paper("printed"))
    q0 = np.zeros((2, 2))
    out = integrate(c, q0, q0, method="euler", steps=4, stride=2, t_final=0.004)
    assert out.q.shape == (3, 2, 2) and out.energy.shape == (4, 3, 2) and out.finite.all()
    assert not out.dissipated.any() and not out.work.any()  # no damping, no torque: no ledger
    with pytest.raises(StateError, match="unknown method 'rk45'"):
        integrate(c, q0, q0, method="rk45", steps=4, stride=2, t_final=0.004)
    with pytest.raises(StateError, match=r"packed constants must have shape \(16,\)"):
        integrate(c[:5], q0, q0, method="rk4", steps=4, stride=2, t_final=0.004)
    with pytest.raises(StateError, match=r"v0 must have shape \(2, 2\)"):
        integrate(c, q0, np.zeros((3, 2)), method="rk4", steps=4, stride=2, t_final=0.004)
    with pytest.raises(StateError, match=r"tau must have shape \(2, 2\)"):
        batch_accelerations(c, q0, q0, np.zeros(2))


def test_progress_bar_on_the_compiled_path(capsys):
    arm = load_arm(TwoLinkParameters.paper("printed"))
    simulate_batch(arm, np.zeros((3, 2)), np.zeros((3, 2)), 0.01, dt=1e-3, progress=True, chunk_size=2)
    assert "compiled rk4" in capsys.readouterr().err


def test_errors_name_what_the_compiled_backend_cannot_do():
    arm = load_arm(TwoLinkParameters.paper("printed"))
    q0 = np.zeros((2, 2))
    spatial = load_arm(swap(JOINT2_END, JOINT2_END.replace("0.0 0.0 1.0", "0.0 1.0 0.0")))
    with pytest.raises(StateError, match="backend 'compiled' cannot run this batch: <URDF text> takes pinocchio: "
                                         "joint 'joint2''s axis is not parallel"):
        simulate_batch(spatial, q0, q0, 0.01, dt=1e-3, backend="compiled")
    with pytest.raises(StateError, match="it runs no Python per step: an observer must be a StepObserver"):
        simulate_batch(arm, q0, q0, 0.01, dt=1e-3, backend="compiled", observe=lambda t, q, v, sl: None)
    with pytest.raises(StateError, match=r"tau must be None or torques \[N m\] of shape \(nv,\) or \(B, nv\)"):
        simulate_batch(arm, q0, q0, 0.01, dt=1e-3, tau=np.zeros(3))
    with pytest.raises(StateError, match=r"tau has non-finite entries in 1 row\(s\), first row 1"):
        simulate_batch(arm, q0, q0, 0.01, dt=1e-3, tau=[[0.0, 0.0], [math.inf, 0.0]])
    with pytest.raises(StateError, match="backend 'compiled' needs the planar two-link chain; <URDF text> takes "
                                         "pinocchio"):
        CompiledBackend(spatial)
