"""Cases that misbehave on purpose, one per outcome, so the runner is shown to tell
each failure apart (tests/test_hostile.py); not part of the corpus."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

from tests.hostile.corpus import Accepted, CliCall, Refused, Warned, case
from twolink_pin.errors import StateError, TwoLinkWarning


@case("selftest/crash", 10, Refused(StateError))
def _crash(tmp: Path):  # noqa: ANN202
    return lambda: os.kill(os.getpid(), signal.SIGSEGV)


@case("selftest/hang", 10, Refused(StateError), time_ceiling=1.0)
def _hang(tmp: Path):  # noqa: ANN202
    return lambda: time.sleep(3.0)


@case("selftest/traceback", 10, Refused(StateError))
def _traceback(tmp: Path):  # noqa: ANN202
    return lambda: {}["missing"]


@case("selftest/silent", 10, Refused(StateError))
def _silent(tmp: Path):  # noqa: ANN202
    return lambda: 42


@case("selftest/misread", 10, Accepted(lambda v: None if v == 1 else (_ for _ in ()).throw(AssertionError(v))))
def _misread(tmp: Path):  # noqa: ANN202
    return lambda: 2


@case("selftest/unclear", 10, Refused(StateError, ("q0",)))
def _unclear(tmp: Path):  # noqa: ANN202
    def action() -> None:
        raise StateError("something is wrong")
    return action


@case("selftest/unwarned", 10, Warned(TwoLinkWarning, ("mimic",)))
def _unwarned(tmp: Path):  # noqa: ANN202
    return lambda: None


@case("selftest/leftover", 10, Refused(StateError))
def _leftover(tmp: Path):  # noqa: ANN202
    def action() -> None:
        (tmp / ".out.npz.1234.tmp").write_bytes(b"half")
        raise StateError("refused, but left a file")
    return action


@case("selftest/clear", 10, Refused(StateError, ("q0",)))
def _clear(tmp: Path):  # noqa: ANN202
    def action() -> None:
        raise StateError("q0 must be finite")
    return action


@case("selftest/cli-unclear", 20)
def _cli_unclear(tmp: Path) -> CliCall:
    return CliCall(("info", "no-such-file.urdf"), names=("a name it does not print",))


@case("selftest/cli-silent", 20)
def _cli_silent(tmp: Path) -> CliCall:
    return CliCall(("info", "paper"))


@case("selftest/cli-clear", 20)
def _cli_clear(tmp: Path) -> CliCall:
    return CliCall(("info", "no-such-file.urdf"), names=("no-such-file.urdf",))
