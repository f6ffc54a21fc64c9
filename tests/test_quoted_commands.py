"""Every ``twolink`` command README.md and docs/*.md quote runs as printed (the report's
own are run in tests/test_reproduce.py, on the report it writes)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.quoted_commands import (
    ROOT,
    Quoted,
    long_reason_holds,
    parse,
    quoted,
    run_as_printed,
    synopsis_holds,
    with_marks,
)

DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
ALL = with_marks([q for doc in DOCS for q in quoted(doc.read_text(encoding="utf-8"), doc.name)])
RUN = [c for c in ALL if not c.synopsis and c.long is None]


def test_the_documents_quote_commands_and_most_run() -> None:
    assert len(ALL) >= 25
    assert len(RUN) >= 15  # marking commands long is the exception


@pytest.mark.parametrize("doc", [d.name for d in DOCS])
def test_commands_run_as_printed(doc: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    commands = [c for c in RUN if c.where == doc]
    assert run_as_printed(tmp_path, commands, monkeypatch) == len(commands)


@pytest.mark.parametrize("command", [c for c in ALL if c.long is not None], ids=lambda c: c.text[:60])
def test_a_long_command_parses_and_its_mark_says_why(command: Quoted) -> None:
    assert long_reason_holds(command), f"{command.where}: '{command.text}' is marked 'long: {command.long}'"


@pytest.mark.parametrize("command", [c for c in ALL if c.synopsis], ids=lambda c: c.text[:60])
def test_a_synopsis_names_a_subcommand_and_options_that_exist(command: Quoted) -> None:
    assert synopsis_holds(command), f"{command.where}: '{command.text}' names an option its command lacks"


DOC = """Run `twolink simulate paper --out a.npz`, or `twolink reproduce --out r` <!-- long: minutes -->.

```
twolink modes paper --spring joint1=40 \\
              --json m.json          # the modes
twolink view a.npz                   # long: serves the page until stopped
twolink identify SOURCE LOG --out x.urdf
```
"""


def test_the_finder_reads_blocks_continuations_marks_and_placeholders() -> None:
    found = quoted(DOC, "doc")
    assert [(c.text, c.long, c.synopsis) for c in found] == [
        ("twolink modes paper --spring joint1=40 --json m.json", None, False),
        ("twolink view a.npz", "serves the page until stopped", False),
        ("twolink identify SOURCE LOG --out x.urdf", None, True),
        ("twolink simulate paper --out a.npz", None, False),
        ("twolink reproduce --out r", "minutes", False),
    ]
    marked = with_marks([*found, Quoted("twolink reproduce --out r", "other", None)])
    assert marked[-1].long == "minutes"
    named, typed = quoted("See `twolink optimal`.\n\n```\ntwolink verify\n```\n", "doc")[::-1]
    assert named.synopsis and not typed.synopsis  # a name in the prose refers; a code line is typed


def test_a_long_mark_must_be_true_of_its_command() -> None:
    assert long_reason_holds(Quoted("twolink view a.npz", "d", "serves until stopped"))
    assert not long_reason_holds(Quoted("twolink view a.npz --html a.html", "d", "serves until stopped"))
    assert not long_reason_holds(Quoted("twolink simulate paper --out a.npz", "d", "minutes"))
    assert not long_reason_holds(Quoted("twolink reproduce", "d", "slow"))  # not a reason this test knows
    assert long_reason_holds(Quoted("twolink identify my_arm.urdf spring_log --out x.urdf", "d", "yours"))
    assert not long_reason_holds(Quoted("twolink info urdf/twolink.urdf", "d", "yours"))  # in the repository
    with pytest.raises(AssertionError, match="does not parse"):
        parse(["optimal", "paper", "--task", "swing-up:2"])  # --out is required


def test_a_synopsis_must_name_options_that_exist() -> None:
    assert synopsis_holds(Quoted("twolink identify SOURCE LOG --out x.urdf --known K", "d", None))
    assert not synopsis_holds(Quoted("twolink identify SOURCE LOG --outfile x.urdf", "d", None))
