"""Every case of the hostile-input corpus (tests/hostile) gets its clear refusal or its
right reading: no traceback, hang, crash, silent misreading or leftover file."""

from __future__ import annotations

import pytest

from tests.hostile import cases  # noqa: F401 -- registers the cases
from tests.hostile.corpus import CLASSES, OUTCOMES, REGISTRY, Outcome, run_case, table


@pytest.mark.parametrize("name", sorted(n for n in REGISTRY if not n.startswith("selftest/")))
def test_case_is_clear(name: str) -> None:
    outcome = run_case(name)
    assert outcome.outcome == "clear", f"{outcome.outcome}: {outcome.detail} {outcome.leftovers or ''}"


def test_every_failure_class_has_cases() -> None:
    covered = {c.failure_class for n, c in REGISTRY.items() if not n.startswith("selftest/")}
    assert sorted(set(CLASSES) - covered) == []


def test_table_counts_what_it_is_given() -> None:
    outcomes = [Outcome("a", 1, "clear"), Outcome("b", 1, "hang"), Outcome("c", 5, "silent")]
    text = table(outcomes)
    row1 = next(line for line in text.splitlines() if line.startswith("| 1 |"))
    cells = [c.strip() for c in row1.strip("|").split("|")]
    assert cells[2] == "2"
    assert cells[3 + OUTCOMES.index("clear")] == "1" and cells[3 + OUTCOMES.index("hang")] == "1"
    assert text.splitlines()[-1].split("|")[3].strip() == "3"


SELFTEST = {"selftest/crash": "crash", "selftest/hang": "hang", "selftest/traceback": "traceback",
            "selftest/silent": "silent", "selftest/misread": "silent", "selftest/unclear": "unclear",
            "selftest/unwarned": "silent", "selftest/leftover": "leftover", "selftest/clear": "clear",
            "selftest/cli-unclear": "unclear", "selftest/cli-silent": "silent", "selftest/cli-clear": "clear"}


@pytest.mark.parametrize("name", sorted(SELFTEST))
def test_runner_tells_outcomes_apart(name: str) -> None:
    import tests.hostile.selftest  # noqa: F401 -- registers cases that fail on purpose

    assert run_case(name).outcome == SELFTEST[name]
