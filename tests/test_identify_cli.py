"""``twolink identify`` on a log written by ``twolink simulate``: the table, the
validation and a URDF with the project's spring tags that loads with those values."""

from __future__ import annotations

import re

import pytest

from twolink_pin import load_arm
from twolink_pin.cli import main


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    path = tmp_path_factory.mktemp("identify") / "run.npz"
    assert main(["simulate", "paper", "--spring", "joint1=40:0.3", "--spring", "joint2=15:-0.2", "--damping",
                 "joint1=0.2", "--damping", "joint2=0.1", "--samples", "1001", "--out", str(path)]) == 0
    return path


def test_identify_prints_the_table_and_writes_the_urdf(log, tmp_path, capsys):
    out = tmp_path / "identified.urdf"
    assert main(["identify", "paper", str(log), "--known", "mx2=0.5", "--derivatives", "recorded", "--no-lyapunov",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert re.search(r"^k\[joint1\]\s+N m/rad\s+40 ", text, re.MULTILINE)
    assert "stays within 0.1 rad for the whole" in text
    urdf = out.read_text()
    assert "<springStiffness>" in urdf and "<springReference>" in urdf
    arm = load_arm(out)
    assert arm.stiffness.tolist() == pytest.approx([40.0, 15.0], rel=1e-8)
    assert arm.rest_angles.tolist() == pytest.approx([0.3, -0.2], abs=1e-8)
    assert arm.damping.tolist() == pytest.approx([0.2, 0.1], rel=1e-8)


def test_a_free_log_without_a_known_quantity_is_one_error_line(log, tmp_path, capsys):
    assert main(["identify", "paper", str(log), "--out", str(tmp_path / "x.urdf")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("twolink identify: error: a free motion") and err.count("\n") == 1


def test_known_needs_name_and_value(log, tmp_path, capsys):
    assert main(["identify", "paper", str(log), "--known", "k1", "--out", str(tmp_path / "x.urdf")]) == 1
    assert "--known 'k1': expected NAME=VALUE" in capsys.readouterr().err
