"""``twolink control SOURCE --controller pd|computed-torque|lqr --out run.npz``: a closed-loop run."""

from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np

from ..errors import StateError
from ._analysis import add_common, arm_header, fmt_vec, load, number, parse_motion, report_warnings, vector, write_json
from ._common import run_output

CONTROLLERS = ("pd", "computed-torque", "lqr")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``control`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "control",
        help="run the arm under a controller (PD with compensation, computed torque, LQR) and report its cost",
        description=(
            "Simulate SOURCE under joint PD with gravity and spring compensation, computed torque along a "
            "reference motion, or LQR about a held pose, with optional per-joint torque limits; print the "
            "tracking error, peak and RMS torque and motor energy per joint, and save the run (.npz, .csv or .mcap) "
            "for 'twolink view'. Defaults: q_ref upright (pi/2, 0) for a two-joint arm (else zeros), start "
            "0.2 rad below it on every joint, 5 s."
        ),
    )
    add_common(parser, plot=False)
    parser.add_argument("--controller", required=True, choices=CONTROLLERS)
    parser.add_argument("--q-ref", default=None, metavar="Q1,Q2,...", help="pose to hold [rad] (pd, lqr)")
    parser.add_argument("--q0", default=None, metavar="Q1,Q2,...", help="initial angles [rad]")
    parser.add_argument("--v0", default=None, metavar="V1,V2,...", help="initial velocities [rad/s] (default 0)")
    parser.add_argument("--t-final", default="5", metavar="T", help="duration [s] (default 5)")
    parser.add_argument("--samples", type=int, default=501, metavar="N", help="samples saved (default 501)")
    parser.add_argument("--kp", default=None, metavar="K[,K...]",
                        help="position gain: pd [N m/rad] (default 100), computed-torque [1/s^2] (default 100)")
    parser.add_argument("--kd", default=None, metavar="K[,K...]",
                        help="velocity gain: pd [N m s/rad] (default 20), computed-torque [1/s] (default 20)")
    parser.add_argument("--compensate", default="gravity+springs", choices=("gravity+springs", "gravity", "none"),
                        help="pd: what the PD term is added to (default gravity+springs)")
    parser.add_argument("--motion", default=None, metavar="MOTION",
                        help="computed-torque reference, as for 'twolink torques' (default quintic:Q0:Q_REF:2)")
    parser.add_argument("--lqr-q", default="1", metavar="W[,W...]",
                        help="lqr state weights, one or 2 nv numbers (q then v) (default 1)")
    parser.add_argument("--lqr-r", default="0.01", metavar="W[,W...]", help="lqr torque weights (default 0.01)")
    parser.add_argument("--torque-limit", default=None, metavar="TAU[,TAU...]",
                        help="per-joint torque limit [N m] (saturation; default none)")
    parser.add_argument("--region", default=None, metavar="R1,R2,...",
                        help="also estimate the region of attraction: radii of spheres of starts about the "
                             "reference state (64 starts each, batched RK4)")
    parser.add_argument("--out", required=True, metavar="FILE", help="output file, .npz, .csv or .mcap (a ROS 2 bag)")
    parser.set_defaults(handler=run)


def _gain(text: str | None, default: float, what: str, nv: int) -> np.ndarray:
    return np.full(nv, default) if text is None else vector(text, what, nv)


@report_warnings
def run(args: argparse.Namespace) -> int:
    """Simulate the closed loop, print its report, save the run; exit status 1 if the integrator gave up."""
    from ..control import LQR, ComputedTorque, Controller, JointPD, region_of_attraction, run_controller
    from ..control.gains import torque_limits

    out = run_output(args.out)
    arm = load(args)
    nv = arm.nv
    upright = np.zeros(nv)
    if nv == 2:
        upright[0] = math.pi / 2
    q_ref = upright if args.q_ref is None else vector(args.q_ref, "--q-ref", nv)
    q0 = q_ref - 0.2 if args.q0 is None else vector(args.q0, "--q0", nv)
    v0 = np.zeros(nv) if args.v0 is None else vector(args.v0, "--v0", nv)
    t_final = number(args.t_final, "--t-final")
    limit = None if args.torque_limit is None else torque_limits(vector(args.torque_limit, "--torque-limit", nv),
                                                                  arm.joint_names)
    controller: Controller
    if args.controller == "pd":
        controller = JointPD(arm, q_ref, _gain(args.kp, 100.0, "--kp", nv), _gain(args.kd, 20.0, "--kd", nv),
                             compensate=args.compensate, torque_limit=limit)
    elif args.controller == "computed-torque":
        spec = args.motion or f"quintic:{','.join(map(repr, q0.tolist()))}:{','.join(map(repr, q_ref.tolist()))}:2"
        controller = ComputedTorque(arm, parse_motion(spec, arm), _gain(args.kp, 100.0, "--kp", nv),
                                    _gain(args.kd, 20.0, "--kd", nv), torque_limit=limit)
    else:
        weights_q = vector(args.lqr_q, "--lqr-q")
        if weights_q.size not in (1, 2 * nv):
            raise StateError(f"--lqr-q: expected 1 or {2 * nv} weights, got {weights_q.size}", name="--lqr-q")
        controller = LQR(arm, q_ref, Q=weights_q if weights_q.size > 1 else float(weights_q[0]),
                         R=vector(args.lqr_r, "--lqr-r", nv), torque_limit=limit)
    trajectory, report = run_controller(arm, controller, q0, v0, t_final, samples=args.samples,
                                        max_step=None if limit is None else 0.01)
    lines = arm_header(arm)
    lines += [f"control  {controller.describe()}", f"start    q0 = {fmt_vec(q0)} rad, v0 = {fmt_vec(v0)} rad/s; "
              f"{t_final:g} s", "", report.table()]
    if isinstance(controller, JointPD) and args.compensate != "none":
        lines.append(f"predicted rest error q_ref - q (PD theory, (kp + K)^-1 K (q_ref - q0) without the spring "
                     f"term): {fmt_vec(controller.predicted_sag())} rad")
    if isinstance(controller, LQR):
        lines.append(f"closed-loop eigenvalues [1/s]: {np.round(controller.closed_loop_eigenvalues, 4).tolist()}")
    region = None
    if args.region:
        radii = vector(args.region, "--region")
        x_ref = np.concatenate([controller.target(t_final), np.zeros(nv)])
        region = region_of_attraction(arm, controller, x_ref, radii=radii, t_final=t_final)
        lines += ["", f"region of attraction (starts on spheres about x_ref, caught within 1 % of their distance "
                      f"after {t_final:g} s): radius >= {region.radius:g}", region.table()]
    print("\n".join(lines))
    meta = dataclasses.replace(trajectory.metadata, extra={**trajectory.metadata.extra,
                                                           "controller": controller.describe()})
    dataclasses.replace(trajectory, metadata=meta).save(out)
    print(f"saved {out} (replay it with: twolink view {out})")
    if args.json:
        data = {"source": arm.source, "report": report.to_dict(), "success": trajectory.success}
        if region is not None:
            data["region_of_attraction"] = {"radii": region.radii, "caught": region.caught, "radius": region.radius}
        write_json(args.json, data)
        print(f"wrote {args.json}")
    return 0 if trajectory.success else 1
