"""``twolink simulate``: the saved run equals the API's, overrides reach the arm, bad
arguments give one line on stderr and a non-zero exit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twolink_pin import Spring, Trajectory, TwoLinkParameters, load_arm, simulate
from twolink_pin.cli import main


def test_saved_run_equals_the_api_run(tmp_path, capsys):
    out = tmp_path / "run.npz"
    assert main(["simulate", "paper:slender-rod", "--t-final", "1", "--samples", "11", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "q[joint1] [rad]" in printed and f"saved {out}" in printed
    api = simulate(load_arm(TwoLinkParameters.paper("slender-rod")), (math.pi / 3, math.pi / 4), (0, 0), 1.0,
                   samples=11)
    saved = Trajectory.load(out)
    assert np.array_equal(saved.q, api.q) and np.array_equal(saved.v, api.v)
    assert saved.metadata.parameters["I1"] == pytest.approx(1 / 12)


def test_springs_damping_gravity_and_solver_reach_the_run(tmp_path, capsys):
    out = tmp_path / "run.csv"
    argv = ["simulate", "paper", "--q0", "0.5,0.1", "--v0", "0,1", "--t-final", "0.5", "--samples", "6",
            "--spring", "joint1=10:0.2", "--damping", "joint2=0.3", "--gravity", "3.7",
            "--method", "RK45", "--rtol", "1e-8", "--atol", "1e-10", "--out", str(out)]
    assert main(argv) == 0
    saved = Trajectory.load(out)
    m = saved.metadata
    assert (m.stiffness, m.rest_angles, m.damping, m.gravity) == ((10.0, 0.0), (0.2, 0.0), (0.0, 0.3), 3.7)
    assert (m.method, m.rtol, m.atol) == ("RK45", 1e-8, 1e-10)
    arm = load_arm(TwoLinkParameters.paper(), springs={"joint1": Spring(10.0, 0.2)}, damping={"joint2": 0.3},
                   gravity=3.7)
    api = simulate(arm, (0.5, 0.1), (0, 1), 0.5, samples=6, method="RK45", rtol=1e-8, atol=1e-10)
    assert np.array_equal(saved.q, api.q)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["paper", "--out", "{tmp}/run.txt"], "expected a .npz, .csv or .mcap file name"),
        (["paper", "--q0", "1", "--out", "{tmp}/r.npz"], "--q0 needs 2 comma-separated values"),
        (["paper", "--v0", "1,x", "--out", "{tmp}/r.npz"], "--v0: 'x' is not a number"),
        (["paper", "--method", "Euler", "--out", "{tmp}/r.npz"], "unknown method 'Euler'"),
        (["paper", "--rtol", "abc", "--out", "{tmp}/r.npz"], "--rtol: 'abc' is not a number"),
        (["paper", "--samples", "1.5", "--out", "{tmp}/r.npz"], "--samples: '1.5' is not an integer"),
        (["paper", "--t-final", "-1", "--out", "{tmp}/r.npz"], "t_final must be finite and > 0"),
        (["paper", "--spring", "elbow=3", "--out", "{tmp}/r.npz"], "unknown joint 'elbow'"),
        (["paper", "--spring", "joint1=-3", "--out", "{tmp}/r.npz"], "stiffness must be finite and >= 0"),
        (["paper:heavy", "--out", "{tmp}/r.npz"], "inertia reading must be one of"),
        (["{tmp}/missing.urdf", "--out", "{tmp}/r.npz"], "missing.urdf: no such file"),
        (["paper", "--out", "{tmp}/nodir/r.npz"], "does not exist"),
        (["paper"], "the following arguments are required: --out"),
    ],
)
def test_bad_arguments_give_one_line_and_a_non_zero_exit(tmp_path, capsys, args, message):
    argv = ["simulate"] + [a.replace("{tmp}", str(tmp_path)) for a in args]
    try:
        status = main(argv)
    except SystemExit as exit_:  # argparse usage errors
        status = exit_.code
    err = capsys.readouterr().err
    assert status != 0
    assert message in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "r.npz").exists()
