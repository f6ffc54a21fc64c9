"""simulate_batch: every motion of a batch against the adaptive `simulate` at tight
tolerance, the two backends against each other, chunking, the observer contract, the
integrators' orders of accuracy, the energy ledger and every error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_pin import BatchTrajectory, Spring, StateError, TwoLinkParameters, load_arm, simulate_batch
from twolink_pin.reference import closed_form
from twolink_pin.simulation.batch import INTEGRATORS, ClosedFormBackend, PinocchioBackend, chunk_rows
from twolink_pin.simulation.motion import simulate

from .urdf_edits import swap

BACKENDS = ("compiled", "closed-form", "pinocchio")
SPRINGS = (Spring(40.0, math.pi / 2.0), Spring(15.0, 0.3))  # [N m/rad], [rad]
DAMPING = (0.2, 0.05)  # [N m s/rad]


@pytest.fixture(scope="module")
def free_arm():
    return load_arm(TwoLinkParameters.paper("slender-rod"))


@pytest.fixture(scope="module")
def spring_arm(free_arm):
    return free_arm.replace(springs=SPRINGS, damping=DAMPING)


def _states(b: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-math.pi, math.pi, (b, 2)), rng.uniform(-2.0, 2.0, (b, 2))


def test_backends_match_the_closed_form_module_and_pinocchio_per_state(spring_arm):
    q, v = _states(200, seed=1)
    p = spring_arm.parameters
    reference = closed_form.forward_dynamics(p, q, v, stiffness=spring_arm.stiffness,
                                             rest_angle=spring_arm.rest_angles, damping=spring_arm.damping)
    fused = ClosedFormBackend(spring_arm).acceleration(q, v)
    parallel = PinocchioBackend(spring_arm, threads=2).acceleration(q, v)
    one_by_one = np.array([spring_arm.forward_dynamics(qi, vi) for qi, vi in zip(q, v)])
    scale = np.max(np.abs(reference))
    assert np.max(np.abs(fused - reference)) < 1e-13 * scale
    assert np.max(np.abs(parallel - one_by_one)) < 1e-13 * scale
    assert np.max(np.abs(parallel - reference)) < 1e-12 * scale


def test_closed_form_backend_follows_a_changed_gravity(spring_arm):
    arm = spring_arm.replace(gravity=3.7)
    q, v = _states(50, seed=8)
    fused = ClosedFormBackend(arm).acceleration(q, v)
    parallel = PinocchioBackend(arm, threads=1).acceleration(q, v)
    assert np.max(np.abs(fused - parallel)) < 1e-12 * np.max(np.abs(parallel))
    assert np.max(np.abs(fused - ClosedFormBackend(spring_arm).acceleration(q, v))) > 1.0


@pytest.mark.parametrize("backend", BACKENDS)
def test_every_motion_matches_simulate_with_springs_rest_angles_and_damping(spring_arm, backend):
    q0, v0 = _states(4, seed=2)
    batch = simulate_batch(spring_arm, q0, v0, 1.0, dt=1e-4, samples=11, backend=backend)
    assert batch.backend == backend and batch.q.shape == (11, 4, 2) and batch.energy.total.shape == (11, 4)
    # RK4's error at dt = 1e-4 s on motions reaching ~40 rad/s is ~1e-9 (it falls 16x per halving)
    tol = 1e-10 * max(1.0, float(np.max(np.abs(batch.v))))
    for i in range(4):
        ref = simulate(spring_arm, q0[i], v0[i], 1.0, t_eval=batch.t, rtol=1e-12, atol=1e-12)
        assert np.max(np.abs(batch.q[:, i] - ref.q)) < tol
        assert np.max(np.abs(batch.v[:, i] - ref.v)) < tol
        assert np.max(np.abs(batch.dissipated[:, i] - ref.dissipated)) < tol
        assert np.max(np.abs(batch.energy.total[:, i] - ref.energy.total)) < tol
        assert np.max(np.abs(batch.energy.spring[:, i] - ref.energy.spring)) < tol
    assert np.max(np.abs(batch.energy_balance())) < tol  # E + W_d = E(0)


def test_pinocchio_backend_on_a_urdf_arm_of_six_joints_matches_simulate():
    arm = load_arm("erd:ur5_robot").replace(springs=[Spring(5.0, 0.1 * i) for i in range(6)],
                                            damping=[0.1] * 6)
    rng = np.random.default_rng(3)
    q0 = rng.uniform(-1.0, 1.0, (2, 6))
    v0 = rng.uniform(-0.5, 0.5, (2, 6))
    batch = simulate_batch(arm, q0, v0, 0.2, dt=1e-4, samples=3)
    assert batch.backend == "pinocchio"  # auto: ur5 is not the planar two-link chain
    for i in range(2):
        ref = simulate(arm, q0[i], v0[i], 0.2, t_eval=batch.t, rtol=1e-12, atol=1e-12)
        assert np.max(np.abs(batch.q[:, i] - ref.q)) < 1e-9
        assert np.max(np.abs(batch.v[:, i] - ref.v)) < 1e-9


def test_auto_picks_the_compiled_kernels_for_the_two_link_parameters_unless_an_observer_needs_python(spring_arm):
    from twolink_pin.simulation.batch import StepObserver

    q0, v0 = _states(2)
    assert simulate_batch(spring_arm, q0, v0, 0.01, dt=1e-3).backend == "compiled"
    assert simulate_batch(spring_arm, q0, v0, 0.01, dt=1e-3, observe=StepObserver(q0, v0)).backend == "compiled"
    watched = simulate_batch(spring_arm, q0, v0, 0.01, dt=1e-3, observe=lambda t, q, v, sl: None)
    assert watched.backend == "closed-form"  # a Python callback per step: the NumPy path
    larger = StepObserver(np.vstack([q0, q0]), np.vstack([v0, v0]))  # not sized to the batch: called per step
    assert simulate_batch(spring_arm, q0, v0, 0.01, dt=1e-3, observe=larger).backend == "closed-form"


def test_the_two_backends_agree_to_rounding_over_a_whole_batch(spring_arm):
    q0, v0 = _states(128, seed=4)  # 2 threads of 64 motions
    a = simulate_batch(spring_arm, q0, v0, 0.5, dt=1e-3, samples=6, backend="closed-form")
    b = simulate_batch(spring_arm, q0, v0, 0.5, dt=1e-3, samples=6, backend="pinocchio", threads=2)
    assert np.max(np.abs(a.q - b.q)) < 1e-11
    assert np.max(np.abs(a.v - b.v)) < 1e-10
    assert np.max(np.abs(a.energy.total - b.energy.total)) < 1e-10


@pytest.mark.parametrize("backend", BACKENDS)
def test_chunked_and_unchunked_runs_are_identical(spring_arm, backend):
    q0, v0 = _states(10, seed=5)
    whole = simulate_batch(spring_arm, q0, v0, 0.1, dt=1e-3, samples=3, backend=backend, threads=1)
    parts = simulate_batch(spring_arm, q0, v0, 0.1, dt=1e-3, samples=3, backend=backend, threads=1, chunk_size=3)
    assert parts.chunk_size == 3 and whole.chunk_size == 10
    np.testing.assert_array_equal(parts.q, whole.q)
    np.testing.assert_array_equal(parts.v, whole.v)
    np.testing.assert_array_equal(parts.dissipated, whole.dissipated)
    np.testing.assert_array_equal(parts.energy.total, whole.energy.total)


def test_closed_form_chunks_on_threads_give_the_same_result_and_an_observer_stays_on_the_caller(spring_arm):
    import threading

    from twolink_pin.simulation.batch.backends import CLOSED_FORM_MIN_ROWS_PER_THREAD as MIN_ROWS

    small = simulate_batch(spring_arm, *_states(MIN_ROWS + 10, seed=8), 0.002, dt=1e-3, backend="closed-form",
                           threads=2)
    assert small.threads == 1  # too few motions for two threads to pay
    q0, v0 = _states(2 * MIN_ROWS + 200, seed=9)
    one = simulate_batch(spring_arm, q0, v0, 0.01, dt=1e-3, backend="closed-form", threads=1)
    two = simulate_batch(spring_arm, q0, v0, 0.01, dt=1e-3, backend="closed-form", threads=2)
    assert one.threads == 1 and two.threads == 2 and two.chunk_size <= MIN_ROWS + 100
    np.testing.assert_array_equal(one.q, two.q)
    np.testing.assert_array_equal(one.energy.total, two.energy.total)
    callers = set()
    watched = simulate_batch(spring_arm, q0, v0, 0.01, dt=1e-3, backend="closed-form", threads=2,
                             observe=lambda t, q, v, sl: callers.add(threading.current_thread()))
    assert callers == {threading.current_thread()} and watched.threads == 1
    np.testing.assert_array_equal(watched.q, one.q)


def test_observer_sees_every_step_of_every_chunk_with_its_rows(spring_arm):
    q0, v0 = _states(7, seed=6)
    calls = []

    def observe(t, q, v, batch_slice):
        calls.append((t, q.copy(), v.copy(), batch_slice))
        with pytest.raises(ValueError):
            q[0, 0] = 0.0  # the integrator's state is read-only to the observer

    batch = simulate_batch(spring_arm, q0, v0, 0.02, dt=1e-3, samples=3, chunk_size=3, observe=observe)
    assert len(calls) == 20 * 3  # 20 steps for each of the chunks [0:3], [3:6], [6:7]
    assert [c[3] for c in calls[::20]] == [slice(0, 3), slice(3, 6), slice(6, 7)]
    np.testing.assert_allclose([c[0] for c in calls[:20]], np.arange(1, 21) * 1e-3, rtol=0, atol=1e-15)
    for t, q, v, sl in calls:
        assert q.shape == (sl.stop - sl.start, 2) and v.shape == q.shape
        k = round(t / 1e-3)
        if k % 10 == 0:  # samples at t = 0.01 and 0.02 s
            np.testing.assert_array_equal(q, batch.q[k // 10, sl])
            np.testing.assert_array_equal(v, batch.v[k // 10, sl])


def test_default_chunk_is_bounded_and_the_last_chunk_is_short(spring_arm):
    assert 1000 <= chunk_rows(2) <= 200_000
    assert chunk_rows(30) < chunk_rows(2)
    sizes = []
    q0, v0 = _states(5)
    simulate_batch(spring_arm, q0, v0, 0.002, dt=1e-3, chunk_size=2,
                   observe=lambda t, q, v, sl: sizes.append(q.shape[0]))
    assert sizes == [2, 2, 2, 2, 1, 1]


@pytest.mark.parametrize("method", sorted(INTEGRATORS))
def test_each_integrator_converges_at_its_stated_order(free_arm, method):
    q0 = np.array([[math.pi / 3, math.pi / 4]])
    v0 = np.zeros((1, 2))
    ref = simulate(free_arm, q0[0], v0[0], 0.5, samples=2, rtol=1e-13, atol=1e-13)
    order = INTEGRATORS[method].order
    dts = (2e-3, 1e-3) if order == 4 else (1e-3, 5e-4) if order == 2 else (2e-4, 1e-4)
    errors = []
    for dt in dts:
        run = simulate_batch(free_arm, q0, v0, 0.5, dt=dt, method=method)
        assert run.order == order
        errors.append(np.max(np.abs(np.concatenate([run.q[-1, 0] - ref.q[-1], run.v[-1, 0] - ref.v[-1]]))))
    observed = math.log2(errors[0] / errors[1])
    assert abs(observed - order) < 0.3, (method, errors, observed)


def test_rk4_conserves_the_energy_of_the_undamped_arm(free_arm):
    arm = free_arm.replace(springs=SPRINGS)
    q0, v0 = _states(16, seed=7)
    batch = simulate_batch(arm, q0, v0, 1.0, dt=2.5e-4, samples=5)
    assert np.all(batch.dissipated == 0.0)
    assert np.max(batch.energy_drift()) < 1e-8
    assert batch.success and batch.finite.shape == (16,)


def test_a_motion_that_blows_up_is_flagged_and_the_others_go_on(free_arm):
    q0 = np.array([[0.1, 0.2], [0.1, 0.2]])
    v0 = np.array([[0.0, 0.0], [1e200, 1e200]])
    batch = simulate_batch(free_arm, q0, v0, 0.01, dt=1e-3)
    assert batch.finite.tolist() == [True, False]
    assert not batch.success
    assert np.all(np.isfinite(batch.q[:, 0]))


def test_result_is_read_only_and_single_rows_broadcast(spring_arm):
    q0, _ = _states(3)
    batch = simulate_batch(spring_arm, q0, [0.0, 0.0], 0.01, dt=1e-3, samples=2)
    assert isinstance(batch, BatchTrajectory) and batch.batch_size == 3 and len(batch) == 2
    np.testing.assert_array_equal(batch.t, [0.0, 0.01])
    with pytest.raises(ValueError):
        batch.q[0, 0, 0] = 1.0
    q_final, v_final = batch.final_state()
    assert q_final.shape == v_final.shape == (3, 2)


def test_progress_bar_is_silent_off_a_terminal_and_shown_when_asked(spring_arm, capsys):
    q0, v0 = _states(2)
    simulate_batch(spring_arm, q0, v0, 0.01, dt=1e-3)
    assert capsys.readouterr().err == ""
    simulate_batch(spring_arm, q0, v0, 0.01, dt=1e-3, progress=True)
    assert "motion-step" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"q0": np.zeros((3, 3))}, r"q0 must have shape \(B, 2\)"),
        ({"v0": np.zeros((2, 2))}, r"q0 has 3 rows but v0 has 2"),
        ({"q0": np.array([[0.0, np.nan]] * 3)}, r"q0 has non-finite entries in 3 row\(s\), first row 0"),
        ({"t_final": 0.0105}, r"not a whole number of steps dt = 0.001 s"),
        ({"t_final": -1.0}, r"t_final must be finite and > 0 s, got -1.0"),
        ({"dt": float("nan")}, r"dt must be finite s, got nan"),
        ({"samples": 3, "t_final": 0.011}, r"samples = 3 needs the 11 steps"),
        ({"samples": 1}, r"samples must be an integer >= 2"),
        ({"method": "rk45"}, r"unknown method 'rk45'; expected one of rk4"),
        ({"backend": "mujoco"}, r"unknown backend 'mujoco'"),
        ({"threads": 0}, r"threads must be an integer >= 1"),
        ({"chunk_size": 0}, r"chunk_size must be an integer >= 1"),
        ({"observe": 3}, r"observe must be callable"),
    ],
)
def test_bad_arguments_raise_state_errors_naming_them(spring_arm, kwargs, match):
    args = {"q0": np.zeros((3, 2)), "v0": np.zeros((3, 2)), "t_final": 0.01, "dt": 1e-3}
    args.update(kwargs)
    q0, v0, t_final = args.pop("q0"), args.pop("v0"), args.pop("t_final")
    with pytest.raises(StateError, match=match):
        simulate_batch(spring_arm, q0, v0, t_final, **args)


def test_closed_form_backend_refuses_an_arm_that_is_not_the_planar_chain(spring_arm):
    urdf_arm = load_arm(spring_arm.urdf)
    assert urdf_arm.parameters is None and urdf_arm.is_planar_two_link  # the URDF of the same arm runs it
    simulate_batch(urdf_arm, np.zeros((1, 2)), np.zeros((1, 2)), 0.01, dt=1e-3, backend="closed-form")
    spatial = load_arm(swap('<axis xyz="0.0 0.0 1.0" />\n  </joint>\n  <joint name="tip_joint"',
                            '<axis xyz="0.0 1.0 0.0" />\n  </joint>\n  <joint name="tip_joint"'))
    with pytest.raises(StateError, match=r"backend 'closed-form' needs the planar two-link chain; <URDF text> takes "
                                         r"pinocchio: joint 'joint2''s axis is not parallel to joint 'joint1''s"):
        simulate_batch(spatial, np.zeros((1, 2)), np.zeros((1, 2)), 0.01, dt=1e-3, backend="closed-form")
