"""The same arm in MuJoCo: an MJCF model written from the arm's Pinocchio model.

The MJCF is built from the Pinocchio model itself (joint placements, the inertia of
each joint's body with fixed children already merged, joint axes), not re-read from
the URDF, so both engines see the same numbers.  It has
``<compiler angle="radian"/>`` (MuJoCo reads angles, ``springref`` included, as
degrees otherwise), each hinge carries the arm's ``stiffness`` [N m/rad],
``springref`` [rad] and ``damping`` [N m s/rad], there are no geoms, and contacts and
other constraints are disabled.  Gravity is ``(0, 0, -g)``.

Every hinge is unbounded (``limited="false"``, no ``range``), as in the arm: Pinocchio
does not enforce position limits, and a continuous joint has none.  The URDF the arm
hands Pinocchio (:attr:`Arm.pinocchio_urdf`) is not a substitute: there continuous
joints are revolute with lower = upper = 0, which MuJoCo warns about, writing
``MUJOCO_LOG.TXT`` into the working directory.  The MJCF gives MuJoCo nothing to warn
about (``tests/test_bench.py`` checks that no log appears).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from twolink_pin.errors import DependencyError, EngineError, ParameterError, URDFError
from twolink_pin.model.arm import Arm

if TYPE_CHECKING:
    import mujoco  # no type information: its names are Any to mypy

_AXES = {"RX": (1.0, 0.0, 0.0), "RY": (0.0, 1.0, 0.0), "RZ": (0.0, 0.0, 1.0)}
_INTEGRATORS = {"rk4": "RK4", "euler": "Euler", "semi-implicit-euler": "Euler"}


def import_mujoco() -> ModuleType:
    """``import mujoco``, or a clear error naming the extra that provides it."""
    try:
        import mujoco
    except ImportError as err:
        raise DependencyError(
            "the benchmarks compare against MuJoCo, which is not installed: "
            "pip install 'twolink-pin[bench]' (or pip install mujoco)", package="mujoco", extra="bench",
        ) from err
    return mujoco


def _joint_axis(model: pin.Model, jid: int) -> tuple[float, float, float]:
    joint = model.joints[jid]
    short = joint.shortname()
    for key, axis in _AXES.items():
        if short == f"JointModel{key}":
            return axis
    if short == "JointModelRevoluteUnaligned":
        x, y, z = (float(a) for a in joint.extract().axis)
        return x, y, z
    raise URDFError(f"joint {model.names[jid]!r} of type {short} has no MuJoCo hinge equivalent",
                    element=model.names[jid])


def realisable_inertia(i_c: np.ndarray) -> np.ndarray:
    """A centroidal inertia MuJoCo accepts: positive principal moments obeying the
    triangle inequality (each <= the sum of the other two).

    The planar arm's URDF leaves the moments about the in-plane axes at zero: they do
    not enter its dynamics (every joint turns about the same normal axis), but MuJoCo
    refuses them.  Moments that break the inequality are raised to the smallest values
    that satisfy it; a realisable inertia is returned unchanged.  The benchmarks'
    acceleration check confirms that the dynamics did not change.
    """
    eig, vec = np.linalg.eigh(0.5 * (i_c + i_c.T))
    largest = float(max(eig.max(), 0.0))
    if eig.min() > 0.0 and eig[0] + eig[1] >= eig[2] * (1.0 - 1e-12):
        return i_c
    floor = max(largest, 1e-12) * 1e-9
    eig = np.maximum(eig, floor)
    deficit = eig[2] - (eig[0] + eig[1])
    if deficit > 0.0:
        raise_to = 0.5 * eig[2] * (1.0 + 1e-9)
        eig[:2] = np.maximum(eig[:2], raise_to)
    return (vec * eig) @ vec.T


def _f(x: float) -> str:
    return repr(float(x))


def _vec(xs: Iterable[float]) -> str:
    return " ".join(_f(x) for x in xs)


def arm_mjcf(arm: Arm, *, dt: float = 1e-3, integrator: str = "rk4") -> str:
    """MJCF text of ``arm``: same kinematics, inertias, springs, damping and gravity.

    Args:
        arm: The arm (serial or tree, revolute joints).
        dt: MuJoCo's ``timestep`` [s].
        integrator: ``"rk4"`` or ``"euler"`` (MuJoCo's semi-implicit Euler).
    """
    if integrator not in _INTEGRATORS:
        raise ParameterError(f"no MuJoCo integrator for {integrator!r}; expected one of {', '.join(_INTEGRATORS)}",
                             name="integrator", value=integrator)
    model = arm.model
    children: dict[int, list[int]] = {}
    for jid in range(1, model.njoints):
        children.setdefault(model.parents[jid], []).append(jid)
    index = {name: i for i, name in enumerate(arm.joint_names)}

    def body(jid: int, indent: str) -> list[str]:
        placement = model.jointPlacements[jid]
        quat = pin.Quaternion(placement.rotation)
        inertia = model.inertias[jid]
        i_c = realisable_inertia(np.array(inertia.inertia))
        name = model.names[jid]
        i = index[name]
        mass = max(float(inertia.mass), 0.0)
        lines = [
            f'{indent}<body name="{name}_body" pos="{_vec(placement.translation)}" '
            f'quat="{_vec((quat.w, quat.x, quat.y, quat.z))}">',
            f'{indent}  <joint name="{name}" type="hinge" axis="{_vec(_joint_axis(model, jid))}" limited="false" '
            f'stiffness="{_f(arm.stiffness[i])}" springref="{_f(arm.rest_angles[i])}" '
            f'damping="{_f(arm.damping[i])}" armature="0" frictionloss="0"/>',
        ]
        if mass > 0.0:
            lines.append(
                f'{indent}  <inertial pos="{_vec(inertia.lever)}" mass="{_f(mass)}" fullinertia="'
                f'{_vec((i_c[0, 0], i_c[1, 1], i_c[2, 2], i_c[0, 1], i_c[0, 2], i_c[1, 2]))}"/>'
            )
        for child in children.get(jid, []):
            lines.extend(body(child, indent + "  "))
        lines.append(f"{indent}</body>")
        return lines

    out = [
        f'<mujoco model="{re.sub(r"[^A-Za-z0-9_.:-]+", "_", arm.source).strip("_") or "arm"}">',
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="false"/>',
        f'  <option timestep="{_f(dt)}" integrator="{_INTEGRATORS[integrator]}" gravity="0 0 {_f(-arm.gravity)}">',
        '    <flag contact="disable" constraint="disable" frictionloss="disable"/>',
        "  </option>",
        "  <worldbody>",
    ]
    for root in children.get(0, []):
        out.extend(body(root, "    "))
    out += ["  </worldbody>", "</mujoco>", ""]
    return "\n".join(out)


def mujoco_model(arm: Arm, *, dt: float = 1e-3, integrator: str = "rk4") -> mujoco.MjModel:
    """The compiled ``mujoco.MjModel`` of :func:`arm_mjcf`."""
    mujoco = import_mujoco()
    try:
        return mujoco.MjModel.from_xml_string(arm_mjcf(arm, dt=dt, integrator=integrator))
    except ValueError as err:
        raise EngineError(f"MuJoCo refused the MJCF written for {arm.source}: {err}") from err
