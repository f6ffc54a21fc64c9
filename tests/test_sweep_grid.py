"""Grid, list and random point sets; chunking; study validation and identity."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from twolink_pin import ParameterError, StateError, TwoLinkParameters, load_arm
from twolink_pin.sweep import (
    Grid,
    PointList,
    RandomSamples,
    Study,
    chunk_shape,
    grid_study,
    parse_axis,
)
from twolink_pin.sweep.grid import (
    chunk_grid,
    chunk_region,
    parse_bounds,
    parse_variable,
    region_shape,
)

ARM = load_arm(TwoLinkParameters.paper("printed"))


def test_range_axis_is_linspace_with_both_ends():
    axis = parse_axis("q1=-3.14:3.14:512")
    assert axis.name == "q1"
    np.testing.assert_array_equal(axis.array, np.linspace(-3.14, 3.14, 512))
    assert axis.values[0] == -3.14 and axis.values[-1] == 3.14


def test_list_axis_keeps_the_values_in_order():
    assert parse_axis("k1=10, 0,20.5").values == (10.0, 0.0, 20.5)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("q1=-3:3:1", r"N must be an integer >= 2, got 1"),
        ("q1=-3:3:2.5", r"N must be an integer >= 2, got '2.5'"),
        ("q1=3:-3:10", r"expected START < STOP, got 3.0 >= -3.0"),
        ("q1=1:1:10", r"expected START < STOP"),
        ("q1=a:3:10", r"START: 'a' is not a number"),
        ("q1=-3:inf:10", r"STOP: 'inf' is not finite"),
        ("q1=-3:3", r"a range is START:STOP:N \(three fields\), got 2"),
        ("q1", r"expected NAME=START:STOP:N"),
        ("q1=", r"expected NAME=START:STOP:N"),
        ("x7=0:1:3", r"'x7' is not a sweepable variable"),
        ("q0=0:1:3", r"'q0' is not a sweepable variable"),
        ("k1=1,2,1", r"the list repeats a value"),
    ],
)
def test_bad_axis_gets_the_library_error(text, message):
    with pytest.raises(ParameterError, match=message):
        parse_axis(text)


def test_variable_names_are_parsed_by_kind_and_joint():
    assert parse_variable("q1") == ("q", 0)
    assert parse_variable("q02") == ("q0", 1)
    assert parse_variable("v12") == ("v", 11)
    assert parse_variable("d2") == ("d", 1)
    assert parse_variable("lc1") == ("lc1", None)


def test_random_bounds_parse_and_refuse_empty_interval():
    assert parse_bounds("v2=-1:2") == ("v2", -1.0, 2.0)
    with pytest.raises(ParameterError, match="expected LOW < HIGH"):
        parse_bounds("v2=2:2")
    with pytest.raises(ParameterError, match="expected NAME=LOW:HIGH"):
        parse_bounds("v2=0:1:5")


def test_grid_points_are_the_c_ordered_product():
    grid = Grid((parse_axis("q1=0,1,2"), parse_axis("v2=10,20")))
    values = grid.values((slice(0, 3), slice(0, 2)))
    expected = list(itertools.product([0.0, 1.0, 2.0], [10.0, 20.0]))
    assert list(zip(values["q1"], values["v2"])) == expected


def test_duplicate_axis_is_refused():
    with pytest.raises(ParameterError, match="variable q1 is given twice"):
        Grid((parse_axis("q1=0,1"), parse_axis("q1=2,3")))


def test_random_samples_are_reproducible_and_inside_bounds():
    space = RandomSamples((("q1", -1.0, 1.0), ("k2", 0.0, 50.0)), 1000, seed=7)
    a = space.values((slice(0, 1000),))
    b = RandomSamples((("q1", -1.0, 1.0), ("k2", 0.0, 50.0)), 1000, seed=7).values((slice(200, 300),))
    np.testing.assert_array_equal(a["q1"][200:300], b["q1"])
    assert a["q1"].min() >= -1.0 and a["q1"].max() < 1.0 and a["k2"].min() >= 0.0
    other = RandomSamples((("q1", -1.0, 1.0), ("k2", 0.0, 50.0)), 1000, seed=8).values((slice(0, 1000),))
    assert not np.array_equal(a["q1"], other["q1"])


def test_point_list_refuses_ragged_rows():
    with pytest.raises(ParameterError, match=r"point 1 has 1 values, expected 2 \(q1, q2\)"):
        PointList(("q1", "q2"), ((0.0, 1.0), (2.0,)))


@pytest.mark.parametrize(
    ("shape", "target", "expected"),
    [((512, 512), 4096, (8, 512)), ((10, 7), 100, (10, 7)), ((3, 1000), 64, (1, 64)), ((5, 4, 6), 50, (2, 4, 6))],
)
def test_chunk_shape_keeps_trailing_axes_whole(shape, target, expected):
    assert chunk_shape(shape, target) == expected


def test_chunks_cover_every_point_exactly_once():
    shape = (7, 5, 3)
    chunks = chunk_shape(shape, 8)
    seen = np.zeros(shape, dtype=int)
    for index in np.ndindex(*chunk_grid(shape, chunks)):
        region = chunk_region(index, shape, chunks)
        assert all(n >= 1 for n in region_shape(region))
        seen[region] += 1
    assert np.all(seen == 1)


def test_study_refuses_out_of_range_variables():
    with pytest.raises(ParameterError, match=r"variable k1: value -5.0 out of range; expected k1 >= 0"):
        grid_study(ARM, ["q1=0:1:3", "k1=-5:5:3"], t_final=1.0, dt=0.01)
    with pytest.raises(ParameterError, match=r"variable m2: value 0.0 out of range; expected m2 > 0"):
        grid_study(ARM, ["m2=0,1"], t_final=1.0, dt=0.01)
    with pytest.raises(ParameterError, match=r"variable d2: value -1.0 out of range"):
        Study.create(ARM, RandomSamples((("d2", -1.0, 1.0),), 10), t_final=1.0, dt=0.01)


def test_study_refuses_variables_the_arm_does_not_have():
    with pytest.raises(ParameterError, match=r"variable q3: the arm has 2 joints"):
        grid_study(ARM, ["q3=0:1:3"], t_final=1.0, dt=0.01)
    urdf_arm = load_arm(ARM.urdf)
    with pytest.raises(ParameterError, match=r"variable m1: a parameter of TwoLinkParameters can be swept only"):
        grid_study(urdf_arm, ["m1=1,2"], t_final=1.0, dt=0.01, keep=["final_state"])
    with pytest.raises(ParameterError, match=r"flip_time needs the planar two-link arm"):
        grid_study(urdf_arm, ["q1=0,1"], t_final=1.0, dt=0.01, keep=["flip_time"])


def test_study_refuses_bad_times_and_quantities():
    with pytest.raises(ParameterError, match=r"not a whole number of steps dt = 0.03 s"):
        grid_study(ARM, ["q1=0,1"], t_final=1.0, dt=0.03)
    with pytest.raises(StateError, match=r"dt must be finite and > 0 s"):
        grid_study(ARM, ["q1=0,1"], t_final=1.0, dt=0.0)
    with pytest.raises(ParameterError, match=r"--keep 'flips': unknown quantity"):
        grid_study(ARM, ["q1=0,1"], t_final=1.0, dt=0.01, keep=["flips"])
    with pytest.raises(ParameterError, match=r"energy_drift samples = 4: the 100 steps must split into 3"):
        grid_study(ARM, ["q1=0,1"], t_final=1.0, dt=0.01, keep=["energy_drift"], samples=4)


def test_study_identity_follows_its_description():
    a = grid_study(ARM, ["q1=0:1:4", "q2=0:1:3"], t_final=1.0, dt=0.01)
    b = grid_study(load_arm(TwoLinkParameters.paper("printed")), ["q1=0:1:4", "q2=0:1:3"], t_final=1.0, dt=0.01)
    assert a.study_id == b.study_id
    assert Study.from_description(a.description()).study_id == a.study_id
    changed = [
        grid_study(ARM, ["q1=0:1:4", "q2=0:1:3"], t_final=2.0, dt=0.01),
        grid_study(ARM, ["q1=0:1:4", "q2=0:1:4"], t_final=1.0, dt=0.01),
        grid_study(load_arm(TwoLinkParameters.paper("slender-rod")), ["q1=0:1:4", "q2=0:1:3"], t_final=1.0, dt=0.01),
        grid_study(ARM.replace(springs=[5.0, None]), ["q1=0:1:4", "q2=0:1:3"], t_final=1.0, dt=0.01),
        grid_study(ARM, ["q1=0:1:4", "q2=0:1:3"], t_final=1.0, dt=0.01, v0=[0.0, 1.0]),
    ]
    assert len({s.study_id for s in changed} | {a.study_id}) == len(changed) + 1


def test_arm_groups_build_one_arm_per_distinct_spring_and_parameter_value():
    study = grid_study(ARM, ["k1=0,10", "m2=1,2", "q1=0:1:3"], t_final=1.0, dt=0.01)
    values = study.space.values(study.region((0, 0, 0)))
    groups = study.arm_groups(values, 12)
    assert len(groups) == 4
    for arm, rows in groups:
        assert len(rows) == 3
        assert np.all(values["k1"][rows] == arm.stiffness[0])
        assert np.all(values["m2"][rows] == arm.parameters.m2)
        assert arm.parameters.m1 == 1.0 and arm.stiffness[1] == 0.0


def test_the_default_chunk_is_a_motion_step_budget_capped_by_its_bytes():
    from twolink_pin.sweep.study import CHUNK_BYTES, CHUNK_MOTION_STEPS

    assert (CHUNK_MOTION_STEPS, CHUNK_BYTES) == (8_388_608, 67_108_864)
    arm = load_arm(TwoLinkParameters.paper("printed"))
    map_axes = ["q1=-3:3:512", "q2=-3:3:512"]
    # 10 s of 0.01 s steps: 8388608 / 1000 = 8388 points, whole rows of 512: 16 rows
    assert grid_study(arm, map_axes, t_final=10.0, dt=0.01).chunk == (16, 512)
    # 1 s: 83886 points, 163 rows
    assert grid_study(arm, map_axes, t_final=1.0, dt=0.01).chunk == (163, 512)
    # energy_drift at 1001 samples: the bytes bind first, 2^26 B / (8 B (1001 (2 x 2 + 8) + 8 x 2 + 32)) = 695
    assert grid_study(arm, ["q1=-3:3:4096"], t_final=10.0, dt=0.01, keep=["energy_drift"], samples=1001).chunk == (695,)
    # and an explicit chunk_points still wins
    assert grid_study(arm, map_axes, t_final=10.0, dt=0.01, chunk_points=4096).chunk == (8, 512)


def test_a_default_chunk_s_arrays_stay_within_the_byte_cap():
    """Measured, not estimated: the peak of NumPy's allocations computing one chunk of
    the study whose bytes bound its chunk (many samples) is within CHUNK_BYTES."""
    import tracemalloc

    from twolink_pin.sweep import compute_chunk
    from twolink_pin.sweep.study import CHUNK_BYTES

    arm = load_arm(TwoLinkParameters.paper("printed"))
    study = grid_study(arm, ["q1=-3:3:2000"], t_final=2.0, dt=0.001, keep=["energy_drift", "flip_time"],
                       samples=2001)
    compute_chunk(study, (1,))  # the kernel loaded (and its caches filled) before measuring
    tracemalloc.start()
    try:
        compute_chunk(study, (0,))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert study.chunk[0] < 2000 and CHUNK_BYTES / 2 < peak <= CHUNK_BYTES, (study.chunk, peak)
