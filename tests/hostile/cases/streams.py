"""The command line's standard streams (issue 24): a non-UTF-8 locale with non-ASCII
joint names, and a stdout that is full (``/dev/full``), whose reader has gone (``| head
-c1``: every write gets EPIPE) or that is closed (``>&-``).

Expected, as of a Unix tool: a full or closed stdout ends the command with one line on
stderr naming the cause and status 1; a reader gone ends it quietly with 141 (128 +
SIGPIPE); any name prints in any locale (characters the locale lacks as escapes).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from tests.hostile.corpus import CliCall, case

#: Joint names the C locale cannot encode, and the escape each prints as.
NAMES = {"umlaut": ("Gelenk_ä1", "Gelenk_\\xe41"), "cjk": ("関節1", "\\u95a2\\u7bc01"),
         "emoji": ("joint_🦾", "joint_\\U0001f9be"), "rtl": ("مفصل", "\\u0645\\u0641\\u0635\\u0644")}
LOCALES = {"c": (("LC_ALL", "C"), ("PYTHONUTF8", "0"), ("PYTHONIOENCODING", "")),
           "posix": (("LC_ALL", "POSIX"), ("PYTHONUTF8", "0"), ("PYTHONIOENCODING", "")),
           "latin-1-io": (("PYTHONIOENCODING", "latin-1"), ("PYTHONUTF8", "0"))}


def _named_arm(tmp: Path, name: str) -> str:
    from twolink_pin.reproduce.shipped import paper_urdf

    (tmp / "arm.urdf").write_text(paper_urdf().replace('"joint1"', f'"{name}"'), encoding="utf-8")
    return "arm.urdf"


#: Commands printing the joint names (argv after ``twolink``, the arm's path put in for ARM).
PRINTING = {"info": ("info", "ARM"), "info-json": ("info", "ARM", "--json"),
            "simulate": ("simulate", "ARM", "--t-final", "0.2", "--out", "r.npz"),
            "equilibria": ("equilibria", "ARM", "--spring", "joint2=15")}


def _locale_case(command: tuple[str, ...], name: str, escape: str,
                 env: tuple[tuple[str, str], ...]) -> Callable[[Path], CliCall]:
    def make(tmp: Path) -> CliCall:
        arm = _named_arm(tmp, name)
        argv = tuple(a.replace("ARM", arm) for a in command)
        # JSON escapes the name itself; the table and warnings print it as the escape
        return CliCall(argv, ok=True, env=env, says=() if "--json" in command else (escape,))

    return make


for _cmd, _argv in PRINTING.items():
    for _name, (_joint, _escape) in NAMES.items():
        for _locale, _env in LOCALES.items():
            if _locale == "latin-1-io" and _name != "cjk":  # latin-1 has the umlaut (bytes not UTF-8)
                continue
            case(f"streams/{_locale}-locale-{_cmd}-{_name}", 32, produces=("r.npz",))(
                _locale_case(_argv, _joint, _escape, _env))


@case("streams/c-locale-error-naming-a-joint", 32)
def _locale_error(tmp: Path) -> CliCall:
    """An error message naming a non-ASCII joint, under the C locale: one line, escaped."""
    arm = _named_arm(tmp, "Gelenk_ä1")
    return CliCall(("simulate", arm, "--spring", "joint9=5", "--out", "r.npz"), ("joint9", "Gelenk_\\xe41"),
                   env=LOCALES["c"])


#: Commands whose output is on stdout: argv, and whether they write more than a pipe holds.
STDOUT = {"info": ("info", "paper"), "info-json": ("info", "paper", "--json"),
          "help": ("--help",), "version": ("--version",), "sweep-help": ("sweep", "--help"),
          "simulate": ("simulate", "paper", "--t-final", "0.2", "--out", "r.npz"),
          "equilibria": ("equilibria", "paper:slender-rod"),
          "sweep-show": ("sweep", "show", "missing.zarr")}


def _stdout_case(argv: tuple[str, ...], mode: str) -> Callable[[Path], CliCall]:  # the run not saved either
    def make(tmp: Path) -> CliCall:
        if mode == "reader-gone":
            return CliCall(argv, stdout=mode, status=141)
        return CliCall(argv, ("standard output", "ENOSPC" if mode == "full" else "EBADF"), stdout=mode)

    return make


for _cmd, _argv in STDOUT.items():
    if _cmd == "sweep-show":
        continue
    for _mode in ("full", "reader-gone", "closed"):
        case(f"streams/stdout-{_mode}-{_cmd}", 35, time_ceiling=120.0)(_stdout_case(_argv, _mode))


@case("streams/stdout-full-but-error-first", 35)
def _error_first(tmp: Path) -> CliCall:
    """A command that fails before it prints: its own error, not stdout's."""
    return CliCall(("sweep", "show", "missing.zarr"), ("missing.zarr",), stdout="full")
