"""``twolink info SOURCE``: what the library reads from an arm description."""

from __future__ import annotations

import argparse
import json
import warnings

import numpy as np

from ..model.arm import Arm
from ..model.energy import welded_gravity_energy
from ..urdf_io.loading import load_arm
from ..urdf_io.reader import WORLD_LINK, read_urdf
from ._common import add_arm_arguments, add_source, arm_overrides


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``info`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "info",
        help="show an arm's joints, inertias, springs, damping and static torque",
        description="Print what the library reads from SOURCE.",
    )
    add_source(parser)
    add_arm_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Print the arm's joints, masses, springs and damping (as JSON with --json); exit status 0."""
    from ._common import resolve_source

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        arm = load_arm(resolve_source(args.source), **arm_overrides(args))
    q = np.zeros(arm.nv)
    static = arm.inverse_dynamics(q, q, q)
    joints = arm.describe()
    root, implicit_world = _root_link(arm)
    welded_mass = float(arm.model.inertias[0].mass)
    if args.json:
        print(json.dumps({
            "source": arm.source,
            "gravity": arm.gravity,
            "total_mass": arm.total_mass(),
            "tip_frame": arm.tip_frame,
            "fast_path": arm.fast_path,
            "root_link": root,
            "undeclared_world_link": implicit_world,
            "welded_mass": welded_mass,
            "welded_gravity_energy": welded_gravity_energy(arm),
            "joints": [
                {
                    "name": j.name, "type": j.type, "axis": j.axis, "child_link": j.child_link,
                    "mass": j.mass, "com": j.com, "inertia": j.inertia,
                    "stiffness": j.spring.stiffness, "rest_angle": j.spring.rest_angle,
                    "damping": j.damping, "static_torque_at_zero": float(static[i]),
                }
                for i, j in enumerate(joints)
            ],
            "warnings": [str(w.message) for w in caught],
        }, indent=2))
        return 0
    print(f"arm         {arm.source}")
    print(f"inertia     {arm.inertials()}")
    print(f"joints      {arm.nv}  (tip frame: {arm.tip_frame})")
    print(f"gravity     {arm.gravity:g} m/s^2 along world -z")
    print(f"total mass  {arm.total_mass():.6g} kg")
    print(f"fast path   {arm.fast_path}")
    if implicit_world:
        print(f"root link   {root} (not declared in the URDF: taken as the fixed world frame)")
    else:
        print(f"root link   {root} (fixed to the world)")
    if welded_mass > 0.0:
        print(f"welded      {welded_mass:.6g} kg fixed to the world, not in the total mass; their gravity energy "
              f"{welded_gravity_energy(arm):.6g} J is left out of Energy.gravity (Energy.with_welded_bodies adds it)")
    header = (f"{'joint':<20} {'type':<10} {'axis':<16} {'mass [kg]':>10} {'com [m]':<26} "
              f"{'Izz_c [kg m^2]':>14} {'k [N m/rad]':>12} {'q0 [rad]':>10} {'d [N m s/rad]':>14} "
              f"{'tau(q=0) [N m]':>15}")
    print(header)
    print("-" * len(header))
    for i, j in enumerate(joints):
        axis = np.asarray(j.axis)
        izz = float(axis @ np.asarray(j.inertia) @ axis)
        print(
            f"{j.name:<20} {j.type:<10} {' '.join(f'{a:+.2f}' for a in j.axis):<16} {j.mass:>10.6g} "
            f"{' '.join(f'{c:+.4f}' for c in j.com):<26} {izz:>14.6g} {j.spring.stiffness:>12.6g} "
            f"{j.spring.rest_angle:>10.6g} {j.damping:>14.6g} {static[i]:>15.6g}"
        )
    print("(mass, com and inertia are of the body each joint carries, fixed children merged; "
          "Izz_c is the centroidal inertia about the joint axis)")
    for w in caught:
        print(f"warning: {w.message}")
    return 0


def _root_link(arm: Arm) -> tuple[str, bool]:
    """The arm's root link, and whether it is an undeclared ``world`` (the fixed world frame)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # already reported when the arm was loaded
        desc = read_urdf(arm.urdf, arm.source, max_joints=max(arm.nv, 1))
    return desc.root_link, desc.implicit_world and desc.root_link == WORLD_LINK
