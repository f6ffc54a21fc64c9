"""Hostile sweep stores and sweep command lines (issue 12 items 18 and 19).

A small store is computed here chunk by chunk without Dask (``compute_chunk`` then
``write_chunk``, what the runner does), then its chunk files are deleted, swapped,
truncated or changed by one byte.  Only the resume cases start a (one-worker) cluster.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from tests.hostile.corpus import Accepted, CliCall, Refused, case
from twolink_pin.errors import OutputPathError, ParameterError, StoreError

_AXES = ("q1=-3:3:6", "q2=-3:3:5")  # every chunk has flips within 2 s


def _study(axes: tuple[str, ...] = _AXES, t_final: float = 2.0) -> Any:
    from twolink_pin import TwoLinkParameters, load_arm
    from twolink_pin.sweep import grid_study

    arm = load_arm(TwoLinkParameters.paper("slender-rod"))
    return grid_study(arm, list(axes), t_final=t_final, dt=0.01, keep=["flip_time", "final_state"],
                      chunk_points=10, backend="closed-form")


def _store(tmp: Path, axes: tuple[str, ...] = _AXES, t_final: float = 2.0) -> Path:
    """A finished store ``s.zarr``: a 6 x 5 grid in three chunks of 2 x 5 points."""
    from twolink_pin.sweep import SweepStore, compute_chunk

    study = _study(axes, t_final)
    store = SweepStore.create_or_open(tmp / "s.zarr", study)
    for index in study.chunk_indices():
        store.write_chunk(index, compute_chunk(study, index, threads=1))
    return tmp / "s.zarr"


def _chunk(path: Path, array: str, index: tuple[int, ...]) -> Path:
    """The file of chunk ``index`` of ``array`` (zarr 3's default ``c/i/j/...`` keys)."""
    return path.joinpath(array, "c", *map(str, index))


def _flip(target: Path, at: int, bit: int) -> None:
    """Flip one bit of byte ``at`` (negative: from the end) of file ``target``."""
    blob = bytearray(target.read_bytes())
    blob[at] ^= bit
    target.write_bytes(bytes(blob))


def _swap(a: Path, b: Path) -> None:
    """Swap the contents of two chunk files."""
    data_a, data_b = a.read_bytes(), b.read_bytes()
    a.write_bytes(data_b)
    b.write_bytes(data_a)


def _read(path: Path, name: str = "flip_time"):  # noqa: ANN202
    from twolink_pin.sweep import SweepStore

    return lambda: SweepStore.open(path).read(name)


# ---------------------------------------------------------------------- item 18: damaged chunks
@case("sweeps/deleted-chunk-file", 18, Refused(StoreError, ("s.zarr", "chunk (1, 0)", "flip_time", "checksum")))
def _deleted(tmp: Path):  # noqa: ANN202
    path = _store(tmp)
    _chunk(path, "flip_time", (1, 0, 0)).unlink()
    return _read(path)


@case("sweeps/swapped-chunk-files", 18, Refused(StoreError, ("s.zarr", "chunk (0, 0)", "final_q")))
def _swapped(tmp: Path):  # noqa: ANN202
    path = _store(tmp)
    _swap(_chunk(path, "final_q", (0, 0, 0)), _chunk(path, "final_q", (2, 0, 0)))
    return _read(path, "final_q")


@case("sweeps/one-byte-flipped", 18, Refused(StoreError, ("s.zarr", "chunk (2, 0)", "final_v")))
def _flipped(tmp: Path):  # noqa: ANN202
    path = _store(tmp)
    target = _chunk(path, "final_v", (2, 0, 0))
    _flip(target, target.stat().st_size // 2, 0x10)
    return _read(path, "final_v")


@case("sweeps/truncated-chunk-file", 18, Refused(StoreError, ("s.zarr", "chunk (1, 0)", "final_q")))
def _truncated(tmp: Path):  # noqa: ANN202
    path = _store(tmp)
    target = _chunk(path, "final_q", (1, 0, 0))
    target.write_bytes(target.read_bytes()[:7])
    return _read(path, "final_q")


@case("sweeps/garbage-chunk-file", 18, Refused(StoreError, ("s.zarr", "chunk (0, 0)", "flip_time")))
def _garbage(tmp: Path):  # noqa: ANN202
    path = _store(tmp)
    _chunk(path, "flip_time", (0, 0, 0)).write_bytes(os.urandom(300))
    return _read(path)


@case("sweeps/chunk-of-another-store", 18, Refused(StoreError, ("s.zarr", "chunk (1, 0)", "final_q")))
def _foreign(tmp: Path):  # noqa: ANN202
    (tmp / "other").mkdir()
    other = _store(tmp / "other", axes=("q1=-3:3:6", "q2=-2.5:3:5"))
    path = _store(tmp)
    shutil.copyfile(_chunk(other, "final_q", (1, 0, 0)), _chunk(path, "final_q", (1, 0, 0)))
    shutil.rmtree(tmp / "other")
    return _read(path, "final_q")


@case("sweeps/digest-record-flipped", 18, Refused(StoreError, ("s.zarr", "chunk (1, 0)")))
def _digest_flipped(tmp: Path):  # noqa: ANN202
    path = _store(tmp)
    target = _chunk(path, "_digest", (1, 0, 0, 0))
    _flip(target, target.stat().st_size // 2, 0x01)
    return _read(path, "final_q")


@case("sweeps/array-metadata-corrupt", 18, Refused(StoreError, ("s.zarr", "flip_time", "zarr.json")))
def _array_meta(tmp: Path):  # noqa: ANN202
    path = _store(tmp)
    (path / "flip_time" / "zarr.json").write_text('{"zarr_format": 3, "node_type": "arr')
    return _read(path)


@case("sweeps/group-metadata-corrupt", 18, Refused(StoreError, ("s.zarr",)))
def _group_meta(tmp: Path):  # noqa: ANN202
    path = _store(tmp)
    (path / "zarr.json").write_bytes(b"\x00\xff not json")
    return _read(path)


def _all_nan(values: Any) -> None:
    assert values.shape == (6, 5, 2) and np.all(np.isnan(values)), values


@case("sweeps/intact-store-without-flips-reads-clean", 18, Accepted(_all_nan))
def _no_flips(tmp: Path):  # noqa: ANN202
    return _read(_store(tmp, t_final=0.05))  # no motion flips in 0.05 s: every chunk is NaN (zarr skips them)


def _no_damage(damaged: Any) -> None:
    assert damaged == {}, damaged


@case("sweeps/intact-store-verifies", 18, Accepted(_no_damage))
def _intact(tmp: Path):  # noqa: ANN202
    from twolink_pin.sweep import SweepStore

    path = _store(tmp)
    return lambda: SweepStore.open(path).damaged()


@case("sweeps/cli-show-swapped", 18)
def _cli_show(tmp: Path):  # noqa: ANN202
    path = _store(tmp)
    _swap(_chunk(path, "flip_time", (0, 0, 0)), _chunk(path, "flip_time", (1, 0, 0)))
    return CliCall(("sweep", "show", "s.zarr"), ("s.zarr", "chunk (0, 0)", "damaged"))


@case("sweeps/cli-plot-flipped", 18)
def _cli_plot(tmp: Path):  # noqa: ANN202
    path = _store(tmp)
    _flip(_chunk(path, "flip_time", (1, 0, 0)), -3, 0x40)
    return CliCall(("sweep", "plot", "s.zarr", "--out", "map.png"), ("s.zarr", "chunk (1, 0)"))


@case("sweeps/cli-plot-axis-copy-damaged", 18, produces=("map.png",))
def _cli_plot_axis(tmp: Path):  # noqa: ANN202 -- the axes come from the study description, not this copy
    path = _store(tmp)
    _chunk(path, "q1", (0,)).write_bytes(os.urandom(64))
    return CliCall(("sweep", "plot", "s.zarr", "--out", "map.png"), ok=True)


@case("sweeps/cli-plot-corrupt-metadata", 18)
def _cli_plot_meta(tmp: Path):  # noqa: ANN202
    path = _store(tmp)
    (path / "flip_time" / "zarr.json").write_text("{")
    return CliCall(("sweep", "plot", "s.zarr", "--out", "map.png"), ("s.zarr", "flip_time"))


@case("sweeps/cli-resume-recomputes-a-deleted-chunk", 18, produces=("s.zarr/final_q/c/1/0/0",), time_ceiling=120.0)
def _resume(tmp: Path):  # noqa: ANN202
    path = _store(tmp)
    _chunk(path, "final_q", (1, 0, 0)).unlink()
    # the study _store made, as the command line gives it (a cluster cannot start inside the corpus's
    # daemonic child, so the resume runs as a process); tests/test_sweep_checksums.py checks the values
    return CliCall(("sweep", "paper:slender-rod", "--grid", _AXES[0], "--grid", _AXES[1], "--t-final", "2",
                    "--dt", "0.01", "--keep", "flip_time,final_state", "--chunk", "10", "--backend", "closed-form",
                    "--store", "s.zarr", "--workers", "1", "--no-progress"), ok=True)


# ---------------------------------------------------------------------- item 19: sweep command line
_RUN = ("sweep", "paper:slender-rod", "--t-final", "0.1", "--dt", "0.01", "--store", "new.zarr", "--no-progress")

#: Options refused before the store is made: (case, options after SOURCE, names the line must hold).
_REFUSED_OPTIONS: tuple[tuple[str, tuple[str, ...], tuple[str, ...]], ...] = (
    ("sweeps/cli-method-nope", ("--grid", "q1=0:1:4", "--method", "nope"), ("method", "nope")),
    ("sweeps/cli-backend-nope", ("--grid", "q1=0:1:4", "--backend", "nope"), ("backend", "nope")),
    ("sweeps/cli-method-dop853", ("--grid", "q1=0:1:4", "--method", "dop853"), ("dop853", "rk4")),  # not fixed-step
    ("sweeps/cli-grid-1e8", ("--grid", "q1=0:1:100000000"), ("q1", "100000000", "--max-points")),
    ("sweeps/cli-grid-product-9e6", ("--grid", "q1=0:1:3000", "--grid", "q2=0:1:3000"), ("9000000", "--max-points")),
    ("sweeps/cli-grid-max-points-lowered", ("--grid", "q1=0:1:40", "--max-points", "20"), ("40", "20")),
    ("sweeps/cli-random-1e9-samples", ("--random", "q1=0:1", "--samples-count", "1000000000"),
     ("--samples-count", "1000000000")),
    ("sweeps/cli-retries-negative", ("--grid", "q1=0:1:4", "--retries", "-1"), ("--retries", "-1")),
    ("sweeps/cli-workers-zero", ("--grid", "q1=0:1:4", "--workers", "0"), ("--workers",)),
)


def _refused_options(argv: tuple[str, ...], names: tuple[str, ...]):  # noqa: ANN202
    return lambda tmp: CliCall((*_RUN, *argv), names)


for _name, _argv, _names in _REFUSED_OPTIONS:
    case(_name, 19)(_refused_options(_argv, _names))


@case("sweeps/cli-points-npz", 19)
def _points_npz(tmp: Path):  # noqa: ANN202
    np.savez(tmp / "run.npz", q1=np.zeros(3))
    return CliCall((*_RUN, "--points", "run.npz"), ("run.npz", "binary"))


@case("sweeps/cli-points-latin1", 19)
def _points_latin(tmp: Path):  # noqa: ANN202
    (tmp / "p.csv").write_bytes(b"q1,q2\n0.1,0.2\n0.3,\xe90.4\n")
    return CliCall((*_RUN, "--points", "p.csv"), ("p.csv", "UTF-8"))


@case("sweeps/cli-points-fifo", 19)
def _points_fifo(tmp: Path):  # noqa: ANN202
    os.mkfifo(tmp / "p.csv")
    return CliCall((*_RUN, "--points", "p.csv"), ("p.csv", "regular file"))


@case("sweeps/cli-points-folder", 19)
def _points_folder(tmp: Path):  # noqa: ANN202
    (tmp / "p.csv").mkdir()
    return CliCall((*_RUN, "--points", "p.csv"), ("p.csv",))


@case("sweeps/api-retries-negative", 19, Refused(ParameterError, ("retries", "-1")))
def _api_retries(tmp: Path):  # noqa: ANN202
    from twolink_pin.sweep import run_study

    study = _study()
    return lambda: run_study(study, tmp / "new.zarr", retries=-1)


def _five_thousand(axis: Any) -> None:
    assert len(axis) == 5000, len(axis)


@case("sweeps/api-max-points-keyword-raises-the-limit", 19, Accepted(_five_thousand))
def _api_max_points(tmp: Path):  # noqa: ANN202
    from twolink_pin.sweep import parse_axis

    return lambda: parse_axis("q1=0:1:5000", max_points=10_000)


@case("sweeps/cli-plot-out-missing-folder", 19)
def _plot_missing(tmp: Path):  # noqa: ANN202
    _store(tmp)
    return CliCall(("sweep", "plot", "s.zarr", "--out", "/nonexistent/p.png"), ("/nonexistent",))


@case("sweeps/api-plot-out-not-png", 19, Refused(OutputPathError, ("map.svg", ".png")))
def _plot_svg(tmp: Path):  # noqa: ANN202
    from twolink_pin.sweep import plot_map

    path = _store(tmp)
    return lambda: plot_map(path, tmp / "map.svg")


_AXES3 = ("q1=-2:2:6", "q2=-1:1:5", "v1=0:1:3")


@case("sweeps/cli-at-outside-the-grid", 19)
def _at_outside(tmp: Path):  # noqa: ANN202
    _store(tmp, _AXES3)
    return CliCall(("sweep", "plot", "s.zarr", "--out", "p.png", "--at", "v1=5"), ("v1=5", "not on the grid"))


@case("sweeps/cli-at-beyond-half-a-step", 19)
def _at_beyond(tmp: Path):  # noqa: ANN202
    _store(tmp, _AXES3)
    return CliCall(("sweep", "plot", "s.zarr", "--out", "p.png", "--at", "v1=1.26"), ("v1=1.26",))


@case("sweeps/cli-at-on-the-maps-own-axis", 19)
def _at_own_axis(tmp: Path):  # noqa: ANN202 -- the issue's '--at q1=5': q1 is the map's x axis
    _store(tmp)
    return CliCall(("sweep", "plot", "s.zarr", "--out", "p.png", "--at", "q1=5"), ("q1", "x axis"))


@case("sweeps/cli-at-not-an-axis", 19)
def _at_unknown(tmp: Path):  # noqa: ANN202
    _store(tmp, _AXES3)
    return CliCall(("sweep", "plot", "s.zarr", "--out", "p.png", "--at", "q3=0"), ("q3", "not a grid axis"))


@case("sweeps/cli-at-within-half-a-step-is-drawn", 19, produces=("p.png",))
def _at_near(tmp: Path):  # noqa: ANN202
    _store(tmp, _AXES3)
    return CliCall(("sweep", "plot", "s.zarr", "--out", "p.png", "--at", "v1=0.74"), ok=True)
