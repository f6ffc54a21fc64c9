"""Sweeps on the compiled batch: a study's chunks run on the compiled kernels (the
auto backend, the step observer inside the kernel's loop) and give what the NumPy
closed form gives, to rounding; a worker's warm-up loads the kernel before the timing."""

from __future__ import annotations

import numpy as np
import pytest

from twolink_pin import Spring, TwoLinkParameters, load_arm
from twolink_pin.simulation import batch as batch_module
from twolink_pin.sweep import grid_study
from twolink_pin.sweep.compute import compute_points
from twolink_pin.sweep.runner import _warm_up

KEEP = ["flip_time", "final_state", "peak_velocity", "energy_drift"]


def _all_points(study):
    return study.space.values(tuple(slice(0, n) for n in study.shape)), study.space.size


@pytest.fixture
def backends(monkeypatch):
    """The backend of every simulate_batch call the sweep makes, in order."""
    used = []
    simulate_batch = batch_module.simulate_batch

    def spy(*args, **kwargs):
        result = simulate_batch(*args, **kwargs)
        used.append(result.backend)
        return result

    monkeypatch.setattr(batch_module, "simulate_batch", spy)
    return used


def test_a_study_runs_on_the_compiled_kernels_and_agrees_with_the_numpy_path(backends):
    arm = load_arm(TwoLinkParameters.paper("slender-rod")).replace(damping=(0.05, 0.02))
    axes = ["q1=-3:3:7", "q2=-3:3:6", "k2=0,12"]  # two arms: one kernel call each
    results = {}
    for backend in ("auto", "closed-form"):
        study = grid_study(arm, axes, t_final=3.0, dt=0.005, keep=KEEP, samples=7, backend=backend,
                           v0=[1.0, -2.0])
        results[backend] = compute_points(study, *_all_points(study))
    assert backends == ["compiled", "compiled", "closed-form", "closed-form"]
    ours, ref = results["auto"], results["closed-form"]
    assert set(ours) == {"flip_time", "final_q", "final_v", "peak_velocity", "energy_drift"}
    np.testing.assert_array_equal(np.isnan(ours["flip_time"]), np.isnan(ref["flip_time"]))
    assert np.sum(np.isfinite(ours["flip_time"])) > 10
    np.testing.assert_allclose(ours["flip_time"], ref["flip_time"], rtol=0, atol=1e-9)
    for name in ("final_q", "final_v", "peak_velocity", "energy_drift"):
        np.testing.assert_allclose(ours[name], ref[name], rtol=1e-9, atol=1e-9, err_msg=name)


def test_a_spring_study_without_observers_runs_compiled(backends):
    arm = load_arm(TwoLinkParameters.paper("printed"), springs=[Spring(30.0, 0.5), None])
    study = grid_study(arm, ["v1=-3:3:5"], t_final=0.5, dt=0.01, keep=["final_state"])
    out = compute_points(study, *_all_points(study))
    assert backends == ["compiled"] and out["final_q"].shape == (5, 2) and np.all(np.isfinite(out["final_q"]))


def test_the_worker_warm_up_loads_the_kernel():
    _warm_up()  # imports the library and runs the serial kernel once; raises if it cannot
