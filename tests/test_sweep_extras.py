"""Without the sweep extra, the sweep commands say what to install instead of failing."""

from __future__ import annotations

import sys

import pytest

from twolink_pin.cli import main


@pytest.mark.parametrize("module", ["distributed", "zarr"])
def test_a_missing_sweep_package_names_the_extra(module, monkeypatch, tmp_path, capsys) -> None:
    monkeypatch.setitem(sys.modules, module, None)  # import now raises ImportError
    status = main(["sweep", "paper", "--grid", "q1=-1:1:4", "--grid", "q2=-1:1:4", "--t-final", "0.1",
                   "--dt", "0.01", "--store", str(tmp_path / "s.zarr")])
    assert status == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'twolink-pin[sweep]'" in err[0]
    assert not (tmp_path / "s.zarr").exists()
