"""The ``twolink reproduce`` section on the optimal swing-up: its sentences follow its numbers."""

from __future__ import annotations

import sys

import pytest

from twolink_pin.reproduce import optimal_motions
from twolink_pin.reproduce.runner import SECTIONS
from twolink_pin.reproduce.runs import Context


def test_the_verdict_says_save_or_cost_by_the_sign_of_the_saving():
    assert optimal_motions.verdict(0.66) == "they save 66 % of the effort"
    assert optimal_motions.verdict(-1.8) == "they cost 2.8 times the effort"
    assert optimal_motions.verdict(0.0).startswith("they save")


def test_the_section_is_in_the_report():
    assert ("optimal_motions", optimal_motions.section) in SECTIONS


def test_the_section_tabulates_the_swing_up_and_writes_its_figure(tmp_path, monkeypatch):
    pytest.importorskip("crocoddyl")
    monkeypatch.setattr(optimal_motions, "KNOTS", 40)  # a coarser grid: the same sentences, a third of the work
    text, data, files = optimal_motions.section(Context(out_dir=tmp_path))
    rows = {r["label"]: r for r in data["rows"]}
    assert set(rows) == {"none", "paper", "designed"}
    for label, row in rows.items():
        assert f"| {label} |" in text and f"{row['effort']:.4g}" in text
        assert row["status"] == "solved", row["reason"]
        assert row["feedback_angle_error"] < 2e-3 and row["feedback_velocity_error"] < 1e-2
    saving = data["saving_vs_none"]["paper"]
    assert optimal_motions.verdict(saving) in text
    assert data["spring1_push_at_start_N_m"] == pytest.approx(40.0 * 3.141592653589793, rel=1e-12)
    assert files == [tmp_path / "optimal_swing_up.png"] and files[0].stat().st_size > 10_000


def test_without_crocoddyl_the_section_says_it_was_skipped(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "crocoddyl", None)
    monkeypatch.delitem(sys.modules, "twolink_pin.control.optimal.model", raising=False)
    text, data, files = optimal_motions.section(Context(out_dir=tmp_path))
    assert "Skipped" in text and "pip install 'twolink-pin[optimal]'" in text and files == []


def _row(label, status, closed=(1e-5, 2e-5), opened=(6e-3, 4e-2)):  # noqa: ANN001, ANN202
    from types import SimpleNamespace

    from twolink_pin.control.optimal import GOAL_TOLERANCE, GoalError

    return SimpleNamespace(label=label, status=status, closed_loop=GoalError(*closed), open_loop=GoalError(*opened),
                           result=SimpleNamespace(iterations=200 if status != "solved" else 20,
                                                  tolerance=GOAL_TOLERANCE))


def test_a_ratio_of_efforts_is_quoted_only_between_solved_motions():
    assert optimal_motions.compared(_row("paper", "solved"), _row("none", "solved"), -6.0) == \
        "they cost 7 times the effort"
    unsolved = optimal_motions.compared(_row("paper", "not converged"), _row("none", "solved"), -6.0)
    assert "times" not in unsolved and "the paper solve not converged (200 iterations)" in unsolved


def test_the_replay_sentence_gives_both_replays_and_judges_the_feedback_one():
    rows = [_row("none", "solved"), _row("designed", "solved", opened=(5.7e-3, 5.4e-2))]
    text = optimal_motions.replay_sentence(rows, 20)
    assert "end none 1e-05 rad, 2e-05 rad/s, designed 1e-05 rad, 2e-05 rad/s" in text
    assert "all within the goal tolerance of 0.002 rad and 0.01 rad/s" in text
    assert "open loop, the same torques end none 0.006 rad, 0.04 rad/s, designed 0.0057 rad, 0.054 rad/s" in text
    missed = optimal_motions.replay_sentence([_row("paper", "solved", closed=(3e-3, 1e-3))], 20)
    assert "not all within" in missed
