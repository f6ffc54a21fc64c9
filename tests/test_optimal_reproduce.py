"""The ``twolink reproduce`` section on the optimal swing-up: its sentences follow its numbers."""

from __future__ import annotations

import sys

import pytest

from twolink_pin.reproduce import SECTIONS, optimal_motions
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
        assert row["goal_error"] < 1e-3 and row["converged"]
    saving = data["saving_vs_none"]["paper"]
    assert optimal_motions.verdict(saving) in text
    assert data["spring1_push_at_start_N_m"] == pytest.approx(40.0 * 3.141592653589793, rel=1e-12)
    assert files == [tmp_path / "optimal_swing_up.png"] and files[0].stat().st_size > 10_000


def test_without_crocoddyl_the_section_says_it_was_skipped(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "crocoddyl", None)
    monkeypatch.delitem(sys.modules, "twolink_pin.control.optimal.model", raising=False)
    text, data, files = optimal_motions.section(Context(out_dir=tmp_path))
    assert "Skipped" in text and "pip install 'twolink-pin[optimal]'" in text and files == []


def test_the_replay_sentence_follows_convergence_and_numbers():
    from types import SimpleNamespace

    def row(label, converged, error):  # noqa: ANN001, ANN202
        return SimpleNamespace(label=label, replay_error=error,
                               result=SimpleNamespace(converged=converged, iterations=200 if not converged else 20))

    both = optimal_motions.replay_sentence([row("none", True, 0.06), row("designed", True, 0.04)], 20)
    assert "converged solutions (none, designed) end within 0.06" in both and "did not converge" not in both
    mixed = optimal_motions.replay_sentence([row("none", True, 0.06), row("paper", False, 3.9)], 20)
    assert "(none) end within 0.06" in mixed
    assert "The paper solution did not converge in 200 iterations" in mixed and "ends 3.9 away" in mixed
