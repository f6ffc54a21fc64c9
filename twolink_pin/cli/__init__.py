"""The ``twolink`` command line tool.

Each subcommand lives in its own module of this package and exposes
``register(subparsers) -> None``, which adds its parser and sets ``handler`` (a
function ``(args) -> int``) as a default.  Modules are discovered, so adding a
subcommand touches no other file.  Errors of the library (:class:`TwoLinkError`) and
bad arguments end the program with one line on stderr and a non-zero status; no
traceback reaches the user.  Ctrl-C ends it with status 130 (``interrupted``); a
serving command (``view``, ``modes --view``) also takes SIGTERM, and ends with 143
(``terminated``).
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import signal
import sys
from collections.abc import Sequence
from typing import NoReturn

from ..errors import TwoLinkError
from ._common import check_outputs

EXIT_USAGE = 2
EXIT_ERROR = 1


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line: ``twolink <cmd>: error: ...``."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    """The parser with every discovered subcommand registered."""
    from .. import __version__

    parser = _Parser(prog="twolink", description="Robot arms with torsion springs, on Pinocchio.")
    parser.add_argument("--version", action="version", version=f"twolink-pin {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(subparsers)
    return parser


def _innermost(parser: argparse.ArgumentParser, args: argparse.Namespace) -> argparse.ArgumentParser:
    """The parser of the (sub)subcommand ``args`` chose, else ``parser`` itself."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            child = action.choices.get(getattr(args, action.dest, None) or "")
            if child is not None:
                return _innermost(child, args)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``twolink`` console script; returns the exit status."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # said by the subcommand's parser, so the hint names its --help
        _innermost(parser, args).error(f"unrecognized arguments: {' '.join(extra)}")
    if getattr(args, "handler", None) is None:
        parser.print_help()
        return EXIT_USAGE
    try:
        check_outputs(args)
        return int(args.handler(args) or 0)
    except TwoLinkError as err:
        print(f"twolink {args.command}: error: {err}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt as err:  # Ctrl-C, or StopRequested (SIGINT, SIGTERM)
        signum = getattr(err, "signum", signal.SIGINT)
        what = "terminated" if signum == signal.SIGTERM else "interrupted"
        print(f"twolink {args.command}: {what}", file=sys.stderr)
        return 128 + signum
    except BrokenPipeError:
        return EXIT_ERROR


if __name__ == "__main__":
    sys.exit(main())
