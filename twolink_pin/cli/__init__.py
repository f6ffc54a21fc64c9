"""The ``twolink`` command line tool.

Each subcommand lives in its own module of this package and exposes
``register(subparsers) -> None``, which adds its parser and sets ``handler`` (a
function ``(args) -> int``) as a default.  Modules are discovered, so adding a
subcommand touches no other file.  Errors of the library (:class:`TwoLinkError`) and
bad arguments end the program with one line on stderr and a non-zero status; no
traceback reaches the user.  A command's output files are written together when it
ends, or none of them (:func:`~twolink_pin._atomic.all_or_none`): a command whose stdout
cannot be written leaves none.  Ctrl-C ends it with
status 130 (``interrupted``), SIGTERM with 143 (``terminated``), SIGHUP with 129, each
after unwinding (temporaries removed, servers stopped).  A stdout that cannot be
written, and any name in any locale: see :mod:`._streams`.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import pkgutil
import signal
import sys
from collections.abc import Sequence
from typing import NoReturn

from .._atomic import all_or_none, os_cause
from ..errors import StandardOutputFailed, TwoLinkError
from ._common import check_outputs
from ._streams import EXIT_PIPE, say, standard_streams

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
    with standard_streams() as closed:
        if closed is not None:
            say(f"twolink: error: {closed.strerror} (EBADF); redirect it to a file or /dev/null")
            return EXIT_ERROR
        try:
            try:
                return _run(argv)
            except SystemExit as exit_:  # argparse's --help, --version and usage errors
                sys.stdout.flush()  # the help text to a full stdout is told too
                code = exit_.code
                return code if isinstance(code, int) else (0 if code is None else EXIT_USAGE)
        except StandardOutputFailed as err:
            if err.errno == errno.EPIPE:  # the reader is gone (| head): quiet, as a tool killed by SIGPIPE
                return EXIT_PIPE
            say(f"twolink: error: cannot write to standard output ({os_cause(OSError(err.errno, err.strerror))})")
            return EXIT_ERROR


def _run(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # said by the subcommand's parser, so the hint names its --help
        _innermost(parser, args).error(f"unrecognized arguments: {' '.join(extra)}")
    if getattr(args, "handler", None) is None:
        parser.print_help()
        return EXIT_USAGE
    try:
        check_outputs(args)
        with all_or_none():  # the command's files are written together at its end, or none of them
            status = int(args.handler(args) or 0)
            sys.stdout.flush()  # a full or closed stdout is told here, not at exit, and undoes the files
        return status
    except TwoLinkError as err:
        say(f"twolink {args.command}: error: {err}")
        return EXIT_ERROR
    except KeyboardInterrupt as err:  # Ctrl-C, or StopRequested (SIGINT, SIGTERM, SIGHUP)
        signum = getattr(err, "signum", signal.SIGINT)
        what = {signal.SIGTERM: "terminated", signal.SIGHUP: "hung up"}.get(signum, "interrupted")
        say(f"twolink {args.command}: {what}")
        return 128 + signum


if __name__ == "__main__":
    sys.exit(main())
