"""Maps of stored quantities, drawn from synthetic stores made here."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("zarr", reason="the sweep extra (zarr) is not installed")

from matplotlib.image import imread

from twolink_pin import ParameterError, TwoLinkParameters, load_arm
from twolink_pin.sweep import StoreError, SweepStore, grid_study, plot_map
from twolink_pin.sweep.plots import _component, _grid_slice

ARM = load_arm(TwoLinkParameters.paper("printed"))


def _store(tmp_path, axes, keep=("flip_time",)):
    study = grid_study(ARM, axes, t_final=10.0, dt=0.01, keep=list(keep))
    store = SweepStore.create_or_open(tmp_path / "p.zarr", study)
    return study, store


def _fill_flips(study, store):
    """flip_time of link 1 = q1 + 5, link 2 = NaN where q2 < 0 else q2 + 1 (synthetic)."""
    values = study.space.values(tuple(slice(0, n) for n in study.shape))
    link1 = (values["q1"] + 5.0).reshape(study.shape)
    link2 = np.where(values["q2"] < 0, np.nan, values["q2"] + 1.0).reshape(study.shape)
    full = np.stack([link1, link2], axis=-1)
    for index in study.chunk_indices():
        store.write_chunk(index, {"flip_time": full[study.region(index)]})
    return full


def test_flip_map_is_a_png_with_never_flipped_points_white(tmp_path):
    study, store = _store(tmp_path, ["q1=-3:3:40", "q2=-3:3:30"])
    _fill_flips(study, store)
    out = plot_map(store, tmp_path / "map.png", component=2, dpi=80)
    image = imread(out)
    assert image.shape[2] in (3, 4) and image.shape[0] > 200
    white = np.all(image[..., :3] > 0.99, axis=-1)
    assert white.mean() > 0.2  # half the map (q2 < 0) has no flip and the margins are white


def test_component_any_is_the_earlier_flip_of_the_two_links(tmp_path):
    study, store = _store(tmp_path, ["q1=-3:3:4", "q2=-3:3:5"])
    full = _fill_flips(study, store)
    first, label = _component(store, "flip_time", "any")
    expected = np.where(np.isnan(full[..., 1]), full[..., 0], np.fmin(full[..., 0], full[..., 1]))
    np.testing.assert_array_equal(first, expected)
    assert label == "first flip of either link [s]"


def test_a_third_axis_must_be_fixed_and_the_nearest_value_is_used(tmp_path):
    study, store = _store(tmp_path, ["q1=-1:1:3", "k1=0,10,20", "q2=0:1:4"], keep=("energy_drift",))
    data = np.arange(36, dtype=float).reshape(3, 3, 4)
    for index in study.chunk_indices():
        store.write_chunk(index, {"energy_drift": data[study.region(index)]})
    with pytest.raises(ParameterError, match=r"the grid also sweeps k1 \(3 values from 0 to 20\); give its value"):
        plot_map(store, tmp_path / "e.png", quantity="energy_drift", x="q1", y="q2")
    plane, notes = _grid_slice(store, data, "q1", "q2", {"k1": 12.0})
    np.testing.assert_array_equal(plane, data[:, 1, :].T)  # rows are y = q2, columns x = q1
    assert notes == ["k1 = 10"]
    assert plot_map(store, tmp_path / "e.png", quantity="energy_drift", x="q2", y="q1", fixed={"k1": 20}).exists()


def test_bad_axes_components_and_arrays_are_refused(tmp_path):
    _, store = _store(tmp_path, ["q1=-3:3:4", "q2=-3:3:5"], keep=("flip_time", "final_state"))
    with pytest.raises(ParameterError, match=r"x = 'v1' is not swept; swept: q1, q2"):
        plot_map(store, tmp_path / "x.png", x="v1")
    with pytest.raises(ParameterError, match=r"x and y must be two different variables"):
        plot_map(store, tmp_path / "x.png", x="q1", y="q1")
    with pytest.raises(ParameterError, match=r"component must be a joint number 1..2, got 3"):
        plot_map(store, tmp_path / "x.png", quantity="final_q", component=3)
    with pytest.raises(ParameterError, match=r"component 'any' is for flip_time"):
        plot_map(store, tmp_path / "x.png", quantity="final_q", component="any")
    with pytest.raises(StoreError, match=r"no array 'peak_velocity'; it has flip_time, final_q, final_v"):
        plot_map(store, tmp_path / "x.png", quantity="peak_velocity")
    assert not (tmp_path / "x.png").exists()
