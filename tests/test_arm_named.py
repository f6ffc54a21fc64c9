"""The arm a result came from is named everywhere it is shown: its reading (or URDF) and
its inertial values, in Arm and Trajectory reprs, summary() and every CLI header."""

from __future__ import annotations

import re

import numpy as np
import pytest

from tests.conftest import random_parameters
from twolink_pin import TwoLinkParameters, load_arm, simulate
from twolink_pin.cli import main

ROD = "m = (1, 1) kg; l = (1, 1) m; lc = (0.5, 0.5) m; I = (0.08333, 0.08333) kg m^2"
PRINTED = "m = (1, 1) kg; l = (1, 1) m; lc = (0.5, 0.5) m; I = (1, 1) kg m^2"


def _numbers(text: str, name: str) -> list[float]:
    return [float(x) for x in re.search(rf"\b{name} = \(([^)]*)\)", text).group(1).split(",")]


def test_the_inertial_values_are_the_parameters_the_urdf_was_written_from(rng: np.random.Generator) -> None:
    for _ in range(5):
        p = random_parameters(rng)
        text = load_arm(p).inertials()
        for name, expected in (("m", (p.m1, p.m2)), ("l", (p.l1, p.l2)), ("lc", (p.lc1, p.lc2)),
                               ("I", (p.I1, p.I2))):
            assert _numbers(text, name) == pytest.approx(expected, rel=5e-4, abs=1e-12), name


def test_an_arm_names_its_reading_and_inertia() -> None:
    arm = load_arm(TwoLinkParameters.paper())
    assert arm.source == "paper:slender-rod" and arm.inertials() == ROD
    assert repr(arm).startswith(f"Arm(source='paper:slender-rod', {ROD}, joints=")
    assert load_arm(TwoLinkParameters.paper("printed")).source == "paper:printed"
    moved = arm.replace(gravity=3.0)  # no longer the paper's arm: named by its values
    assert moved.source.startswith("parameters (l1=1, ") and moved.source.endswith("g=3)")
    assert arm.replace(damping=[0.1, 0.1]).source == "paper:slender-rod"


def test_a_urdf_arm_is_named_by_its_path(tmp_path) -> None:
    from twolink_pin.urdf_io.writer import twolink_urdf

    path = tmp_path / "arm.urdf"
    path.write_text(twolink_urdf(TwoLinkParameters.paper("printed")))
    arm = load_arm(path)
    assert arm.source == str(path) and arm.inertials() == PRINTED


def test_a_trajectory_names_its_arm_in_repr_and_summary(tmp_path) -> None:
    run = simulate(load_arm(TwoLinkParameters.paper()), [0.5, 0.1], [0.0, 0.0], 0.2, samples=5)
    assert repr(run).startswith(f"Trajectory(5 samples over [0, 0.2] s, arm='paper:slender-rod', {ROD}, ")
    assert "TwoLinkParameters" not in repr(run) and "array(" not in repr(run)
    first, second = run.summary().splitlines()[:2]
    assert first.startswith("arm paper:slender-rod; joints joint1, joint2") and second == f"inertia {ROD}"
    run.save(tmp_path / "run.npz")
    from twolink_pin import Trajectory

    assert repr(Trajectory.load(tmp_path / "run.npz")) == repr(run)


@pytest.mark.parametrize(("argv", "header"), [
    (["info", "paper"], "arm         paper:slender-rod"),
    (["info", "paper:printed"], "arm         paper:printed"),
    (["modes", "paper"], "arm      paper:slender-rod  (2 joints: joint1, joint2)"),
    (["equilibria", "paper:printed", "--range=-2:2"], "arm      paper:printed  (2 joints: joint1, joint2)"),
])
def test_every_cli_header_names_the_reading_and_inertia(argv, header, capsys) -> None:
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert header in out
    assert (PRINTED if "printed" in argv[1] else ROD) in out


def test_simulate_prints_the_arm_it_ran(tmp_path, capsys) -> None:
    assert main(["simulate", "paper", "--t-final", "0.1", "--samples", "3", "--out", str(tmp_path / "r.npz")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("arm paper:slender-rod;") and out[1] == f"inertia {ROD}"


def test_the_source_help_says_what_paper_means(capsys) -> None:
    assert main(["simulate", "--help"]) == 0  # main returns argparse's exit status
    text = " ".join(capsys.readouterr().out.split())
    assert "'paper' (the paper's Section 5 arm as its results were computed: the slender-rod reading" in text
    assert "'paper:printed' is the text's I = 1 kg m^2" in text


def test_a_mistyped_option_points_to_the_subcommand_help(capsys) -> None:
    assert main(["simulate", "paper", "--t-finl", "1", "--out", "x.npz"]) == 2
    err = capsys.readouterr().err
    assert "unrecognized arguments: --t-finl" in err and "(see 'twolink simulate --help')" in err
    assert main(["sweep", "show", "s.zarr", "--bogus"]) == 2
    assert "(see 'twolink sweep show --help')" in capsys.readouterr().err
