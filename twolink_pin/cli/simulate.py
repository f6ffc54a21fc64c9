"""``twolink simulate SOURCE --out run.npz|run.csv``: integrate one motion and save it."""

from __future__ import annotations

import argparse
import math
import warnings

import numpy as np

from ..errors import StateError
from ..simulation.motion import MATLAB_ODE45, METHODS, simulate
from ..urdf_io.loading import load_arm
from ._common import _number, add_arm_arguments, add_source, arm_overrides, parse_vector, resolve_source, run_output

PAPER_Q0 = (math.pi / 3.0, math.pi / 4.0)  # [rad], the paper's Section 5 initial angles
PAPER_T_FINAL = 10.0  # [s]
PAPER_SAMPLES = 921


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "simulate",
        help="integrate a motion from an initial state, print its summary and save it",
        description=(
            "Simulate SOURCE from (q0, v0) and save the "
            "run as .npz, .csv or .mcap (a ROS 2 bag). Defaults: the paper's run (q0 = pi/3, pi/4 for a two-joint arm, "
            "else zeros; v0 = 0; 10 s; 921 samples)."
        ),
    )
    add_source(parser)
    parser.add_argument("--q0", default=None, metavar="Q1,Q2,...", help="initial angles [rad], comma separated")
    parser.add_argument("--v0", default=None, metavar="V1,V2,...", help="initial velocities [rad/s]")
    parser.add_argument("--t-final", default=str(PAPER_T_FINAL), metavar="T", help="end time [s] (default 10)")
    parser.add_argument("--samples", default=None, metavar="N",
                        help="evenly spaced samples from 0 to T inclusive (default 921; with matlab-ode45, "
                             "ode45's own output points: 1 + 4 x steps)")
    add_arm_arguments(parser)
    parser.add_argument("--method", default="DOP853", metavar="METHOD",
                        help=f"SciPy integrator ({', '.join(METHODS)}; default DOP853) or {MATLAB_ODE45} "
                             "(MATLAB's ode45 step for step)")
    parser.add_argument("--rtol", default=None, metavar="R",
                        help=f"relative tolerance (default 1e-10; {MATLAB_ODE45}: MATLAB's 1e-3)")
    parser.add_argument("--atol", default=None, metavar="A",
                        help=f"absolute tolerance (default 1e-12; {MATLAB_ODE45}: MATLAB's 1e-6)")
    parser.add_argument("--out", required=True, metavar="FILE", help="output file, .npz, .csv or .mcap (a ROS 2 bag)")
    parser.set_defaults(handler=run)


def _state(text: str | None, what: str, nv: int, default: np.ndarray) -> np.ndarray:
    if text is None:
        return default
    values = parse_vector(text, what)
    if len(values) != nv:
        raise StateError(f"{what} needs {nv} comma-separated values (one per joint), got {len(values)}", name=what)
    return np.array(values)


def run(args: argparse.Namespace) -> int:
    """Integrate one motion, save it to --out and print its summary; exit status 1 if the integrator gave up, else 0."""
    out = run_output(args.out)
    t_final = _number(args.t_final, "--t-final")
    samples: int | None = None if args.method == MATLAB_ODE45 else PAPER_SAMPLES
    if args.samples is not None:
        try:
            samples = int(args.samples)
        except ValueError as err:
            raise StateError(f"--samples: {args.samples!r} is not an integer", name="--samples") from err
    rtol = None if args.rtol is None else _number(args.rtol, "--rtol")
    atol = None if args.atol is None else _number(args.atol, "--atol")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        arm = load_arm(resolve_source(args.source), **arm_overrides(args))
    q0_default = np.array(PAPER_Q0) if arm.nv == 2 else np.zeros(arm.nv)
    q0 = _state(args.q0, "--q0", arm.nv, q0_default)
    v0 = _state(args.v0, "--v0", arm.nv, np.zeros(arm.nv))
    trajectory = simulate(arm, q0, v0, t_final, samples=samples, method=args.method, rtol=rtol, atol=atol)
    print(trajectory.summary())
    trajectory.save(out)
    print(f"saved {out}")
    for w in caught:
        print(f"warning: {w.message}")
    return 0 if trajectory.success else 1
