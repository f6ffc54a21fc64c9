"""``twolink design-springs SOURCE --motion ...``: the springs that minimise the RMS motor torque."""

from __future__ import annotations

import argparse

from ._analysis import (
    add_common,
    add_motion_arguments,
    arm_header,
    check_output_folders,
    intervals,
    load,
    parse_motion,
    report_warnings,
    write_json,
)
from .torques import profile_table


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``design-springs`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "design-springs",
        help="choose spring stiffness and rest angles that minimise the RMS motor torque over a motion",
        description=(
            "Bounded linear least squares: the motor torque is linear in (k, k q0), so the stiffness "
            "k >= 0 and rest angle q0 of every joint's spring that minimise the mean-square motor torque "
            "over the motion (or poses to hold) are found exactly. Compared with no springs, the paper's "
            "springs (k = 40, 15 N m/rad, q0 = pi/2, 0; two-joint arms) and the arm's own springs."
        ),
    )
    add_common(parser)
    add_motion_arguments(parser)
    parser.add_argument("--k-bounds", default="0:", metavar="LO:HI[,LO:HI...]",
                        help="stiffness bounds [N m/rad], one per joint or one for all; empty HI = unbounded "
                             "(default 0:)")
    parser.add_argument("--q0-bounds", default="-2*pi:2*pi", metavar="LO:HI[,LO:HI...]",
                        help="rest-angle bounds [rad] (default -2*pi:2*pi)")
    parser.set_defaults(handler=run)


@report_warnings
def run(args: argparse.Namespace) -> int:
    """Print the optimal springs and the torques they save (--plot, --json also write them); exit status 0."""
    from ..analysis import design_springs
    from ..reproduce.shipped import PAPER_SPRINGS

    check_output_folders(args.json, args.plot)
    arm = load(args)
    motion = parse_motion(args.motion, arm, args.samples, max_samples=args.max_samples)
    design = design_springs(arm, motion, stiffness_bounds=intervals(args.k_bounds, "--k-bounds", arm.nv),
                            rest_angle_bounds=intervals(args.q0_bounds, "--q0-bounds", arm.nv),
                            references={"paper springs": PAPER_SPRINGS} if arm.nv == 2 else None)
    lines = arm_header(arm)
    lines.append(f"motion   {motion.description} ({len(motion)} samples)")
    header = (f"{'joint':<20} {'k [N m/rad]':>12} {'q0 [rad]':>10} {'q0 [deg]':>9}  {'k bounds':<18} "
              f"{'q0 bounds':<20} active")
    lines += ["", "optimal springs", header, "-" * len(header)]
    for i, name in enumerate(arm.joint_names):
        s = design.springs[i]
        kb, qb = design.stiffness_bounds[i], design.rest_angle_bounds[i]
        rest = 0.0 if abs(s.rest_angle) < 1e-12 else s.rest_angle
        q0 = f"{rest:>10.5g} {rest * 57.29577951308232:>9.2f}" if s.stiffness > 0 else f"{'(none)':>10} {'':>9}"
        k_text = f"[{kb[0]:g}, {kb[1]:g}]"
        q_text = f"[{qb[0]:.4g}, {qb[1]:.4g}]"
        lines.append(f"{name:<20} {s.stiffness:>12.5g} {q0}  {k_text:<18} {q_text:<20} "
                     + (", ".join(design.at_bound[i]) or "-"))
    lines.append("")
    profiles = list(design.references.values()) + [design.optimal]
    lines += profile_table(arm, profiles)
    lines.append("")
    for label in design.references:
        per = ", ".join(f"{n} {100 * x:+.1f} %" for n, x in zip(arm.joint_names, design.saving_per_joint(label)))
        lines.append(f"RMS torque saved vs {label}: {100 * design.saving(label):.1f} % overall ({per})")
    print("\n".join(lines))
    if args.plot:
        from ..analysis.plots import plot_torques

        plot_torques(profiles, args.plot, arm.joint_names, f"Spring design for {arm.source}")
        print(f"wrote {args.plot}")
    if args.json:
        write_json(args.json, {"source": arm.source, "joint_names": list(arm.joint_names), **design.to_dict()})
        print(f"wrote {args.json}")
    return 0
