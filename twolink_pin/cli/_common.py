"""Argument helpers shared by the subcommands."""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import threading
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._atomic import check_output_name, check_writable
from ..errors import OutputPathError, ParameterError, StateError, StopRequested
from ..model.parameters import INERTIA_READINGS, PAPER_READING, Spring, TwoLinkParameters, inertia_reading
from ..numbers import parse_number

#: What a SOURCE is, in every subcommand's ``--help``.
SOURCE_HELP = (
    "the arm: a URDF path, 'erd:NAME' (a robot of example-robot-data), 'paper' (the paper's Section 5 arm "
    f"as its results were computed: the {PAPER_READING} reading, I = m l^2/12) or 'paper:READING' "
    f"({', '.join(INERTIA_READINGS)}; 'paper:printed' is the text's I = 1 kg m^2)")


def add_source(parser: argparse.ArgumentParser, flag: str | None = None, what: str = "") -> None:
    """The SOURCE argument: positional, or the option ``flag`` (default none) doing ``what``."""
    if flag:
        parser.add_argument(flag, metavar="SOURCE", default=None, help=f"{what}: {SOURCE_HELP}")
    else:
        parser.add_argument("source", metavar="SOURCE", help=SOURCE_HELP)


def resolve_source(text: str) -> Any:
    """A CLI SOURCE: ``paper`` (the :data:`PAPER_READING`) / ``paper:READING`` give
    :class:`TwoLinkParameters`; anything else (a path, ``erd:NAME``) is passed to
    :func:`load_arm` as it is."""
    if text == "paper" or text.startswith("paper:"):
        reading = text.partition(":")[2] or PAPER_READING
        return TwoLinkParameters.paper(inertia_reading(reading))
    return text


_number = parse_number  # one parser for every number the CLI reads (pi allowed)


def parse_spring(text: str) -> tuple[str, Spring]:
    """``JOINT=K[:Q0]`` -> (joint, Spring(K [N m/rad], Q0 [rad]))."""
    joint, sep, rest = text.partition("=")
    if not sep or not joint:
        raise ParameterError(f"--spring {text!r}: expected JOINT=K[:Q0]", name="--spring", value=text)
    k_text, _, q0_text = rest.partition(":")
    k = _number(k_text, f"--spring {joint} stiffness")
    q0 = _number(q0_text, f"--spring {joint} rest angle") if q0_text else 0.0
    return joint, Spring(k, q0)


def parse_damping(text: str) -> tuple[str, float]:
    """``JOINT=D`` -> (joint, D [N m s/rad])."""
    joint, sep, value = text.partition("=")
    if not sep or not joint:
        raise ParameterError(f"--damping {text!r}: expected JOINT=D", name="--damping", value=text)
    return joint, _number(value, f"--damping {joint}")


def parse_vector(text: str, what: str, nv: int | None = None) -> np.ndarray:
    """``"a,b,c"`` -> ``array([a, b, c])`` (numbers as :func:`twolink_pin.numbers.parse_number`
    reads them: ``pi/2`` too); with ``nv``, a single value is repeated for every joint and
    other lengths are refused.  The one vector parser of the command line."""
    parts = [p for p in text.split(",") if p.strip() != ""]
    if not parts:
        raise ParameterError(f"{what}: expected comma-separated numbers, got {text!r}", name=what, value=text)
    values = np.array([_number(p, what) for p in parts])
    if nv is not None:
        if values.size == 1:
            values = np.full(nv, values[0])
        elif values.size != nv:
            raise StateError(f"{what}: expected {nv} values (one per joint), got {values.size} in {text!r}",
                             name=what, expected=f"{nv} values", value=text)
    return values


def output_path(given: str | os.PathLike, option: str, suffixes: Sequence[str] = ()) -> Path:
    """An output path the command will write, checked before any work: a name a file
    can have, one of ``suffixes`` (any when empty; compared lower-case), in a folder
    that exists (a mistyped folder is not created).  The one check of every output path.

    Raises:
        OutputPathError: naming the option, the path and what is wrong.
    """
    path = check_output_name(given)
    if suffixes and path.suffix.lower() not in suffixes:
        listed = suffixes[0] if len(suffixes) == 1 else f"{', '.join(suffixes[:-1])} or {suffixes[-1]}"
        raise OutputPathError(f"{option} {path}: expected a {listed} file name", path=str(path))
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise OutputPathError(f"{option} {path}: folder {folder} does not exist", path=str(path))
    return check_writable(path)  # a read-only folder, no permission


def plot_suffixes() -> tuple[str, ...]:
    """The file suffixes matplotlib can save a figure as (``.png``, ``.pdf``, ``.svg``, ...)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    return tuple(f".{kind}" for kind in FigureCanvasAgg.get_supported_filetypes())


def check_outputs(args: argparse.Namespace) -> None:
    """Check the ``--json`` and ``--plot`` outputs a parsed command line asks for with
    :func:`output_path` (``--plot`` in a format matplotlib writes), before its handler runs.
    A ``--json`` that is a flag (``twolink info --json`` prints JSON) names no file."""
    json_out, plot_out = getattr(args, "json", None), getattr(args, "plot", None)
    if isinstance(json_out, (str, os.PathLike)):
        output_path(json_out, "--json")
    if isinstance(plot_out, (str, os.PathLike)):
        output_path(plot_out, "--plot", plot_suffixes())


def run_output(text: str) -> Path:
    """``--out FILE`` of a command that saves a run: a ``.npz``, ``.csv`` or ``.mcap`` (ROS 2
    bag) name (:func:`output_path`).

    Raises:
        OutputPathError: another suffix, or a missing folder (checked before any work is done).
        DependencyError: ``.mcap`` without the rosbags package.
    """
    from ..simulation import rosbag_io
    from ..simulation.trajectory_io import SUFFIXES

    out = output_path(text, "--out", (*SUFFIXES, rosbag_io.SUFFIX))
    if out.suffix.lower() == rosbag_io.SUFFIX:
        rosbag_io.rosbags()
    return out


def add_arm_arguments(parser: argparse.ArgumentParser) -> None:
    """``--spring``, ``--damping`` and ``--gravity``, the overrides of :func:`load_arm`."""
    parser.add_argument("--spring", action="append", default=[], metavar="JOINT=K[:Q0]",
                        help="spring on JOINT: stiffness K [N m/rad], rest angle Q0 [rad] (repeatable)")
    parser.add_argument("--damping", action="append", default=[], metavar="JOINT=D",
                        help="viscous damping on JOINT [N m s/rad] (repeatable)")
    parser.add_argument("--gravity", type=str, default=None, metavar="G",
                        help="gravity magnitude along world -z [m/s^2]")


def arm_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """Keyword arguments of :func:`load_arm` from the parsed overrides."""
    out: dict[str, Any] = {}
    if args.spring:
        out["springs"] = dict(parse_spring(s) for s in args.spring)
    if args.damping:
        out["damping"] = dict(parse_damping(d) for d in args.damping)
    if args.gravity is not None:
        out["gravity"] = _number(args.gravity, "--gravity")
    return out


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _raise_stop(signum: int, frame: object) -> None:
    raise StopRequested(signum)


@contextlib.contextmanager
def stop_on_signals() -> Iterator[None]:
    """Within the block (or the decorated function), SIGINT (Ctrl-C) and SIGTERM raise
    :class:`StopRequested` in the main thread, so that a serving command unwinds and
    stops its embedded server instead of dying with it left running (SIGTERM) or going
    on (SIGINT ignored).

    Both are taken even where the process inherited SIGINT ignored, as a background job
    of a shell script does (Python then leaves Ctrl-C ignored): these commands say
    "Ctrl-C stops", so it has to.  The previous handlers come back on leaving.  Off the
    main thread, where Python allows no handler, the block runs unchanged."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, _raise_stop) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)
