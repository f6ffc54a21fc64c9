"""The analysis subcommands: their JSON equals the API's results (which the other analysis
tests check against independent truths), files are written, bad input gets one line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from twolink_pin import TwoLinkParameters, load_arm
from twolink_pin.analysis import (
    compare_torques,
    design_springs,
    find_equilibria,
    modal_analysis,
    pose_grid,
    quintic,
)
from twolink_pin.analysis.mode_animation import mode_trajectory
from twolink_pin.cli import main
from twolink_pin.reproduce.shipped import PAPER_SPRINGS
from twolink_pin.reproduce.spring_analysis import spring_arm_section

SPRINGS = ["--spring", "joint1=40:1.5707963267948966", "--spring", "joint2=15:0"]
PAPER = TwoLinkParameters.paper()


def test_equilibria_command(tmp_path, capsys):
    out = tmp_path / "eq.json"
    assert main(["equilibria", "paper", "--range=-4:4", "--hold", "0,pi/2", "--json", str(out),
                 "--plot", str(tmp_path / "eq.png")]) == 0
    text = capsys.readouterr().out
    assert "found    6 equilibria (1 stable)" in text
    data = json.loads(out.read_text())
    api = find_equilibria(load_arm(PAPER), [(-4, 4), (-4, 4)])
    np.testing.assert_allclose([e["q"] for e in data["equilibria"]], [e.q for e in api])
    hold = data["holding_torques"][0]
    np.testing.assert_allclose(hold["without_springs"], [1.5 * 9.8 * math.cos(0) + 0.5 * 9.8 * math.cos(math.pi / 2),
                                                         0.5 * 9.8 * math.cos(math.pi / 2)], atol=1e-12)
    assert (tmp_path / "eq.png").stat().st_size > 10_000


def test_modes_command_and_html_animation(tmp_path, capsys):
    out = tmp_path / "modes.json"
    html = tmp_path / "modes.html"
    assert main(["modes", "paper", *SPRINGS, "--json", str(out), "--plot", str(tmp_path / "m.png"),
                 "--html", str(html)]) == 0
    text = capsys.readouterr().out
    assert "RK4 fixed step: stable up to" in text
    data = json.loads(out.read_text())
    api = modal_analysis(load_arm(PAPER, springs=PAPER_SPRINGS), [math.pi / 2, 0.0])
    (pose,) = data["poses"]
    np.testing.assert_allclose([m["frequency_hz"] for m in pose["modes"]], api.frequencies_hz, rtol=1e-9)
    assert html.stat().st_size > 100_000 and (tmp_path / "m.png").exists()


def test_mode_animation_moves_along_each_mode_shape():
    arm = load_arm(PAPER, springs=PAPER_SPRINGS)
    ma = modal_analysis(arm, [math.pi / 2, 0.0])
    traj = mode_trajectory(arm, ma, amplitude=0.2, fps=30)
    assert np.all(np.diff(traj.t) > 0)
    for seg, mode in zip(traj.metadata.extra["segments"], ma.modes):
        inside = (traj.t >= seg["t_start"]) & (traj.t <= seg["t_end"])
        dq = traj.q[inside] - ma.q
        assert np.max(np.abs(dq)) == pytest.approx(0.2, rel=1e-3)
        # every frame is a multiple of the shape
        cross = dq[:, 0] * mode.shape[1] - dq[:, 1] * mode.shape[0]
        assert np.max(np.abs(cross)) < 1e-12


def test_torques_command(tmp_path, capsys):
    out = tmp_path / "tq.json"
    assert main(["torques", "paper", *SPRINGS, "--motion", "quintic:pi/3,pi/4:pi/2,0:2", "--json", str(out),
                 "--plot", str(tmp_path / "tq.png")]) == 0
    data = json.loads(out.read_text())
    api = compare_torques(load_arm(PAPER, springs=PAPER_SPRINGS),
                          quintic([math.pi / 3, math.pi / 4], [math.pi / 2, 0.0], 2.0, samples=401))
    np.testing.assert_allclose(data["with_springs"]["rms"], api.with_springs.rms, rtol=1e-12)
    np.testing.assert_allclose(data["without_springs"]["positive_work"], api.without_springs.positive_work, rtol=1e-12)


def test_design_springs_command(tmp_path, capsys):
    out = tmp_path / "ds.json"
    assert main(["design-springs", "paper", "--motion", "poses:0:pi:7,-pi/2:pi/2:5", "--k-bounds", "0:30",
                 "--json", str(out), "--plot", str(tmp_path / "ds.png")]) == 0
    assert "RMS torque saved vs paper springs" in capsys.readouterr().out
    data = json.loads(out.read_text())
    api = design_springs(load_arm(PAPER), pose_grid([(0, math.pi), (-math.pi / 2, math.pi / 2)], [7, 5]),
                         stiffness_bounds=(0, 30))
    np.testing.assert_allclose([s["stiffness"] for s in data["springs"]], api.stiffness, rtol=1e-12)
    assert data["saving"]["no springs"] == pytest.approx(api.saving("no springs"))


@pytest.mark.parametrize(("argv", "pattern"), [
    (["equilibria", "paper", "--range", "1:1"], r"--range for joint 'joint1' is empty"),
    (["equilibria", "paper", "--range", "0:1,0:1,0:1"], r"expected one LO:HI per joint \(2\)"),
    (["torques", "paper", "--motion", "quintic:0,0,0:1,1,1:1"], r"expected 2 values \(one per joint\)"),
    (["torques", "paper", "--motion", "poses:0:1:3,0:1:3,0:1:3"], r"the motion has 3 joint\(s\) but the arm"),
    (["torques", "paper", "--motion", "walk:1"], r"unknown kind 'walk'"),
    (["torques", "paper", "--motion", "quintic:0,0:1,x:1"], r"'x' is not a number"),
    (["design-springs", "paper", "--motion", "quintic:0,0:1,1:1", "--k-bounds", "5:1"],
     r"lower bound 5 N m/rad > upper bound 1"),
    (["modes", "paper", "--at", "1,2,3"], r"--at: expected 2 values"),
])
def test_bad_arguments_get_one_line(argv, pattern, capsys):
    assert main(argv) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    import re

    assert re.search(pattern, err[0]), err[0]


def test_reproduce_section_reports_what_the_api_computes(tmp_path):
    md, data, files = spring_arm_section(tmp_path)
    json.dumps(data)
    assert all(p.exists() and p.stat().st_size > 10_000 for p in files) and len(files) == 4
    arm = load_arm(PAPER, springs=PAPER_SPRINGS)
    eq = find_equilibria(arm, [(-2 * math.pi, 2 * math.pi)] * 2)
    assert len(data["equilibria"]["found"]) == len(eq) == 1
    api = modal_analysis(arm, eq[0].q)
    np.testing.assert_allclose([m["frequency_hz"] for m in data["modes"]["modes"]], api.frequencies_hz)
    for m in api.modes:
        assert f"{m.frequency_hz:.5g}" in md
    assert "twolink design-springs paper" in md and "twolink modes paper" in md


def test_modes_view_hands_the_mode_animation_to_the_viewer(monkeypatch, capsys):
    import twolink_pin.viz as viz

    calls = []

    class FakeViewer:
        embedded = False

        def close(self):
            calls.append("closed")

    def fake_play(arm, trajectory, **kwargs):
        calls.append((arm.joint_names, trajectory.joint_names, len(trajectory), kwargs))
        return FakeViewer()

    monkeypatch.setattr(viz, "play", fake_play)
    assert main(["modes", "paper", *SPRINGS, "--view", "--no-wait"]) == 0
    (arm_joints, traj_joints, n, kwargs), closed = calls
    assert arm_joints == traj_joints == ("joint1", "joint2") and n > 100
    assert kwargs["wait"] is False and closed == "closed"
