"""Every case of the hostile-input corpus (tests/hostile) gets its clear refusal or its
right reading: no traceback, hang, crash, silent misreading or leftover file."""

from __future__ import annotations

import os
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor

import pytest

from tests.hostile import cases  # noqa: F401 -- registers the cases
from tests.hostile.corpus import CLASSES, OUTCOMES, REGISTRY, Outcome, run_case, table

#: Cases run at once (each in its own process): ``TWOLINK_HOSTILE_JOBS``, else 2 or the
#: machine's cores if fewer. Two halve the corpus's wall time on CI's 2-core machine.
JOBS = max(1, int(os.environ.get("TWOLINK_HOSTILE_JOBS") or min(2, os.cpu_count() or 1)))


@pytest.fixture(scope="module")
def outcomes(request: pytest.FixtureRequest) -> Iterator[dict[str, Future[Outcome]]]:
    """Every selected case of this module, submitted at once in test order to :data:`JOBS`
    workers; each test waits for its own."""
    names = [item.callspec.params["name"] for item in request.session.items
             if getattr(item, "originalname", None) == "test_case_is_clear" and item.module is request.module]
    pool = ThreadPoolExecutor(max_workers=JOBS)
    try:
        yield {name: pool.submit(run_case, name) for name in names}
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


@pytest.mark.parametrize("name", sorted(n for n in REGISTRY if not n.startswith("selftest/")))
def test_case_is_clear(name: str, outcomes: dict[str, Future[Outcome]]) -> None:
    outcome = outcomes[name].result()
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
