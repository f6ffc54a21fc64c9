"""The arms the benchmarks run, from two joints to a few dozen.

``two-link`` is the paper's arm (Section 5, I = 1 kg m^2) with the project's springs;
``ur5`` and ``z1`` come from example-robot-data; ``chain-N`` is a synthetic serial arm
of N revolute joints whose axes cycle z, y, x (like a humanoid's limbs chained, for
sizes example-robot-data has no serial arm of: its Talos is not shipped in the
installed data, and its Panda and Baxter have prismatic finger joints the loader
refuses).
"""

from __future__ import annotations

import math
import warnings

from twolink_pin import Arm, Spring, TwoLinkParameters, load_arm
from twolink_pin.reproduce.shipped import PAPER_SPRINGS


def chain_urdf(n: int, *, link_length: float = 0.15, mass: float = 1.0) -> str:
    """URDF text of a serial arm of ``n`` revolute joints, axes cycling z, y, x."""
    axes = ("0 0 1", "0 1 0", "1 0 0")
    r = 0.03  # [m] link radius of the cylinder-like inertia
    ixx = mass * (3 * r * r + link_length**2) / 12.0
    izz = mass * r * r / 2.0
    parts = ['<?xml version="1.0"?>', f'<robot name="chain{n}">', '  <link name="base"/>']
    for i in range(n):
        parent = "base" if i == 0 else f"link{i - 1}"
        z = 0.0 if i == 0 else link_length
        parts += [
            f'  <link name="link{i}"><inertial><origin xyz="0 0 {link_length / 2}" rpy="0 0 0"/>'
            f'<mass value="{mass}"/><inertia ixx="{ixx}" iyy="{ixx}" izz="{izz}" ixy="0" ixz="0" iyz="0"/>'
            "</inertial></link>",
            f'  <joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="link{i}"/>'
            f'<origin xyz="0 0 {z}" rpy="0 0 0"/><axis xyz="{axes[i % 3]}"/>'
            '<limit lower="-3.14" upper="3.14" effort="100" velocity="10"/></joint>',
        ]
    parts.append("</robot>")
    return "\n".join(parts)


def bench_arm(name: str) -> Arm:
    """An arm by benchmark name, with springs (rest angles off zero) and damping on every joint."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # URDF notes (limits, friction) do not matter here
        if name == "two-link":
            return load_arm(TwoLinkParameters.paper("printed"), springs=PAPER_SPRINGS, damping=[0.1, 0.05])
        if name.startswith("chain-"):
            arm = load_arm(chain_urdf(int(name.split("-", 1)[1])))
        else:
            arm = load_arm({"ur5": "erd:ur5_robot", "z1": "erd:z1"}.get(name, name))
    n = arm.nv
    return arm.replace(springs=[Spring(2.0 + i, 0.1 * math.sin(i + 1)) for i in range(n)],
                       damping=[0.05 + 0.01 * i for i in range(n)])


ARMS_FULL = ("two-link", "ur5", "z1", "chain-12", "chain-24")
ARMS_QUICK = ("two-link", "ur5", "chain-12")
