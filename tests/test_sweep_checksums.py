"""Chunk digests of sweep stores: a flipped byte, a swapped or deleted chunk is caught on
read, listed by damaged() and recomputed on resume; intact stores (all-NaN chunks too)
read clean.  Also the sweep's size limit and the plot's --at rule."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("zarr", reason="the sweep extra (zarr) is not installed")

from twolink_pin import ParameterError, TwoLinkParameters, load_arm
from twolink_pin.sweep import StoreError, SweepStore, compute_chunk, grid_study, parse_axis, plot_map
from twolink_pin.sweep.store import chunk_digest

ARM = load_arm(TwoLinkParameters.paper("slender-rod"))
AXES = ["q1=-3:3:6", "q2=-3:3:5"]


def _study(axes=AXES, t_final=2.0):
    return grid_study(ARM, axes, t_final=t_final, dt=0.01, keep=["flip_time", "final_state"], chunk_points=10,
                      backend="closed-form")


def _store(tmp_path, axes=AXES, t_final=2.0):
    study = _study(axes, t_final)
    store = SweepStore.create_or_open(tmp_path / "s.zarr", study)
    for index in study.chunk_indices():
        store.write_chunk(index, compute_chunk(study, index, threads=1))
    return store


def test_the_digest_changes_with_one_bit_the_index_or_the_name_but_not_the_nan_payload():
    data = np.linspace(0.0, 1.0, 10).reshape(2, 5)
    base = chunk_digest("final_q", (1, 0), data)
    flipped = data.copy()
    flipped.reshape(-1).view(np.uint8)[17] ^= 1
    assert chunk_digest("final_q", (1, 0), flipped) != base
    assert chunk_digest("final_q", (0, 0), data) != base
    assert chunk_digest("final_v", (1, 0), data) != base
    nan = np.full(3, np.nan)
    other_nan = np.frombuffer(np.array([0xFFF8000000000001] * 3, dtype=np.uint64).tobytes(), dtype=np.float64)
    assert np.all(np.isnan(other_nan)) and chunk_digest("x", (0,), nan) == chunk_digest("x", (0,), other_nan)


def test_an_intact_store_verifies_and_reads_the_values_written(tmp_path):
    store = _store(tmp_path)
    assert store.damaged() == {}
    study = store.study
    expected = np.concatenate([compute_chunk(study, ix, threads=1)["final_q"] for ix in study.chunk_indices()])
    np.testing.assert_array_equal(store.read("final_q"), expected)


def test_a_store_without_any_flip_reads_clean(tmp_path):
    store = _store(tmp_path, t_final=0.05)  # every flip_time chunk is NaN, which zarr does not write
    assert not [p for p in (tmp_path / "s.zarr" / "flip_time").rglob("*") if p.is_file() and p.name != "zarr.json"]
    assert store.damaged() == {} and np.all(np.isnan(store.read("flip_time")))


def test_a_flipped_byte_is_caught_on_read_listed_and_forgotten(tmp_path):
    _store(tmp_path)
    chunk = tmp_path / "s.zarr" / "final_v" / "c" / "2" / "0" / "0"
    blob = bytearray(chunk.read_bytes())
    blob[len(blob) // 2] ^= 0x04
    chunk.write_bytes(bytes(blob))
    reopened = SweepStore.open(tmp_path / "s.zarr", mode="r+")
    with pytest.raises(StoreError, match=r"chunk \(2, 0\) of final_v"):
        reopened.read("final_v")
    assert list(reopened.damaged()) == [(2, 0)]
    reopened.read("final_q")  # the other arrays of the chunk are still readable
    reopened.forget([(2, 0)])
    assert reopened.pending() == [(2, 0)]
    reopened.write_chunk((2, 0), compute_chunk(reopened.study, (2, 0), threads=1))
    assert reopened.damaged() == {}


def test_swapped_and_deleted_chunks_are_caught(tmp_path):
    store = _store(tmp_path)
    folder = tmp_path / "s.zarr" / "final_q" / "c"
    a, b = folder / "0" / "0" / "0", folder / "1" / "0" / "0"
    data_a, data_b = a.read_bytes(), b.read_bytes()
    a.write_bytes(data_b)
    b.write_bytes(data_a)
    (tmp_path / "s.zarr" / "flip_time" / "c" / "2" / "0" / "0").unlink()
    assert sorted(store.damaged()) == [(0, 0), (1, 0), (2, 0)]


def test_run_study_recomputes_damaged_chunks_and_reports_them(tmp_path):
    pytest.importorskip("distributed", reason="the sweep extra (dask[distributed]) is not installed")
    from twolink_pin.sweep import run_study

    store = _store(tmp_path)
    (tmp_path / "s.zarr" / "final_q" / "c" / "1" / "0" / "0").unlink()
    report = run_study(_study(), tmp_path / "s.zarr", workers=1)
    assert [ix for ix, _ in report.repaired] == [(1, 0)] and "final_q" in report.repaired[0][1]
    assert report.chunks_computed == 1 and report.chunks_skipped == 2
    np.testing.assert_array_equal(SweepStore.open(store.path).read("final_q")[2:4],
                                  compute_chunk(store.study, (1, 0), threads=1)["final_q"])


def test_the_point_limit_and_its_keyword():
    with pytest.raises(ParameterError, match="100000000 points, over the limit of 4194304"):
        parse_axis("q1=0:1:100000000")
    assert len(parse_axis("q1=0:1:5000", max_points=5000)) == 5000
    with pytest.raises(ParameterError, match=r"the study's grid \(300 x 300\): 90000 points, over the limit of 1000"):
        grid_study(ARM, ["q1=0:1:300", "q2=0:1:300"], t_final=0.1, dt=0.01, max_points=1000)


def test_unknown_method_or_backend_is_refused_by_the_study():
    with pytest.raises(ParameterError, match="method 'nope'"):
        grid_study(ARM, ["q1=0:1:3"], t_final=0.1, dt=0.01, method="nope")
    with pytest.raises(ParameterError, match="backend 'gpu'"):
        grid_study(ARM, ["q1=0:1:3"], t_final=0.1, dt=0.01, backend="gpu")


def test_at_takes_a_value_within_half_a_grid_step_only(tmp_path):
    store = _store(tmp_path, axes=["q1=-3:3:6", "q2=-3:3:5", "v1=0:1:3"], t_final=0.5)
    assert plot_map(store, tmp_path / "a.png", fixed={"v1": 1.24}).exists()  # nearest 1.0, step 0.5
    with pytest.raises(ParameterError, match="v1=1.26 is not on the grid"):
        plot_map(store, tmp_path / "b.png", fixed={"v1": 1.26})
    with pytest.raises(ParameterError, match="v1=-0.3 is not on the grid"):
        plot_map(store, tmp_path / "c.png", fixed={"v1": -0.3})
