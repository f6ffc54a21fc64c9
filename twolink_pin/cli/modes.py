"""``twolink modes SOURCE``: natural frequencies, damping ratios, mode shapes and RK4 step advice."""

from __future__ import annotations

import argparse

import numpy as np

from ..model.arm import Arm
from ._analysis import (
    add_common,
    arm_header,
    fmt_vec,
    load,
    number,
    report_warnings,
    vector,
    write_json,
)
from ._common import stop_on_signals


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``modes`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "modes",
        help="natural frequencies, damping ratios and mode shapes about a rest pose; RK4 time-step advice",
        description=(
            "Linearise the arm about a rest pose (from Pinocchio's ABA derivatives, springs and damping "
            "included) and print its modes: H phi = w^2 M phi with H = dG/dq + K, damping from the exact "
            "eigenvalues of the state matrix. Without --at, every stable equilibrium in the -pi:pi box is "
            "analysed (or the lowest-energy equilibrium when none is stable). Also prints the largest stable "
            "fixed RK4 step and the step for --accuracy."
        ),
    )
    add_common(parser)
    parser.add_argument("--at", default=None, metavar="Q1,Q2,...",
                        help="rest pose [rad] (held by a constant torque when it is not an equilibrium)")
    parser.add_argument("--accuracy", default="1e-3", metavar="EPS",
                        help="relative error per period for the advised RK4 step (default 1e-3)")
    parser.add_argument("--view", action="store_true",
                        help="animate each mode shape in meshcat (embedded server on 127.0.0.1; waits for a browser)")
    parser.add_argument("--html", metavar="OUT.html", default=None,
                        help="write the mode animation as one self-contained offline HTML page")
    parser.add_argument("--amplitude", default="0.3", metavar="RAD",
                        help="largest joint excursion of the animation [rad] (default 0.3)")
    parser.add_argument("--no-wait", action="store_true", help="with --view: play without waiting for a browser")
    parser.add_argument("--timeout", type=float, default=120.0, metavar="S",
                        help="with --view: seconds to wait for a browser (default 120)")
    parser.add_argument("--exit", action="store_true",
                        help="with --view: exit after playing instead of keeping the embedded server up")
    parser.set_defaults(handler=run)


def _poses(arm: Arm, at: str | None) -> tuple[list[np.ndarray], list[str]]:
    from ..analysis import find_equilibria

    if at is not None:
        return [vector(at, "--at", arm.nv)], ["given pose"]
    found = find_equilibria(arm)
    stable = [e for e in found if e.stable]
    if stable:
        return [e.q for e in stable], ["stable equilibrium"] * len(stable)
    if found:
        return [found[0].q], [f"lowest-energy equilibrium ({found[0].kind}; none in -pi:pi is stable)"]
    return [arm.rest_angles.copy()], ["the springs' rest angles, held (no equilibrium in -pi:pi)"]


@report_warnings
def run(args: argparse.Namespace) -> int:
    """Print the modes and RK4 step advice per pose (--plot, --json write them; --view, --html show them); exit 0."""
    from ..analysis import modal_analysis
    from ..simulation.time_step import time_step_advice

    arm = load(args)
    accuracy = number(args.accuracy, "--accuracy")
    amplitude = number(args.amplitude, "--amplitude")
    poses, why = _poses(arm, args.at)
    lines = arm_header(arm)
    results = []
    for q, reason in zip(poses, why):
        ma = modal_analysis(arm, q)
        advice = time_step_advice(arm, q, accuracy)
        results.append((ma, advice, reason))
        held = "" if not np.any(np.abs(ma.tau) > 1e-9) else f", held by tau = {fmt_vec(ma.tau)} N m"
        lines.append("")
        verdict = ("UNSTABLE" if not ma.stable else
                   "marginally stable (neutral modes)" if any(m.kind == "neutral" for m in ma.modes) else "stable")
        lines.append(f"about q = {fmt_vec(q, '+.6f')} rad ({reason}{held}): {verdict}")
        header = (f"{'mode':>4}  {'kind':<11} {'f_n [Hz]':>10} {'omega_n [rad/s]':>15} {'zeta':>9} "
                  f"{'f_d [Hz]':>10} {'growth [1/s]':>12}  {'shape [rad]':<30}")
        lines += [header, "-" * len(header)]
        for k, m in enumerate(ma.modes):
            lines.append(f"{k + 1:>4}  {m.kind:<11} {m.frequency_hz:>10.5g} {2 * np.pi * m.frequency_hz:>15.5g} "
                         f"{m.damping_ratio:>9.3g} {m.damped_frequency_hz:>10.5g} {m.growth_rate:>12.5g}  "
                         f"{fmt_vec(m.shape, '+.4f'):<30}")
        lines.append(f"RK4 fixed step: stable up to {advice.max_stable_step:.4g} s; "
                     f"{advice.accurate_step:.4g} s for {accuracy:g} relative error per period "
                     f"(fastest |lambda| / 2 pi = {advice.fastest_frequency_hz:.4g} Hz)")
    print("\n".join(lines))
    first = results[0][0]
    if args.plot:
        from ..analysis.plots import plot_modes

        plot_modes(arm, first, args.plot)
        print(f"wrote {args.plot}")
    if args.json:
        write_json(args.json, {
            "source": arm.source, "joint_names": list(arm.joint_names), "stiffness": arm.stiffness,
            "rest_angles": arm.rest_angles, "damping": arm.damping,
            "poses": [dict(ma.to_dict(), reason=reason, time_step=adv.to_dict()) for ma, adv, reason in results],
        })
        print(f"wrote {args.json}")
    if args.view or args.html:
        from ..analysis.mode_animation import mode_trajectory

        trajectory = mode_trajectory(arm, first, amplitude=amplitude)
        from twolink_pin.viz import export_html, play
        from twolink_pin.viz.live import serve_until_interrupted

        if args.html:
            size = export_html(arm, trajectory, args.html)
            print(f"wrote {args.html}: {size / 1e6:.2f} MB, {len(first.modes)} modes one after the other "
                  f"(each shown at a 2 s display period; true frequencies above)")
        if args.view:
            print("playing each mode shape in turn (2 s per cycle, 3 cycles each; true frequencies above)", flush=True)
            with stop_on_signals():
                viewer = play(arm, trajectory, loop=False, wait=not args.no_wait, timeout=args.timeout)
                try:
                    serve_until_interrupted(viewer, exit_now=args.exit)
                finally:
                    viewer.close()
    return 0
