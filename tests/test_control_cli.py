"""``twolink control`` and ``twolink optimal``: the printed numbers are the API's, the run is
saved for ``twolink view``, bad input gets one line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from twolink_pin import Trajectory
from twolink_pin.cli import main
from twolink_pin.control import JointPD

SPRINGS = ["--spring", "joint1=40:pi/2", "--spring", "joint2=15:0"]


def test_control_pd_without_the_spring_term_prints_the_predicted_sag_and_saves_the_run(tmp_path, capsys):
    out = tmp_path / "pd.npz"
    status = main(["control", "paper", *SPRINGS, "--controller", "pd", "--compensate", "gravity",
                   "--q-ref", "0.5,0.5", "--kp", "200", "--kd", "40", "--t-final", "6",
                   "--out", str(out), "--json", str(tmp_path / "r.json")])
    assert status == 0
    text = capsys.readouterr().out
    run = Trajectory.load(out)
    arm = run.arm()
    sag = JointPD(arm, [0.5, 0.5], kp=200.0, kd=40.0, compensate="gravity").predicted_sag()
    np.testing.assert_allclose(np.array([0.5, 0.5]) - run.q[-1], sag, atol=1e-6)
    assert "predicted rest error" in text and f"{sag[0]:.4g}" in text
    assert run.metadata.has_torque and np.any(run.tau != 0.0)
    report = json.loads((tmp_path / "r.json").read_text())["report"]
    assert report["error_final"][0] == pytest.approx(abs(sag[0]), rel=1e-4)


def test_control_lqr_with_a_limit_and_a_region(tmp_path, capsys):
    status = main(["control", "paper", "--controller", "lqr", "--torque-limit", "30", "--region", "0.05,0.2",
                   "--t-final", "8", "--out", str(tmp_path / "lqr.npz")])
    assert status == 0
    text = capsys.readouterr().out
    assert "closed-loop eigenvalues" in text and "| 0.05 | 100% |" in text and "torque limit never reached" in text


@pytest.mark.parametrize("extra, message", [
    (["--controller", "pd", "--kp", "-1"], "kp must be positive definite"),
    (["--controller", "pd", "--q-ref", "0,0", "--torque-limit", "0.01"], "infeasible"),
    (["--controller", "lqr", "--lqr-r", "0"], "R must be positive definite"),
    (["--controller", "lqr", "--lqr-q", "1,2,3"], "--lqr-q"),
])
def test_control_bad_input_is_one_line(tmp_path, capsys, extra, message):
    assert main(["control", "paper", *extra, "--out", str(tmp_path / "x.npz")]) == 1
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_optimal_move_prints_the_table_and_saves_the_replay(tmp_path, capsys):
    pytest.importorskip("crocoddyl")
    out = tmp_path / "move.npz"
    status = main(["optimal", "paper", "--task", "move:0,0:1,-0.5:1", "--springs", "none,designed", "--knots", "25",
                   "--max-iterations", "60", "--out", str(out), "--json", str(tmp_path / "o.json")])
    assert status == 0
    text = capsys.readouterr().out
    data = json.loads((tmp_path / "o.json").read_text())
    efforts = {r["label"]: r["effort"] for r in data["rows"]}
    assert f"{efforts['designed']:.4g}" in text and efforts["designed"] < efforts["none"]
    run = Trajectory.load(out)
    assert run.metadata.extra["optimal"]["label"] == "designed"  # the least effort is saved
    np.testing.assert_allclose(run.q[-1], [1.0, -0.5], atol=1e-3)


def test_optimal_bad_task_is_one_line(tmp_path, capsys):
    assert main(["optimal", "paper", "--task", "move:0,0:1,1:0", "--out", str(tmp_path / "x.npz")]) == 1
    assert "duration" in capsys.readouterr().err


def test_the_offline_page_plots_the_torques_of_a_controlled_run_only(tmp_path):
    from twolink_pin import TwoLinkParameters, load_arm, simulate
    from twolink_pin.viz.html import plot_data

    arm = load_arm(TwoLinkParameters.paper("printed"))
    driven = simulate(arm, [0.3, 0.2], [0.0, 0.0], 1.0, samples=11, torque=JointPD(arm, [0.5, 0.5], kp=50.0, kd=5.0))
    plots = {p["title"]: p for p in plot_data(driven)["plots"]}
    torques = plots["Motor torques tau"]
    assert torques["unit"] == "N m"
    np.testing.assert_allclose(torques["series"][1]["values"], driven.tau[:, 1], rtol=1e-4)  # 5 digits shown
    free = simulate(arm, [0.3, 0.2], [0.0, 0.0], 1.0, samples=11)
    assert "Motor torques tau" not in {p["title"] for p in plot_data(free)["plots"]}


def test_optimal_without_crocoddyl_says_how_to_install_it(tmp_path, capsys, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "crocoddyl", None)
    monkeypatch.delitem(sys.modules, "twolink_pin.control.optimal.model", raising=False)
    assert main(["optimal", "paper", "--task", "swing-up:2", "--out", str(tmp_path / "x.npz")]) == 1
    err = capsys.readouterr().err
    assert "pip install 'twolink-pin[optimal]'" in err and err.count("\n") == 1
    assert not (tmp_path / "x.npz").exists()


def test_optimal_that_misses_its_goal_exits_1_and_says_why_on_the_last_line(tmp_path, capsys):
    pytest.importorskip("crocoddyl")
    out = tmp_path / "quick.npz"
    task = ["optimal", "paper:printed", "--task", "swing-up:1e-6", "--springs", "none", "--out", str(out)]
    assert main(task) == 1  # a microsecond swing-up converges to hardly moving: 3.1 rad short
    captured = capsys.readouterr()
    last = captured.err.strip().splitlines()[-1]
    assert last.startswith("twolink optimal: not solved: 'none' missed the goal") and "3.1 rad" in last
    assert "| missed the goal |" in captured.out and out.exists()  # still printed and saved
    assert main([*task, "--goal-tolerance", "4"]) == 0  # the same numbers within 4 rad: solved
    assert "not solved" not in capsys.readouterr().err


def test_optimal_help_documents_the_exit_status_and_the_tolerance(capsys):
    assert main(["optimal", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "exit status: 0 when every solve is solved; 1 when one is not" in text and "--goal-tolerance" in text


def test_optimal_saves_the_knots_and_gains_its_feedback_replay_used(tmp_path, capsys):
    pytest.importorskip("crocoddyl")
    from twolink_pin import TwoLinkParameters, load_arm, simulate

    out = tmp_path / "move.npz"
    assert main(["optimal", "paper:printed", "--task", "move:0,0:1,-0.5:1", "--springs", "none", "--knots", "25",
                 "--out", str(out)]) == 0
    run = Trajectory.load(out)
    saved = run.metadata.extra["optimal"]
    x, u, gains = (np.array(saved[k]) for k in ("knot_states", "knot_torques", "gains"))
    assert gains.shape == (25, 2, 4) and saved["status"] == "solved"
    # the saved law, played by hand: at each knot u_k - K_k (x - x_k), held over the step
    arm, state = load_arm(TwoLinkParameters.paper("printed")), x[0]
    for k in range(25):
        tau = u[k] - gains[k] @ (state - x[k])
        np.testing.assert_allclose(run.tau[4 * k], tau, rtol=1e-9, atol=1e-9)
        step = simulate(arm, state[:2], state[2:], 1.0 / 25, samples=2, torque=lambda t, q, v, tau=tau: tau)
        state = np.concatenate([step.q[-1], step.v[-1]])
    np.testing.assert_allclose(state, np.concatenate([run.q[-1], run.v[-1]]), atol=1e-9)
