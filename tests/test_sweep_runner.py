"""Running studies on a two-worker LocalCluster: exact agreement with simulate_batch,
a killed worker, resuming, refusing, and the ``twolink sweep`` command."""

from __future__ import annotations

import logging
import os
import signal

import numpy as np
import pytest

pytest.importorskip("distributed", reason="the sweep extra (dask[distributed]) is not installed")
pytest.importorskip("zarr", reason="the sweep extra (zarr) is not installed")

from distributed import Client, LocalCluster

from twolink_pin import Spring, TwoLinkParameters, load_arm
from twolink_pin.cli import main
from twolink_pin.simulation.batch import simulate_batch
from twolink_pin.sweep import (
    ClusterError,
    StepObserver,
    StoreError,
    SweepStore,
    grid_study,
    run_study,
)

PAPER = TwoLinkParameters.paper("printed")
ARM = load_arm(PAPER)
KEEP = ["flip_time", "final_state", "peak_velocity"]


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR) as local:
        yield local


def _reference(arm, q0, v0, t_final, dt):
    """simulate_batch run directly on the points, one call, reduced the same way."""
    observer = StepObserver(q0, v0)
    traj = simulate_batch(arm, q0, v0, t_final, dt=dt, samples=2, threads=1, observe=observer, progress=False)
    return {"flip_time": observer.flip_time, "final_q": traj.q[-1], "final_v": traj.v[-1],
            "peak_velocity": observer.peak_velocity}


def _grid_points(study):
    values = study.space.values(tuple(slice(0, n) for n in study.shape))
    return study.initial_states(values, study.space.size)


def _assert_store_equals(store_path, study, reference):
    store = SweepStore.open(store_path)
    assert store.complete
    for name, expected in reference.items():
        got = store.read(name).reshape(expected.shape)
        np.testing.assert_array_equal(got, expected, err_msg=name)


def test_stored_results_equal_simulate_batch_exactly(cluster, tmp_path):
    study = grid_study(ARM, ["q1=-3:3:9", "q2=-3:3:8"], t_final=2.5, dt=0.01, keep=KEEP, chunk_points=16)
    assert study.n_chunks == 5  # two rows of 8 per chunk, the last one short
    report = run_study(study, tmp_path / "s.zarr", scheduler=cluster.scheduler_address)
    assert (report.chunks_computed, report.points_computed, report.workers) == (5, 72, 2)
    q0, v0 = _grid_points(study)
    reference = _reference(ARM, q0, v0, 2.5, 0.01)
    assert np.isfinite(reference["flip_time"]).sum() > 5  # some motions do flip in 2.5 s
    _assert_store_equals(tmp_path / "s.zarr", study, reference)


def test_a_spring_axis_runs_one_arm_per_stiffness(cluster, tmp_path):
    study = grid_study(ARM, ["k2=0,20", "q1=-2:2:5", "v2=-4,4"], t_final=1.0, dt=0.01, keep=KEEP, chunk_points=4)
    run_study(study, tmp_path / "k.zarr", scheduler=cluster.scheduler_address)
    store = SweepStore.open(tmp_path / "k.zarr")
    for i, k in enumerate([0.0, 20.0]):
        arm = load_arm(PAPER, springs=[None, Spring(k, 0.0)])
        q1, v2 = np.meshgrid(np.linspace(-2, 2, 5), [-4.0, 4.0], indexing="ij")
        q0 = np.stack([q1.ravel(), np.zeros(10)], axis=1)
        v0 = np.stack([np.zeros(10), v2.ravel()], axis=1)
        reference = _reference(arm, q0, v0, 1.0, 0.01)
        for name, expected in reference.items():
            np.testing.assert_array_equal(store.read(name)[i].reshape(expected.shape), expected,
                                          err_msg=f"{name} k2={k}")
    assert not np.array_equal(store.read("final_q")[0], store.read("final_q")[1])


def test_a_worker_killed_during_the_study_leaves_a_complete_store(cluster, tmp_path):
    study = grid_study(ARM, ["q1=-3:3:12", "q2=-1:1:10"], t_final=3.0, dt=0.005, keep=KEEP, chunk_points=10)
    with Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
    killed = []

    def kill_one(done, total):
        if done >= 1 and not killed:
            os.kill(pids[0], signal.SIGKILL)
            killed.append(done)

    report = run_study(study, tmp_path / "kill.zarr", scheduler=cluster.scheduler_address, progress=kill_one)
    assert killed and killed[0] < study.n_chunks  # the kill happened while chunks were still running
    assert report.chunks_computed == study.n_chunks == 12
    q0, v0 = _grid_points(study)
    _assert_store_equals(tmp_path / "kill.zarr", study, _reference(ARM, q0, v0, 3.0, 0.005))
    with Client(cluster) as client:
        client.wait_for_workers(2, timeout=30)


def test_a_second_run_of_a_finished_study_does_no_work(cluster, tmp_path):
    study = grid_study(ARM, ["q1=-1:1:4", "q2=0:1:3"], t_final=0.5, dt=0.01, keep=KEEP, chunk_points=6)
    run_study(study, tmp_path / "s.zarr", scheduler=cluster.scheduler_address)
    before = {p: p.stat().st_mtime_ns for p in (tmp_path / "s.zarr").rglob("*") if p.is_file()}
    # nothing listens on port 9: the rerun would fail if it tried to reach a cluster
    report = run_study(study, tmp_path / "s.zarr", scheduler="tcp://127.0.0.1:9")
    assert (report.chunks_skipped, report.chunks_computed, report.points_computed) == (2, 0, 0)
    after = {p: p.stat().st_mtime_ns for p in (tmp_path / "s.zarr").rglob("*") if p.is_file()}
    assert after == before


def test_an_interrupted_study_resumes_without_redoing_stored_chunks(cluster, tmp_path):
    study = grid_study(ARM, ["q1=-1:1:4", "q2=0:1:3"], t_final=0.5, dt=0.01, keep=["final_state"], chunk_points=3)
    store = SweepStore.create_or_open(tmp_path / "s.zarr", study)
    store.write_chunk((1, 0), {"final_q": np.full((1, 3, 2), -7.0), "final_v": np.full((1, 3, 2), -7.0)})
    report = run_study(study, tmp_path / "s.zarr", scheduler=cluster.scheduler_address)
    assert (report.chunks_skipped, report.chunks_computed) == (1, 3)
    final_q = SweepStore.open(tmp_path / "s.zarr").read("final_q")
    assert np.all(final_q[1] == -7.0)  # the recorded chunk was not recomputed
    q0, v0 = _grid_points(study)
    expected = _reference(ARM, q0, v0, 0.5, 0.01)["final_q"].reshape(4, 3, 2)
    np.testing.assert_array_equal(final_q[[0, 2, 3]], expected[[0, 2, 3]])


def test_a_store_from_another_study_is_refused_before_any_work(tmp_path):
    first = grid_study(ARM, ["q1=-1:1:4"], t_final=0.5, dt=0.01, keep=["final_state"])
    SweepStore.create_or_open(tmp_path / "s.zarr", first)
    other = grid_study(ARM, ["q1=-1:1:5"], t_final=0.5, dt=0.01, keep=["final_state"])
    with pytest.raises(StoreError, match=r"s.zarr: holds another study \(it differs in .*space"):
        run_study(other, tmp_path / "s.zarr", scheduler="tcp://127.0.0.1:9")


def test_an_unreachable_scheduler_is_a_cluster_error(tmp_path):
    study = grid_study(ARM, ["q1=-1:1:4"], t_final=0.5, dt=0.01, keep=["final_state"])
    with pytest.raises(ClusterError, match=r"cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        run_study(study, tmp_path / "s.zarr", scheduler="tcp://127.0.0.1:9", connect_timeout=0.5)


def test_cli_runs_shows_and_plots_a_study_on_its_own_local_cluster(tmp_path, capsys):
    store = tmp_path / "cli.zarr"
    args = ["sweep", "paper:printed", "--grid", "q1=-3:3:6", "--grid", "q2=-3:3:5", "--t-final", "1", "--dt", "0.01",
            "--keep", "flip_time,final_state", "--store", str(store), "--workers", "1", "--chunk", "10",
            "--no-progress"]
    assert main(args) == 0
    assert "3 chunks (30 motions x 100 steps)" in capsys.readouterr().out
    assert main(args) == 0
    assert "already complete (3 chunks); nothing to do" in capsys.readouterr().out
    assert main(["sweep", "show", str(store)]) == 0
    shown = capsys.readouterr().out
    assert "chunks      3/3 done (100.0 %)" in shown and "axis        q1        6 values from -3 to 3" in shown
    assert main(["sweep", "plot", str(store), "--out", str(tmp_path / "m.png"), "--component", "2"]) == 0
    assert (tmp_path / "m.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    study = SweepStore.open(store).study
    q0, v0 = _grid_points(study)
    traj = simulate_batch(ARM, q0, v0, 1.0, dt=0.01, samples=2, threads=1, progress=False)
    np.testing.assert_array_equal(SweepStore.open(store).read("final_q").reshape(-1, 2), traj.q[-1])


def test_cli_bad_grid_range_is_one_line_on_stderr(tmp_path, capsys):
    code = main(["sweep", "paper", "--grid", "q1=3:-3:10", "--t-final", "1", "--dt", "0.01",
                 "--store", str(tmp_path / "x.zarr")])
    err = capsys.readouterr().err
    assert code == 1
    assert err == "twolink sweep: error: --grid 'q1=3:-3:10': expected START < STOP, got 3.0 >= -3.0\n"
    assert not (tmp_path / "x.zarr").exists()


def test_random_samples_are_stored_per_point_and_match_simulate_batch(cluster, tmp_path):
    from twolink_pin.sweep import RandomSamples, Study

    space = RandomSamples((("q1", -3.0, 3.0), ("v2", -2.0, 2.0)), 37, seed=3)
    study = Study.create(ARM, space, t_final=1.0, dt=0.01, keep=KEEP, chunk_points=10, q0=[0.0, 0.5])
    run_study(study, tmp_path / "r.zarr", scheduler=cluster.scheduler_address)
    store = SweepStore.open(tmp_path / "r.zarr")
    table = space.table()
    np.testing.assert_array_equal(store.variable("q1"), table[:, 0])
    q0 = np.stack([table[:, 0], np.full(37, 0.5)], axis=1)
    v0 = np.stack([np.zeros(37), table[:, 1]], axis=1)
    reference = _reference(ARM, q0, v0, 1.0, 0.01)
    for name, expected in reference.items():
        np.testing.assert_array_equal(store.read(name), expected, err_msg=name)
    from twolink_pin.sweep import plot_map

    assert plot_map(store, tmp_path / "r.png", quantity="peak_velocity", x="q1", y="v2", component=2).exists()


def test_cli_reads_a_point_list_from_csv(tmp_path):
    import argparse

    from twolink_pin import ParameterError
    from twolink_pin.cli.sweep import _space

    (tmp_path / "p.csv").write_text("q1,k2\n0.5,10\n-1,0\n")
    space = _space(argparse.Namespace(grid=[], random=[], points=str(tmp_path / "p.csv"), samples_count=None, seed=0))
    assert space.names == ("q1", "k2") and space.table == ((0.5, 10.0), (-1.0, 0.0))
    (tmp_path / "bad.csv").write_text("q1,k2\n0.5,x\n")
    with pytest.raises(ParameterError, match=r"bad.csv line 2: 'x' is not a number"):
        _space(argparse.Namespace(grid=[], random=[], points=str(tmp_path / "bad.csv"), samples_count=None, seed=0))
    with pytest.raises(ParameterError, match=r"--random needs --samples-count N"):
        _space(argparse.Namespace(grid=[], random=["q1=0:1"], points=None, samples_count=None, seed=0))


def test_a_scheduler_without_workers_is_a_cluster_error(tmp_path):
    study = grid_study(ARM, ["q1=-1:1:4"], t_final=0.5, dt=0.01, keep=["final_state"])
    with (LocalCluster(n_workers=0, processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0",
                       silence_logs=logging.ERROR) as empty,
          pytest.raises(ClusterError, match=r"has no workers after 0.5 s")):
        run_study(study, tmp_path / "s.zarr", scheduler=empty.scheduler_address, connect_timeout=0.5)
    assert SweepStore.open(tmp_path / "s.zarr").progress() == (0, 1)  # the empty store stays, to resume


def test_a_compiled_study_runs_on_two_in_process_workers_and_stores_the_same_values(tmp_path):
    from twolink_pin.sweep.runner import releases_gil

    study = grid_study(ARM, ["q1=-3:3:9", "q2=-3:3:8"], t_final=2.5, dt=0.01, keep=KEEP, chunk_points=16)
    assert releases_gil(study)
    assert not releases_gil(grid_study(ARM, ["q1=-3:3:9"], t_final=1.0, dt=0.01, backend="closed-form"))
    report = run_study(study, tmp_path / "s.zarr", workers=2)
    assert (report.workers, report.threads, report.chunks_computed) == (2, 2, 5)
    # every chunk computes inside the timed part, so two threads cannot have computed longer than 2 x its time
    assert 0 < report.compute_seconds <= 2 * report.seconds and report.overhead_fraction >= 0
    assert report.overhead_fraction == pytest.approx(2 * report.seconds / report.compute_seconds - 1)
    q0, v0 = _grid_points(study)
    _assert_store_equals(tmp_path / "s.zarr", study, _reference(ARM, q0, v0, 2.5, 0.01))


def test_the_overhead_verdict_follows_the_measured_times(tmp_path):
    from twolink_pin.benchmarks.flip_map import MAX_OVERHEAD, chunk_costs
    from twolink_pin.sweep import SweepReport

    study = grid_study(ARM, ["q1=-3:3:9"], t_final=1.0, dt=0.01, chunk_points=3)
    for compute, met in ((19.0, True), (16.0, False)):  # 2 threads x 10 s: 1/19 and 4/16 of the compute idle
        report = SweepReport(tmp_path, 3, 0, 3, 9, 100, 10.0, 2, threads=2, compute_seconds=compute)
        costs = chunk_costs(study, report, 12.0)
        assert costs["overhead_fraction"] == pytest.approx(20.0 / compute - 1)
        assert costs["overhead_met"] is met and (costs["overhead_fraction"] <= MAX_OVERHEAD) is met
        assert costs["outside_seconds"] == pytest.approx(2.0)
    assert SweepReport(tmp_path, 3, 3, 0, 0, 100, 0.0, 0).overhead_fraction is None
