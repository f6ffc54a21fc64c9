"""Reading untrusted trajectory files: sizes and ratios checked before decompressing, the
.npy header before allocating, the JSON header's depth before parsing, its schema after;
the limits' keywords raise them."""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest

from twolink_pin import Trajectory, TrajectoryFileError, TwoLinkParameters, load_arm, simulate
from twolink_pin.simulation import trajectory_io
from twolink_pin.simulation.trajectory_io import json_depth


@pytest.fixture(scope="module")
def run() -> Trajectory:
    return simulate(load_arm(TwoLinkParameters.paper("slender-rod")), [0.3, 0.2], [0.0, 0.0], 0.2, samples=11)


def _arrays(run: Trajectory, tmp_path) -> dict[str, np.ndarray]:
    path = tmp_path / "src.npz"
    run.save(path)
    with np.load(path, allow_pickle=False) as data:
        out = {k: np.array(data[k]) for k in data.files}
    path.unlink()
    return out


@pytest.mark.parametrize(("text", "depth"), [
    ("1", 0), ("[]", 1), ('{"a": [1, {"b": []}]}', 4), ('["[[[[", "]]"]', 1), (r'["\"[[[", {}]', 2),
    ("[" * 500 + "]" * 500, 500),
])
def test_json_depth_counts_brackets_outside_strings(text, depth):
    assert json_depth(text) == depth


def test_a_header_declaring_more_than_its_bytes_is_refused_by_its_declaration(run, tmp_path):
    arrays = _arrays(run, tmp_path)
    path = tmp_path / "liar.npz"
    with zipfile.ZipFile(path, "w") as zf:
        for name, value in arrays.items():
            buffer = io.BytesIO()
            np.save(buffer, np.zeros(10**6) if name == "t" else value)  # 8 MB declared as ...
            data = buffer.getvalue()
            if name == "t":
                data = data.replace(b"(1000000,)", b"(10000000000,)", 1)[:4096]  # ... 80 GB, 4 kB given
            zf.writestr(f"{name}.npy", data)
    with pytest.raises(TrajectoryFileError, match=r"'t' declares shape \(10000000000,\)"):
        Trajectory.load(path)


def _bomb(arrays: dict[str, np.ndarray], path, zeros: int) -> None:
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, value in arrays.items():
            buffer = io.BytesIO()
            np.save(buffer, np.zeros(zeros) if name == "tau" else value)
            zf.writestr(f"{name}.npy", buffer.getvalue())


def test_a_member_over_the_ratio_is_refused_and_max_ratio_raises_the_limit(run, tmp_path):
    arrays = _arrays(run, tmp_path)
    _bomb(arrays, tmp_path / "bomb.npz", 1 << 19)  # 4 MB of zeros, deflated ~1000:1
    with pytest.raises(TrajectoryFileError, match=r"tau\.npy would decompress .* zip bomb"):
        Trajectory.load(tmp_path / "bomb.npz")
    with pytest.raises(TrajectoryFileError, match=r"'tau' has shape \(524288,\), expected \(11, 2\)"):
        trajectory_io.read(tmp_path / "bomb.npz", max_ratio=10_000)  # read, then refused by the format


def test_max_bytes_bounds_the_file_and_the_decompressed_members(run, tmp_path):
    path = tmp_path / "run.npz"
    run.save(path)
    with pytest.raises(TrajectoryFileError, match="over the limit of 1000 bytes"):
        Trajectory.load(path, max_bytes=1000)
    arrays = _arrays(run, tmp_path)
    _bomb(arrays, tmp_path / "packed.npz", 1 << 16)  # small on disk, 512 kB decompressed
    size = (tmp_path / "packed.npz").stat().st_size
    with pytest.raises(TrajectoryFileError, match=r"tau\.npy declares \d+ bytes decompressed"):
        trajectory_io.read(tmp_path / "packed.npz", max_bytes=size + 100_000, max_ratio=10_000)
    assert len(Trajectory.load(path)) == 11  # the default reads it


def test_csv_lines_are_bounded_and_named(run, tmp_path):
    path = tmp_path / "run.csv"
    run.save(path)
    lines = path.read_text().splitlines()
    lines[7] = lines[7] + "0" * 5000
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(TrajectoryFileError, match="line 8: a data row longer than"):
        Trajectory.load(path)


def test_csv_size_limit_and_its_keyword(run, tmp_path):
    path = tmp_path / "run.csv"
    run.save(path)
    with pytest.raises(TrajectoryFileError, match="max_bytes"):
        Trajectory.load(path, max_bytes=100)
    assert len(Trajectory.load(path, max_bytes=10**6)) == 11


def _with_metadata(run, tmp_path, change) -> object:
    arrays = _arrays(run, tmp_path)
    header = json.loads(str(arrays["metadata"][0]))
    change(header["metadata"])
    arrays["metadata"] = np.array([json.dumps(header)])
    path = tmp_path / "meta.npz"
    np.savez(path, **arrays)
    return path


@pytest.mark.parametrize(("change", "named"), [
    (lambda m: m["parameters"].update(bogus=1.0), "'bogus'"),
    (lambda m: m["parameters"].pop("I1"), "'I1'"),
    (lambda m: m.update(rtol="1e-9"), "'rtol'"),
    (lambda m: m.update(damping=[0.0]), "damping has 1 entries for 2 joints"),
    (lambda m: m.update(extra=[1]), "'extra'"),
    (lambda m: m.update(unknown=1), "'unknown'"),
    (lambda m: m.update(source="x" * 5000, parameters=None), "'source'"),
])
def test_metadata_of_the_wrong_schema_is_refused_naming_the_key(run, tmp_path, change, named):
    path = _with_metadata(run, tmp_path, change)
    with pytest.raises(TrajectoryFileError, match=named.replace("(", r"\(").replace("[", r"\[")):
        Trajectory.load(path).arm()


def test_metadata_deeper_than_the_limit_is_refused_before_parsing(run, tmp_path):
    path = _with_metadata(run, tmp_path, lambda m: m.update(extra={"x": json.loads("[" * 40 + "]" * 40)}))
    with pytest.raises(TrajectoryFileError, match="nested 43 levels deep; at most 32"):
        Trajectory.load(path)
    path = _with_metadata(run, tmp_path, lambda m: m.update(extra={"x": json.loads("[" * 20 + "]" * 20)}))
    assert Trajectory.load(path).metadata.extra["x"] == json.loads("[" * 20 + "]" * 20)
