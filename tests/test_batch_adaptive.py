"""``simulate_batch(method="dop853")``: every motion takes the steps ``simulate`` (SciPy's
DOP853) takes from the same start, on every backend, and a motion that fails leaves the
others alone.  Also the batch's machine limits (issue 12 item 12)."""

from __future__ import annotations

import numpy as np
import pytest

from twolink_pin import Spring, TwoLinkParameters, load_arm, simulate, work
from twolink_pin.errors import StateError
from twolink_pin.simulation.batch import limits, simulate_batch


@pytest.fixture(scope="module")
def sprung():  # noqa: ANN201
    return load_arm(TwoLinkParameters.paper("slender-rod"), springs=[Spring(4.0, 0.2), Spring(1.5, -0.3)],
                    damping=[0.2, 0.05], gravity=9.81)


def _starts(rng: np.random.Generator, b: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
    return rng.uniform(-1.0, 1.0, (b, nv)), rng.uniform(-1.0, 1.0, (b, nv))


def _against_simulate(arm, batch, q0, v0, t_final, rtol, tau=None):  # noqa: ANN001, ANN202
    for i in range(q0.shape[0]):
        torque = None if tau is None else (lambda t, q, v, u=np.array(tau[i]): u)
        one = simulate(arm, q0[i], v0[i], t_final, t_eval=batch.t, rtol=rtol, atol=rtol, torque=torque,
                       backend="scipy")
        assert batch.nfev[i] == one.nfev, i  # the same steps, rejections and dense outputs
        scale = max(1.0, float(np.abs(one.v).max()))
        np.testing.assert_allclose(batch.q[:, i], one.q, atol=1e-11 * scale, rtol=0)
        np.testing.assert_allclose(batch.v[:, i], one.v, atol=1e-11 * scale, rtol=0)
        np.testing.assert_allclose(batch.dissipated[:, i], one.dissipated, atol=1e-11 * scale, rtol=0)
        np.testing.assert_allclose(batch.work[:, i], one.input_work, atol=1e-11 * scale, rtol=0)
        np.testing.assert_allclose(batch.energy.total[:, i], one.energy.total, atol=1e-9 * scale, rtol=0)


@pytest.mark.parametrize("backend", ["compiled", "closed-form", "pinocchio"])
def test_each_motion_takes_simulates_steps(sprung, rng: np.random.Generator, backend: str) -> None:  # noqa: ANN001
    q0, v0 = _starts(rng, 12, 2)
    batch = simulate_batch(sprung, q0, v0, 1.5, method="dop853", rtol=1e-9, atol=1e-9, samples=7, backend=backend)
    assert batch.backend == backend and batch.method == "dop853" and batch.order == 8
    assert batch.status == ("finished",) * 12 and batch.success
    _against_simulate(sprung, batch, q0, v0, 1.5, 1e-9)


@pytest.mark.parametrize("backend", ["closed-form", "pinocchio"])
def test_an_input_torque_is_integrated_with_its_work(sprung, rng: np.random.Generator, backend: str) -> None:  # noqa: ANN001
    q0, v0 = _starts(rng, 6, 2)
    tau = rng.uniform(-3, 3, (6, 2))
    batch = simulate_batch(sprung, q0, v0, 1.0, method="dop853", rtol=1e-8, atol=1e-8, samples=5, backend=backend,
                           tau=tau)
    assert np.any(batch.work[-1] != 0.0)
    _against_simulate(sprung, batch, q0, v0, 1.0, 1e-8, tau=tau)


def test_any_urdf_arm_on_pinocchio(rng: np.random.Generator) -> None:
    arm = load_arm("erd:ur5_robot").replace(springs=[Spring(5.0, 0.1 * i) for i in range(6)], damping=[0.1] * 6)
    q0, v0 = _starts(rng, 3, 6)
    batch = simulate_batch(arm, q0, v0, 0.3, method="dop853", rtol=1e-8, atol=1e-8, samples=4)
    assert batch.backend == "pinocchio"
    _against_simulate(arm, batch, q0, v0, 0.3, 1e-8)


@pytest.mark.parametrize("backend", ["compiled", "closed-form", "pinocchio"])
def test_a_motion_that_blows_up_leaves_the_others_alone(sprung, backend: str) -> None:  # noqa: ANN001
    q0 = np.array([[0.1, 0.2], [0.1, 0.2], [0.3, -0.1]])
    v0 = np.array([[0.0, 0.0], [1e200, -1e200], [0.5, 0.0]])
    batch = simulate_batch(sprung, q0, v0, 0.5, method="dop853", rtol=1e-8, atol=1e-8, backend=backend)
    assert batch.finite.tolist() == [True, False, True]
    assert batch.status[1] == "non-finite" and batch.status[0] == batch.status[2] == "finished"
    alone = simulate_batch(sprung, q0[[0, 2]], v0[[0, 2]], 0.5, method="dop853", rtol=1e-8, atol=1e-8,
                           backend=backend)
    np.testing.assert_array_equal(batch.q[:, [0, 2]], alone.q)


@pytest.mark.parametrize("backend", ["compiled", "pinocchio"])
def test_the_work_limit_stops_a_motion(sprung, backend: str) -> None:  # noqa: ANN001
    batch = simulate_batch(sprung, [[0.1, 0.2], [1.0, 1.0]], [[0.0, 0.0], [8.0, -8.0]], 2.0, method="dop853",
                           rtol=1e-10, atol=1e-10, samples=5, max_nfev=400, backend=backend)
    assert batch.status == ("work limit (max_nfev)",) * 2 and not batch.success
    assert np.all(batch.nfev <= 400 + 15)
    assert np.isnan(batch.q[-1]).all()


@pytest.mark.parametrize("kwargs, name", [
    ({"method": "dop853", "dt": 0.01}, "dt"),
    ({"method": "dop853", "observe": lambda t, q, v, s: None}, "observe"),
    ({"method": "rk4"}, "dt"),
    ({"method": "rk4", "dt": 0.01, "rtol": 1e-6}, "rtol"),
    ({"method": "dop853", "rtol": -1.0}, "rtol"),
    ({"method": "dop853", "backend": "compiled", "tau": [1.0, 0.0]}, "backend"),
    ({"method": "dop853", "samples": 1}, "samples"),
])
def test_bad_adaptive_requests_are_refused(sprung, kwargs: dict, name: str) -> None:  # noqa: ANN001
    with pytest.raises(StateError) as info:
        simulate_batch(sprung, [0.1, 0.2], [0.0, 0.0], 1.0, **kwargs)
    assert info.value.name == name


@pytest.mark.parametrize("method", ["rk4", "dop853"])
def test_threads_beyond_the_machine_are_refused_at_once(sprung, method: str) -> None:  # noqa: ANN001
    kwargs = {"dt": 0.01} if method == "rk4" else {}
    for threads in (10**6, 4 * limits.cores() + 1, 0, -1, 2.0, True):
        with pytest.raises(StateError, match="threads") as info:
            simulate_batch(sprung, [0.1, 0.2], [0.0, 0.0], 1.0, method=method, threads=threads, **kwargs)
        assert info.value.name == "threads"
    simulate_batch(sprung, [0.1, 0.2], [0.0, 0.0], 0.1, method=method, threads=4 * limits.cores(), **kwargs)


def test_output_that_cannot_fit_is_refused_before_allocating(sprung, monkeypatch: pytest.MonkeyPatch) -> None:  # noqa: ANN001
    with pytest.raises(StateError, match="GiB") as info:
        simulate_batch(sprung, [0.1, 0.2], [0.0, 0.0], 10.0, dt=1e-8, samples=10**9 + 1)
    assert info.value.name == "samples"
    with pytest.raises(StateError, match="GiB"):
        simulate_batch(sprung, [0.1, 0.2], [0.0, 0.0], 1.0, method="dop853", samples=10**10)
    # the limit follows the memory the machine reports
    monkeypatch.setattr(work, "available_memory", lambda: 10_000)
    with pytest.raises(StateError, match="GiB"):
        simulate_batch(sprung, np.zeros((100, 2)), np.zeros((100, 2)), 1.0, dt=0.01, samples=11)
    monkeypatch.setattr(work, "available_memory", lambda: 10**9)
    simulate_batch(sprung, np.zeros((100, 2)), np.zeros((100, 2)), 1.0, dt=0.01, samples=11)


def test_output_bytes_counts_every_array() -> None:
    # q, v: 2 x nv floats; 4 energies, dissipated, work: 6 floats; per sample and motion
    assert limits.output_bytes(3, 5, 2) == 3 * 5 * (2 * 2 + 6) * 8
