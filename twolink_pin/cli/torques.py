"""``twolink torques SOURCE --motion ...``: motor torque, RMS and work along a prescribed motion."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import TYPE_CHECKING

from ..model.arm import Arm
from ._analysis import (
    add_common,
    add_motion_arguments,
    arm_header,
    check_output_folders,
    load,
    parse_motion,
    report_warnings,
    write_json,
)

if TYPE_CHECKING:  # the analysis package is imported when the subcommand runs
    from ..analysis.torques import TorqueProfile


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``torques`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "torques",
        help="motor torques (inverse dynamics) along a prescribed motion, with and without the springs",
        description=(
            "Inverse dynamics (RNEA + springs + damping) along a prescribed motion: per joint the peak and "
            "RMS motor torque and the mechanical work the motor does (net, positive, absolute), with the "
            "arm's springs and without any."
        ),
    )
    add_common(parser)
    add_motion_arguments(parser)
    parser.set_defaults(handler=run)


def profile_table(arm: Arm, profiles: Sequence[TorqueProfile]) -> list[str]:
    """Rows: one per (profile, joint) with peak, RMS and work."""
    header = (f"{'springs':<16} {'joint':<20} {'peak [N m]':>11} {'RMS [N m]':>10} {'net work [J]':>13} "
              f"{'positive work [J]':>18} {'|work| [J]':>11}")
    lines = [header, "-" * len(header)]
    for p in profiles:
        for i, name in enumerate(arm.joint_names):
            lines.append(f"{p.label:<16} {name:<20} {p.peak[i]:>11.5g} {p.rms[i]:>10.5g} {p.net_work[i]:>13.5g} "
                         f"{p.positive_work[i]:>18.5g} {p.absolute_work[i]:>11.5g}")
        lines.append(f"{p.label:<16} {'(all joints)':<20} {'':>11} {p.rms_total:>10.5g} {p.net_work.sum():>13.5g} "
                     f"{p.positive_work.sum():>18.5g} {p.absolute_work.sum():>11.5g}")
    return lines


@report_warnings
def run(args: argparse.Namespace) -> int:
    """Print the motor torque statistics with and without springs (--plot, --json also write them); exit status 0."""
    from ..analysis import compare_torques

    check_output_folders(args.json, args.plot)
    arm = load(args)
    motion = parse_motion(args.motion, arm, args.samples, max_samples=args.max_samples)
    comp = compare_torques(arm, motion)
    lines = arm_header(arm)
    lines.append(f"motion   {motion.description} ({len(motion)} samples)")
    lines += profile_table(arm, [comp.with_springs, comp.without_springs])
    saving = comp.rms_saving
    lines.append("RMS saving of the springs: " + ", ".join(f"{n} {100 * s:+.1f} %" for n, s in
                                                           zip(arm.joint_names, saving)))
    if not motion.timed:
        lines.append("(poses held at rest: no motion, so no work)")
    print("\n".join(lines))
    if args.plot:
        from ..analysis.plots import plot_torques

        plot_torques([comp.without_springs, comp.with_springs], args.plot, arm.joint_names,
                     f"Motor torque of {arm.source}")
        print(f"wrote {args.plot}")
    if args.json:
        write_json(args.json, {"source": arm.source, "joint_names": list(arm.joint_names),
                               "stiffness": arm.stiffness, "rest_angles": arm.rest_angles,
                               "motion": motion.description, "t": motion.t, "q": motion.q,
                               **comp.to_dict(samples=True)})
        print(f"wrote {args.json}")
    return 0
