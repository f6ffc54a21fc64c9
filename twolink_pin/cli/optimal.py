"""``twolink optimal SOURCE --task move:Q_START:Q_END:T|swing-up:T``: minimum-effort motions with Crocoddyl."""

from __future__ import annotations

import argparse
import dataclasses

from ..checks import json_compatible
from ..errors import ParameterError
from ._analysis import add_common, arm_header, load, report_warnings, vector, write_json
from ._common import parse_vector, run_output


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``optimal`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "optimal",
        help="minimum-effort motions with the springs in the model (Crocoddyl FDDP), compared across spring sets",
        description=(
            "Solve a minimum-effort task on SOURCE with Crocoddyl's FDDP (BoxFDDP with --torque-limit), its "
            "springs and dampers in the dynamics, once per spring set: none, the paper's (k = 40, 15 N m/rad, "
            "q0 = pi/2, 0), the ones design-springs recommends for the task's quintic reference, the arm's own "
            "('arm'), and with --codesign the result of alternating motion and spring optimisation. Prints the "
            "comparison (effort = integral of |tau|^2 dt, RMS and peak torque, motor energy, goal error, solver "
            "iterations and time), each replayed on the arm by the accurate integrator with the solver's own "
            "feedback gains (u = u_k - K_k (x - x_k) at each knot) and open loop, and saves the least-effort "
            "solved motion's feedback replay, its knots and gains, for 'twolink view'. A solve is 'solved' when "
            "FDDP converged and both its final state and its feedback replay end within --goal-tolerance of "
            "the goal. Needs the optional extra: pip install 'twolink-pin[optimal]'."
        ),
        epilog=("exit status: 0 when every solve is solved; 1 when one is not (still printed and saved: the last "
                "line names it and says why: not converged, or missed the goal by how much) or on bad input "
                "(the error is the last line); 2 for a usage error."),
    )
    add_common(parser)
    parser.add_argument("--task", required=True, metavar="TASK",
                        help="move:Q_START:Q_END:T (rest to rest, angles comma separated [rad], pi allowed) or "
                             "swing-up:T (hanging q1 = -pi/2 to upright q1 = pi/2)")
    parser.add_argument("--springs", default="none,paper,designed", metavar="SET[,SET...]",
                        help="spring sets to compare: none, paper (k = 40, 15 N m/rad, q0 = pi/2, 0; two joints), "
                             "designed, arm (default none,paper,designed)")
    parser.add_argument("--codesign", action="store_true", help="also co-design springs and motion")
    parser.add_argument("--knots", type=int, default=None, metavar="N", help="RK4 steps (default 50 per second)")
    parser.add_argument("--max-iterations", type=int, default=200, metavar="N", help="FDDP iterations (default 200)")
    parser.add_argument("--max-knot-iterations", type=int, default=None, metavar="N",
                        help="refuse a solve of more knots x (iterations + 30 for the replay) than N, checked with "
                             "its memory before any solve (default 200000)")
    parser.add_argument("--torque-limit", default=None, metavar="TAU[,TAU...]",
                        help="per-joint torque limit [N m] (BoxFDDP)")
    parser.add_argument("--goal-tolerance", default=None, metavar="RAD[,RAD_PER_S]",
                        help="the largest joint error, angle [rad] and velocity [rad/s], a solve may end with and be "
                             "solved (default 2e-3,1e-2; one number for both)")
    parser.add_argument("--out", required=True, metavar="FILE",
                        help="the least-effort motion, .npz, .csv or .mcap (a ROS 2 bag)")
    parser.set_defaults(handler=run)


@report_warnings
def run(args: argparse.Namespace) -> int:
    """Solve, print the comparison, save the best motion; exit 1 if one is not solved (the last line says why)."""
    import sys

    from ..control.optimal import compare_springs, comparison_figure, parse_task, require_crocoddyl
    from ..control.optimal.solve import MAX_KNOT_ITERATIONS
    from ..control.optimal.study import SPRING_NAMES
    from ..reproduce.shipped import PAPER_SPRINGS

    out = run_output(args.out)
    require_crocoddyl()
    arm = load(args)
    task = parse_task(args.task, arm.nv)
    choices = [c.strip() for c in args.springs.split(",") if c.strip()]
    if not choices:
        raise ParameterError(f"--springs {args.springs!r}: expected one or more of {', '.join(SPRING_NAMES)}",
                             name="--springs", value=args.springs)
    limit = None if args.torque_limit is None else vector(args.torque_limit, "--torque-limit", arm.nv)
    tolerance = None if args.goal_tolerance is None else parse_vector(args.goal_tolerance, "--goal-tolerance")
    comparison = compare_springs(arm, task, choices=choices, named={"paper": PAPER_SPRINGS},
                                 codesign=args.codesign, torque_limit=limit,
                                 knots=args.knots, max_iterations=args.max_iterations, goal_tolerance=tolerance,
                                 max_knot_iterations=args.max_knot_iterations or MAX_KNOT_ITERATIONS,
                                 progress=lambda message: print(message, file=sys.stderr))
    lines = arm_header(arm)
    first = comparison.rows[0].result
    tol = first.tolerance
    lines += [f"task     {task.description}; {first.u.shape[0]} RK4 knots of {first.dt:g} s; "
              + ("FDDP" if limit is None else f"BoxFDDP, torque limit {limit.tolist()} N m")
              + f"; goal tolerance {tol[0]:g} rad, {tol[1]:g} rad/s", "",
              comparison.table(), ""]
    labels = [r.label for r in comparison.rows]
    references = [x for x in ("none", "paper") if x in labels] or labels[:1]
    for r in comparison.rows:
        against = [f"{100 * comparison.saving(r.label, ref):.1f} % against '{ref}'" for ref in references
                   if ref != r.label]
        if r.label != references[0] and against:
            lines.append(f"effort saved by '{r.label}': " + ", ".join(against))
    if comparison.co_design is not None:
        lines += ["", f"co-design ({comparison.co_design.stopped})", comparison.co_design.table()]
    lines.append(f"\nsolved in {comparison.seconds:.2f} s in all")
    print("\n".join(lines))
    solved = [r for r in comparison.rows if r.status == "solved"]
    best = min(solved or comparison.rows, key=lambda r: r.result.effort)
    trajectory = best.run
    m = best.result
    saved = {**best.to_dict(), "knot_times": m.t, "knot_states": m.x, "knot_torques": m.u, "gains": m.gains,
             "feedback_law": "u = knot_torques[k] - gains[k] @ (x - knot_states[k]) held over [t_k, t_k+1), "
                             "x = (q, v) at t_k"}
    meta = dataclasses.replace(trajectory.metadata,
                               extra={**trajectory.metadata.extra, "optimal": json_compatible(saved)})
    dataclasses.replace(trajectory, metadata=meta).save(out)
    print(f"saved {out}: the '{best.label}' motion ({best.status}) replayed with the solver's feedback gains "
          f"(replay it with: twolink view {out})")
    if args.plot:
        comparison_figure([comparison], args.plot)
        print(f"wrote {args.plot}")
    if args.json:
        write_json(args.json, {"source": arm.source, **comparison.to_dict()})
        print(f"wrote {args.json}")
    failed = [r for r in comparison.rows if r.status != "solved"]
    if failed:
        sys.stdout.flush()
        stuck = any(r.status == "not converged" for r in failed)
        hint = " (more --max-iterations may let it converge)" if stuck else ""
        print("twolink optimal: not solved: " + "; ".join(f"'{r.label}' {r.status}: {r.reason}" for r in failed)
              + hint, file=sys.stderr)
        return 1
    return 0
