"""The Zarr store: layout, chunk-by-chunk writes with completion records, refusals."""

from __future__ import annotations

import json

import numpy as np
import pytest

from twolink_pin import TwoLinkParameters, load_arm
from twolink_pin.sweep import StoreError, SweepStore, grid_study
from twolink_pin.sweep import store as store_module

ARM = load_arm(TwoLinkParameters.paper("printed"))


def _study(**kwargs):
    args = {"t_final": 1.0, "dt": 0.01, "keep": ["flip_time", "final_state", "energy_drift"], "chunk_points": 12}
    args.update(kwargs)
    return grid_study(ARM, ["q1=-1:1:5", "q2=0:1:6"], **args)


def test_new_store_has_one_array_per_quantity_chunked_like_the_tasks(tmp_path):
    study = _study()
    store = SweepStore.create_or_open(tmp_path / "s.zarr", study)
    assert study.chunk == (2, 6) and study.chunk_counts == (3, 1)
    assert store.array_names() == ["flip_time", "final_q", "final_v", "energy_drift"]
    import zarr

    group = zarr.open_group(str(tmp_path / "s.zarr"), mode="r")
    assert group["flip_time"].shape == (5, 6, 2) and group["flip_time"].chunks == (2, 6, 2)
    assert tuple(group["flip_time"].metadata.dimension_names) == ("q1", "q2", "link")
    assert group["energy_drift"].shape == (5, 6) and group["energy_drift"].attrs["unit"] == "J"
    np.testing.assert_array_equal(group["q2"][...], np.linspace(0, 1, 6))
    meta = group.attrs["twolink_sweep"]
    assert meta["study_id"] == study.study_id and meta["study"] == json.loads(json.dumps(study.description()))
    assert np.all(np.isnan(store.read("flip_time")))
    assert store.pending() == [(0, 0), (1, 0), (2, 0)] and not store.complete


def test_written_chunks_are_recorded_and_survive_reopening(tmp_path):
    study = _study()
    store = SweepStore.create_or_open(tmp_path / "s.zarr", study)
    last = {"flip_time": np.full((1, 6, 2), 3.0), "final_q": np.ones((1, 6, 2)), "final_v": np.zeros((1, 6, 2)),
            "energy_drift": np.full((1, 6), 0.5)}
    store.write_chunk((2, 0), last)  # the short last chunk (rows 4..4)
    again = SweepStore.create_or_open(tmp_path / "s.zarr", _study())
    assert again.progress() == (1, 3) and again.pending() == [(0, 0), (1, 0)]
    flips = again.read("flip_time")
    assert np.all(flips[4] == 3.0) and np.all(np.isnan(flips[:4]))


def test_a_chunk_of_the_wrong_shape_is_refused_and_not_recorded(tmp_path):
    store = SweepStore.create_or_open(tmp_path / "s.zarr", _study(keep=["energy_drift"]))
    with pytest.raises(StoreError, match=r"chunk \(0, 0\) of energy_drift has shape \(2, 5\), expected \(2, 6\)"):
        store.write_chunk((0, 0), {"energy_drift": np.zeros((2, 5))})
    assert store.progress() == (0, 3)


def test_a_store_from_another_study_is_refused(tmp_path):
    SweepStore.create_or_open(tmp_path / "s.zarr", _study())
    with pytest.raises(StoreError, match=r"holds another study \(it differs in .*t_final \(1.0 there, 2.0 here\)"):
        SweepStore.create_or_open(tmp_path / "s.zarr", _study(t_final=2.0))


def test_a_folder_that_is_not_a_sweep_store_is_refused(tmp_path):
    import zarr

    zarr.open_group(str(tmp_path / "other.zarr"), mode="w").attrs["x"] = 1
    with pytest.raises(StoreError, match=r"a Zarr store, but not a twolink sweep"):
        SweepStore.create_or_open(tmp_path / "other.zarr", _study())
    (tmp_path / "plain.zarr").mkdir()
    with pytest.raises(StoreError, match=r"plain.zarr: "):
        SweepStore.open(tmp_path / "plain.zarr")
    with pytest.raises(StoreError, match=r"no such sweep store"):
        SweepStore.open(tmp_path / "missing.zarr")
    with pytest.raises(StoreError, match=r"name must end in .zarr"):
        SweepStore.create_or_open(tmp_path / "out.h5", _study())


def test_a_tampered_description_is_refused(tmp_path):
    import zarr

    SweepStore.create_or_open(tmp_path / "s.zarr", _study())
    group = zarr.open_group(str(tmp_path / "s.zarr"), mode="r+")
    meta = group.attrs["twolink_sweep"]
    meta["study"]["dt"] = 0.02
    group.attrs["twolink_sweep"] = meta
    with pytest.raises(StoreError, match=r"does not match its study_id"):
        SweepStore.open(tmp_path / "s.zarr")


def test_a_failed_creation_leaves_nothing_behind(tmp_path, monkeypatch):
    def broken(path, study):
        (path / "half-written").write_text("x")
        raise OSError("disk full")

    monkeypatch.setattr(store_module, "_initialise", broken)
    with pytest.raises(StoreError, match="disk full"):  # the OSError, named with the store
        SweepStore.create_or_open(tmp_path / "s.zarr", _study())
    assert list(tmp_path.iterdir()) == []
