"""A non-editable install carries the shipped URDFs, the viewer and the benchmarks."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> zipfile.ZipFile:
    out = tmp_path_factory.mktemp("wheel")
    result = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)],
        capture_output=True, text=True, timeout=300,
    )
    assert result.returncode == 0, result.stderr
    (path,) = out.glob("twolink_pin-*.whl")
    return zipfile.ZipFile(path)


def test_wheel_ships_the_urdfs_as_package_data(wheel) -> None:
    names = set(wheel.namelist())
    assert "twolink_pin/resources/twolink.urdf" in names
    assert "twolink_pin/resources/twolink_springs.urdf" in names
    shipped = wheel.read("twolink_pin/resources/twolink.urdf").decode()
    assert shipped == (ROOT / "urdf" / "twolink.urdf").read_text()


def test_wheel_maps_viz_and_benchmarks_under_the_package(wheel) -> None:
    names = set(wheel.namelist())
    assert "twolink_pin/viz/__init__.py" in names
    assert "twolink_pin/benchmarks/__init__.py" in names
    assert not any(n.startswith(("viz/", "benchmarks/", "urdf/", "tests/")) for n in names)


def test_wheel_declares_the_console_script(wheel) -> None:
    (entry,) = [n for n in wheel.namelist() if n.endswith("entry_points.txt")]
    assert "twolink = twolink_pin.cli:main" in wheel.read(entry).decode()


def test_wheel_holds_every_subpackage_of_the_source_tree(wheel) -> None:
    names = set(wheel.namelist())
    source_packages = [p.parent for p in (ROOT / "twolink_pin").rglob("__init__.py") if "__pycache__" not in p.parts]
    for package in source_packages:
        relative = package.relative_to(ROOT).as_posix()
        assert f"{relative}/__init__.py" in names, f"{relative} is missing from pyproject's package list"
    for mapped, folder in (("twolink_pin/viz", "viz"), ("twolink_pin/benchmarks", "benchmarks")):
        for module in (ROOT / folder).glob("*.py"):
            assert f"{mapped}/{module.name}" in names, f"{folder}/{module.name} is missing from the wheel"


def test_a_source_checkout_imports_the_mapped_subpackages() -> None:
    # Python started in the repository root imports twolink_pin from the checkout, where
    # viz/ and benchmarks/ are top-level folders; they must still be twolink_pin.viz etc.
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]); import twolink_pin, twolink_pin.viz, twolink_pin.benchmarks; "
        "from twolink_pin.shipped import shipped_urdf_path; "
        "print(twolink_pin.__file__); print(twolink_pin.viz.__file__); print(shipped_urdf_path('twolink.urdf'))"
    )
    result = subprocess.run([sys.executable, "-c", code, str(ROOT)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    package, viz, urdf = result.stdout.split()
    assert Path(package) == ROOT / "twolink_pin" / "__init__.py"
    assert Path(viz) == ROOT / "viz" / "__init__.py"
    assert Path(urdf).read_text() == (ROOT / "urdf" / "twolink.urdf").read_text()
