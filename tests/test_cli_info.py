"""``twolink info``: what it prints, and one clear line for bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from twolink_pin.cli import main
from twolink_pin.reproduce.shipped import shipped_urdf_path


def test_info_prints_joints_springs_and_static_torque(capsys) -> None:
    assert main(["info", str(shipped_urdf_path("twolink_springs.urdf")), "--gravity", "9.8"]) == 0
    out = capsys.readouterr().out
    assert "joint1" in out and "joint2" in out and "continuous" in out
    assert "gravity     9.8 m/s^2" in out and "total mass  2 kg" in out
    assert "fast path   compiled: planar two-link chain" in out
    # Static torque at q = 0: G1 + K1 (0 - pi/2) = 1.5*9.8 + 0.5*9.8 - 40*pi/2.
    assert f"{(1.5 + 0.5) * 9.8 - 40 * 3.141592653589793 / 2:.6g}" in out


def test_info_json_matches_the_closed_form(capsys) -> None:
    assert main(["info", "paper:slender-rod", "--json", "--spring", "joint2=3:0.5"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["gravity"] == 9.8 and data["total_mass"] == 2.0
    assert data["fast_path"] == "compiled: planar two-link chain"
    j1, j2 = data["joints"]
    assert j2["stiffness"] == 3.0 and j2["rest_angle"] == 0.5
    assert j1["inertia"][2][2] == pytest.approx(1 / 12, rel=1e-15)
    # tau(q=0) = G(0) + K (0 - q0): (m1 lc1 + m2 l1) g + m2 lc2 g, m2 lc2 g - 3 * 0.5
    assert j1["static_torque_at_zero"] == pytest.approx(2.0 * 9.8, rel=1e-14)
    assert j2["static_torque_at_zero"] == pytest.approx(0.5 * 9.8 - 1.5, rel=1e-14)


def test_info_says_why_an_arm_takes_pinocchio(capsys) -> None:
    pytest.importorskip("example_robot_data")
    assert main(["info", "erd:ur5"]) == 0
    assert "fast path   pinocchio: 6 moving joints, not two" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "pattern"),
    [
        (["info", "missing.urdf"], "missing.urdf: no such file"),
        (["info", "erd:nope"], "erd:nope: no such robot"),
        (["info", "paper", "--spring", "joint1"], "expected JOINT=K"),
        (["info", "paper", "--spring", "joint1=-4"], "stiffness must be finite and >= 0"),
        (["info", "paper", "--damping", "joint3=1"], "damping names unknown joint 'joint3'"),
        (["info", "paper", "--gravity", "down"], "--gravity: 'down' is not a number"),
        (["info", "paper:hollow"], "inertia reading must be one of"),
        (["info"], "the following arguments are required: SOURCE"),
    ],
)
def test_bad_input_exits_non_zero_with_one_line(argv, pattern) -> None:
    result = subprocess.run([sys.executable, "-m", "twolink_pin.cli", *argv], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode != 0
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert pattern in lines[0]
    assert "Traceback" not in result.stderr
