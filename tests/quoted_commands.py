"""The ``twolink`` commands a document quotes, found and run as printed.

A quoted command is a line of a code block that starts with ``twolink`` (a trailing
``\\`` continues it, a trailing ``# ...`` comments it) or an inline code span
```twolink ...``` of the prose.  Each is one of three kinds:

- a *synopsis*: it names a placeholder (an upper-case word such as ``SOURCE`` or
  ``Q_START``, or ``|`` / ``[...]`` for alternatives), or it is a subcommand's bare name
  in the prose (```twolink optimal``` refers to the command); its subcommand and every
  ``--option`` it names must exist;
- a *long* command: the document marks it with ``# long: REASON`` after it in a code
  block, or ``<!-- long: REASON -->`` right after its span; it must parse as printed,
  and REASON must be one this module checks (:data:`LONG_REASONS`);
- any other command runs as printed and must exit 0.

A mark holds for every quotation of the same command text, in any document.
"""

from __future__ import annotations

import argparse
import re
import shlex
from dataclasses import dataclass
from pathlib import Path

import pytest

from twolink_pin.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]

PLACEHOLDER = re.compile(r"(?<![A-Za-z0-9_.:/=-])[A-Z][A-Z0-9_]{2,}(?![a-z])|[|\[\]]")
INLINE = re.compile(r"`(twolink [^`]+)`(\s*<!--\s*long:\s*(.*?)\s*-->)?", flags=re.S)
FENCE = re.compile(r"```[a-z]*\n(.*?)```", flags=re.S)

#: Why a command may be left unrun, with the check that the reason is true of it:
#: ``serves`` -- it serves a browser view until stopped (a view without --html, or
#: ``--view``); ``minutes`` -- one of the subcommands that take minutes on a 2-core
#: machine (the whole reproduction, the benchmark suite, the Crocoddyl solves of
#: ``optimal``); ``yours`` -- it reads files of the reader's own (a path it names is
#: not in the repository).
MINUTES_COMMANDS = ("reproduce", "bench", "optimal")


def _names_a_missing_file(args: argparse.Namespace, argv: list[str]) -> bool:
    named = [w for w in argv[1:] if not w.startswith("-") and ("." in w or "_" in w) and ":" not in w]
    return any(not (ROOT / w).exists() for w in named)


LONG_REASONS = {
    "serves": lambda args, argv: (args.command == "view" and not args.html) or bool(getattr(args, "view", False)),
    "minutes": lambda args, argv: args.command in MINUTES_COMMANDS,
    "yours": _names_a_missing_file,
}


@dataclass(frozen=True)
class Quoted:
    """One quoted command: its text, where it is, and its mark (None, or the reason)."""

    text: str
    where: str
    long: str | None
    prose: bool = False

    @property
    def argv(self) -> list[str]:
        return shlex.split(self.text)[1:]

    @property
    def synopsis(self) -> bool:
        return bool(PLACEHOLDER.search(self.text)) or (self.prose and len(self.argv) == 1)


def quoted(text: str, where: str) -> list[Quoted]:
    """Every ``twolink`` command ``text`` quotes, in order (code blocks first, then prose)."""
    found: list[Quoted] = []
    prose = FENCE.sub("", text)
    for block in FENCE.findall(text):
        lines = block.replace("\\\n", " ").splitlines()
        for line in lines:
            command, _, comment = line.strip().partition(" # ")
            if command.startswith("twolink "):
                mark = re.match(r"\s*long:\s*(\S.*)", comment)
                found.append(Quoted(" ".join(command.split()), where, mark.group(1) if mark else None))
    for match in INLINE.finditer(prose):
        found.append(Quoted(" ".join(match.group(1).split()), where, match.group(3), prose=True))
    return found


def with_marks(commands: list[Quoted]) -> list[Quoted]:
    """The commands, each long when any quotation of the same text is marked long."""
    marks = {c.text: c.long for c in commands if c.long}
    return [Quoted(c.text, c.where, marks.get(c.text), c.prose) for c in commands]


def parse(argv: list[str]) -> argparse.Namespace:
    """``argv`` parsed as the CLI parses it; AssertionError with argparse's message if it does not."""
    try:
        return build_parser().parse_args(argv)
    except SystemExit as err:
        raise AssertionError(f"'twolink {shlex.join(argv)}' does not parse (status {err.code})") from err


def options_of(argv: list[str]) -> tuple[argparse.ArgumentParser, list[str]]:
    """The subcommand's parser of a synopsis, and the options it names."""
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert argv and argv[0] in sub.choices, f"no subcommand {argv[:1]}"
    return sub.choices[argv[0]], [w.split("=")[0] for w in argv[1:] if w.startswith("--")]


def long_reason_holds(command: Quoted) -> bool:
    """Whether the mark of a long command is one of :data:`LONG_REASONS` and true of it."""
    assert command.long is not None
    kind = command.long.split()[0].rstrip(",;:")
    check = LONG_REASONS.get(kind)
    return check is not None and bool(check(parse(command.argv), command.argv))


def synopsis_holds(command: Quoted) -> bool:
    """Whether a synopsis's subcommand exists and takes every option it names."""
    parser, options = options_of(command.argv)
    return all(option in parser._option_string_actions for option in options)


def run_as_printed(folder: Path, commands: list[Quoted], monkeypatch: pytest.MonkeyPatch) -> int:
    """Check every command of one document in order in ``folder`` (the repository's urdf/
    beside them): run each runnable one (exit 0), parse each long one and check its
    reason, check each synopsis's options.  Returns how many ran."""
    (folder / "urdf").symlink_to(ROOT / "urdf")
    monkeypatch.chdir(folder)
    ran = 0
    for command in commands:
        if command.synopsis:
            assert synopsis_holds(command), f"{command.where}: '{command.text}' names an option its command lacks"
        elif command.long is not None:
            assert long_reason_holds(command), f"{command.where}: '{command.text}' marked 'long: {command.long}'"
        else:
            assert main(command.argv) == 0, f"{command.where}: '{command.text}' failed"
            ran += 1
    return ran
