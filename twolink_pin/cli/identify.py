"""``twolink identify SOURCE LOG --out identified.urdf``: identify springs, damping and
base inertial parameters from a recorded motion, validate on a held-out part, write the URDF."""

from __future__ import annotations

import argparse
import warnings

from .._atomic import atomic_write
from ..checks import integer, nonnegative, positive
from ..errors import ExcitationWarning, IdentificationError, ParameterError, URDFError, URDFWarning
from ..identify import Recording, identify
from ..identify.recording import MAX_SAMPLES, MIN_SAMPLES
from ..identify.validation import DEFAULT_TOLERANCE, validate
from ..simulation.rosbag_io import TOPIC
from ..urdf_io.loading import DEFAULT_GRAVITY, load_arm
from ._common import _number, add_arm_arguments, add_source, arm_overrides, output_path, resolve_source


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``identify`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "identify",
        help="identify springs, rest angles, damping, friction and base inertial parameters from a recorded motion",
        description=(
            "Least squares on Pinocchio's joint-torque regressor plus spring, damping and friction columns, reduced "
            "to the base parameters. SOURCE gives the arm's structure "
            "and the values kept where the motion excites nothing. LOG is a .npz/.csv/.mcap written by 'twolink "
            "simulate', a CSV with columns 't [s]', 'q[JOINT] [rad]' and optionally 'tau[JOINT] [N m]', or a robot's "
            "ROS 2 bag (a rosbag2 folder or a .mcap file) of sensor_msgs/msg/JointState on --topic: joints matched by "
            "name, position as the angles, effort as the motor torques, irregular samples resampled to the median "
            "period. A free motion fixes the parameters only up to a common factor: give one --known quantity that "
            "fixes it (a spring "
            "stiffness, a damping, a first moment such as mx2) or --inertia source."),
    )
    add_source(parser)
    parser.add_argument("log", metavar="LOG", help="recorded motion: .npz, .csv, .mcap or a rosbag2 folder")
    parser.add_argument("--topic", default=TOPIC, metavar="TOPIC",
                        help=f"the JointState topic of a ROS 2 bag (default {TOPIC})")
    parser.add_argument("--free", action="store_true", help="the motion had no motor torque (ignore any tau columns)")
    parser.add_argument("--known", action="append", default=[], metavar="NAME=VALUE",
                        help="a known parameter [SI]: KIND[JOINT] or KIND<n> with KIND m, mx, my, mz, Ixx ... Izz, k, "
                             "kq0, d, fc (e.g. mx2=0.5, k1=40); repeatable")
    parser.add_argument("--inertia", choices=("identify", "source"), default="identify",
                        help="identify the base inertial parameters (default) or take SOURCE's inertias as known")
    parser.add_argument("--friction", action="store_true", help="also identify Coulomb friction per joint")
    parser.add_argument("--derivatives", choices=("filter", "recorded"), default="filter",
                        help="velocities and accelerations from a Savitzky-Golay filter of the angles (default) or "
                             "the log's recorded ones (simulated logs)")
    parser.add_argument("--cutoff", default="15", metavar="HZ", help="the filter's -3 dB cut-off [Hz] (default 15)")
    parser.add_argument("--noise", default=None, metavar="SIGMA",
                        help="add white noise of SIGMA rad to the angles first (to study a simulated log)")
    parser.add_argument("--seed", type=int, default=0, help="seed of --noise (default 0)")
    parser.add_argument("--holdout", default="0.3", metavar="F",
                        help="fraction of the log's end held out for validation (default 0.3; 0 for none)")
    parser.add_argument("--tolerance", default=str(DEFAULT_TOLERANCE), metavar="RAD",
                        help=f"angle error that ends the validation horizon [rad] (default {DEFAULT_TOLERANCE})")
    parser.add_argument("--no-lyapunov", action="store_true", help="skip the Lyapunov bound of the validation")
    parser.add_argument("--max-samples", type=int, default=MAX_SAMPLES, metavar="N",
                        help=f"refuse a log of more samples than N (default {MAX_SAMPLES}: about 30 s and 0.5 GB)")
    add_arm_arguments(parser)
    parser.add_argument("--out", required=True, metavar="FILE", help="output URDF with the identified values")
    parser.set_defaults(handler=run)


def _known(items: list[str]) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ParameterError(f"--known {item!r}: expected NAME=VALUE", name="--known", value=item)
        if name in out:
            raise ParameterError(f"--known {name} is given twice ({out[name]:g} and {value}); give it once",
                                 name="--known", value=item)
        out[name] = _number(value, f"--known {name}")
    return out


def _holdout(text: str) -> float:
    """``--holdout F``: a fraction in [0, 1); 0 for none."""
    fraction = nonnegative(_number(text, "--holdout"), "--holdout", error=ParameterError)
    if fraction >= 1.0:
        raise ParameterError(f"--holdout must be a fraction of the log in [0, 1) (0 for none), got {text}",
                             name="--holdout", value=text)
    return fraction


def run(args: argparse.Namespace) -> int:
    """Identify, print the table (and the validation), write --out; exit status 0, or 1
    (one error line, no URDF) when the identification is not physical."""
    out = output_path(args.out, "--out", (".urdf",))
    holdout = _holdout(args.holdout)
    cutoff = positive(_number(args.cutoff, "--cutoff"), "--cutoff", "Hz", error=ParameterError)
    tolerance = positive(_number(args.tolerance, "--tolerance"), "--tolerance", "rad", error=ParameterError)
    noise = None if args.noise is None else positive(_number(args.noise, "--noise"), "--noise", "rad",
                                                     error=ParameterError)
    known = _known(args.known)
    max_samples = integer(args.max_samples, "--max-samples", minimum=MIN_SAMPLES, error=ParameterError)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        arm = load_arm(resolve_source(args.source), **arm_overrides(args))
        recording = Recording.load(args.log, topic=args.topic, joints=arm.joint_names, max_samples=max_samples)
        reference = None
        if recording.v is not None:  # a simulated log: its metadata names the arm that made it
            from ..simulation.trajectory import Trajectory

            reference = Trajectory.load(args.log).arm()
        if noise is not None:
            recording = recording.with_noise(noise, args.seed)
        estimation, held_out = recording.split(holdout) if holdout > 0 else (recording, None)
        result = identify(arm, estimation, free=True if args.free else None, known=known,
                          inertia=args.inertia, friction=args.friction, derivatives=args.derivatives,
                          cutoff_hz=cutoff, max_samples=max_samples)
        print(result.table(reference=reference))
        result.springs()  # refuses a result that is not physical (IdentificationError: one line, exit 1)
        with_inertia = True
        try:
            identified = result.arm()
        except (IdentificationError, URDFError) as err:
            warnings.warn(f"{err}; the URDF keeps SOURCE's inertias", ExcitationWarning, stacklevel=1)
            with_inertia = False
            identified = result.arm(inertia=False)
        if held_out is not None:
            if args.derivatives == "filter":
                held_out = held_out.without_derivatives()
            check = validate(identified, held_out, tolerance=tolerance, lyapunov=not args.no_lyapunov,
                             cutoff_hz=cutoff)
            print()
            print(check.describe())
        atomic_write(out, lambda fh: fh.write(result.urdf(inertia=with_inertia)), binary=False)
        print(f"\nsaved {out} (springs as <gazebo> springStiffness/springReference, damping in <dynamics>)")
        if arm.gravity != DEFAULT_GRAVITY:  # a URDF carries no gravity: loading it gives the default
            warnings.warn(f"{out} carries no gravity: it loads with {DEFAULT_GRAVITY:g} m/s^2, not the "
                          f"{arm.gravity:g} m/s^2 it was identified under; load it with --gravity {arm.gravity:g} "
                          f"(load_arm(..., gravity={arm.gravity:g}))", URDFWarning, stacklevel=1)
    for message in dict.fromkeys(str(w.message) for w in caught):  # each once
        print(f"warning: {message}")
    return 0
