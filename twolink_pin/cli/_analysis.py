"""Argument parsing and output shared by the analysis subcommands
(``equilibria``, ``modes``, ``torques``, ``design-springs``)."""

from __future__ import annotations

import argparse
import functools
import json
import math
import os
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._atomic import write_text
from ..checks import json_compatible
from ..errors import ParameterError, StateError, TwoLinkWarning
from ..model.arm import Arm
from ..numbers import parse_number as number
from ..urdf_io.loading import load_arm
from ._common import add_arm_arguments, add_source, arm_overrides, output_path, resolve_source
from ._common import parse_vector as vector

if TYPE_CHECKING:  # the analysis package is imported when a subcommand runs
    from ..analysis.motions import Motion

MOTION_HELP = (
    "the motion: 'quintic:FROM:TO:DURATION' (rest-to-rest move, e.g. quintic:0,0:pi/2,0:2), "
    "'sine:CENTRE:AMPLITUDE:FREQ_HZ:DURATION' (e.g. sine:pi/2,0:0.5,0.5:0.5:4), "
    "'poses:LO:HI:N[,LO:HI:N...]' (a grid of poses to hold, one LO:HI:N per joint), or "
    "'file:RUN' (a trajectory saved by 'twolink simulate', .npz, .csv or .mcap). Angles [rad]; 'pi' is allowed"
)


def report_warnings(handler: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Run ``handler`` and print the library's warnings as ``warning: ...`` lines on stderr."""

    @functools.wraps(handler)
    def wrapped(args: argparse.Namespace) -> int:
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", TwoLinkWarning)
                return handler(args)
        finally:
            # outside the recording context: re-issued warnings must not land in `caught`
            for w in caught:
                if issubclass(w.category, TwoLinkWarning):
                    print(f"warning: {w.message}", file=sys.stderr)
                else:
                    warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)

    return wrapped


def intervals(text: str, what: str, nv: int) -> list[tuple[float, float]]:
    """``"LO:HI[,LO:HI...]"`` -> one (lo, hi) per joint (one interval is used for all)."""
    items = [p for p in text.split(",") if p.strip() != ""]
    out = []
    for item in items:
        lo, sep, hi = item.partition(":")
        if not sep:
            raise ParameterError(f"{what}: expected LO:HI, got {item!r}", name=what, value=text)
        out.append((number(lo, what) if lo.strip() else -math.inf, number(hi, what) if hi.strip() else math.inf))
    if len(out) == 1:
        out = out * nv
    if len(out) != nv:
        raise StateError(f"{what}: expected one LO:HI per joint ({nv}), got {len(out)} in {text!r}",
                         name=what, expected=f"{nv} intervals", value=text)
    return out


def add_motion_arguments(parser: argparse.ArgumentParser) -> None:
    """``--motion MOTION``, ``--samples N`` and ``--max-samples N``."""
    parser.add_argument("--motion", required=True, metavar="MOTION", help=MOTION_HELP)
    parser.add_argument("--samples", type=int, default=None, metavar="N",
                        help="samples of a quintic or sine motion (default 401 / 50 per period)")
    parser.add_argument("--max-samples", type=int, default=None, metavar="N",
                        help="refuse a motion of more samples or poses than N (default 1000000: about 20 s "
                             "of analysis)")


def parse_motion(spec: str, arm: Arm, samples: int | None = None, *, max_samples: int | None = None) -> Motion:
    """A :class:`~twolink_pin.analysis.motions.Motion` from a ``--motion`` spec (see :data:`MOTION_HELP`);
    at most ``max_samples`` samples or poses (default
    :data:`~twolink_pin.analysis.motions.MAX_SAMPLES`), checked before anything is allocated."""
    from ..analysis import motions

    limit = motions.MAX_SAMPLES if max_samples is None else max_samples

    kind, _, rest = spec.partition(":")
    nv = arm.nv
    if kind == "quintic":
        fields = rest.split(":")
        if len(fields) != 3:
            raise ParameterError(f"--motion {spec!r}: expected quintic:FROM:TO:DURATION", name="--motion", value=spec)
        return motions.quintic(vector(fields[0], "--motion FROM", nv), vector(fields[1], "--motion TO", nv),
                               number(fields[2], "--motion DURATION"), samples=samples or 401, max_samples=limit)
    if kind in ("sine", "sinusoid"):
        fields = rest.split(":")
        if len(fields) != 4:
            raise ParameterError(f"--motion {spec!r}: expected sine:CENTRE:AMPLITUDE:FREQ_HZ:DURATION",
                                 name="--motion", value=spec)
        return motions.sinusoid(vector(fields[0], "--motion CENTRE", nv), vector(fields[1], "--motion AMPLITUDE", nv),
                                vector(fields[2], "--motion FREQ_HZ", nv), number(fields[3], "--motion DURATION"),
                                samples=samples, max_samples=limit)
    if kind == "poses":
        items = [p for p in rest.split(",") if p.strip()]
        box, counts = [], []
        for item in items:
            f = item.split(":")
            if len(f) != 3:
                raise ParameterError(f"--motion {spec!r}: expected poses:LO:HI:N per joint, got {item!r}",
                                     name="--motion", value=spec)
            box.append((number(f[0], "--motion LO"), number(f[1], "--motion HI")))
            try:
                counts.append(int(f[2]))
            except ValueError as err:
                raise ParameterError(f"--motion {spec!r}: N must be an integer, got {f[2]!r}", name="--motion",
                                     value=spec) from err
        if len(box) == 1:
            box, counts = box * nv, counts * nv
        if len(box) != nv:
            raise StateError(f"--motion {spec!r}: the motion has {len(box)} joint(s) but the arm {arm.source} has "
                             f"{nv} ({', '.join(arm.joint_names)})", name="--motion", value=spec)
        return motions.pose_grid(box, counts, max_samples=limit)
    if kind in ("file", "run"):
        from ..simulation.trajectory import Trajectory

        return motions.from_trajectory(Trajectory.load(rest, arm))
    raise ParameterError(f"--motion {spec!r}: unknown kind {kind!r}; expected quintic, sine, poses or file",
                         name="--motion", value=spec)


def add_common(parser: argparse.ArgumentParser, plot: bool = True) -> None:
    """SOURCE, the arm overrides, ``--json OUT`` and (optionally) ``--plot OUT.png``."""
    add_source(parser)
    add_arm_arguments(parser)
    parser.add_argument("--json", metavar="OUT.json", default=None, help="also write the results as JSON")
    if plot:
        parser.add_argument("--plot", metavar="OUT.png", default=None, help="also draw a figure")


def load(args: argparse.Namespace) -> Arm:
    """The arm of SOURCE and the overrides, once every output asked for (``--json``,
    ``--plot``, ``--html``) is known to be writable (before any work)."""
    check_output_folders(*(getattr(args, name, None) for name in ("json", "plot", "html")))
    return load_arm(resolve_source(args.source), **arm_overrides(args))


def check_output_folders(*paths: str | os.PathLike | None) -> None:
    """Refuse, before any work, an output (``--json``, ``--plot``) whose folder does not
    exist or whose name no file can have (:func:`~._common.output_path`); ``None`` (not asked for) is skipped."""
    for given in paths:
        if given is not None:
            output_path(given, "output")


def write_json(path: str | os.PathLike, data: dict) -> Path:
    """Write ``data`` as JSON through a temporary file and a rename.

    Raises:
        OutputPathError: the folder of ``path`` does not exist (it is not created: a
            mistyped folder should not appear), or the name is not one a file can have.
    """
    check_output_folders(path)
    return write_text(path, json.dumps(json_compatible(data), indent=2, allow_nan=False) + "\n")


def arm_header(arm: Arm) -> list[str]:
    k = ", ".join(f"{x:g}" for x in arm.stiffness)
    q0 = ", ".join(f"{x:.4g}" for x in arm.rest_angles)
    return [f"arm      {arm.source}  ({arm.nv} joints: {', '.join(arm.joint_names)})",
            f"inertia  {arm.inertials()}",
            f"springs  k = ({k}) N m/rad, rest angles q0 = ({q0}) rad; gravity {arm.gravity:g} m/s^2"]


def fmt_vec(x: Any, spec: str = ".4g") -> str:
    """``(a, b, ...)`` with rounding noise (``|x| < 1e-12``) shown as 0."""
    return "(" + ", ".join(format(0.0 if abs(float(v)) < 1e-12 else float(v), spec) for v in np.atleast_1d(x)) + ")"
