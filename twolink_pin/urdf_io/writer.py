"""Writing the URDF of a planar two-link arm, springs and damping included.

The structure (docs/model.md §5.1): ``base_link`` -> fixed ``mount`` joint rotated by
rpy = (pi/2, 0, 0), so that the arm moves in the world x-z plane -> ``joint1`` about its
local z axis -> ``link1`` -> ``joint2`` at (l1, 0, 0) -> ``link2`` -> fixed ``tip_joint``
at (l2, 0, 0) -> ``tip``.  Both moving joints are ``continuous``: a torsion spring winds
up, so the angles are never bounded or wrapped.

Written with ElementTree, the spring tags (``springStiffness``, ``springReference``) as
``<gazebo>`` elements (docs/model.md §5.1); every number as its shortest round-trip decimal.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence

from ..checks import nonnegative
from ..errors import ParameterError
from ..model.parameters import Spring, TwoLinkParameters
from ..model.passive import per_joint

JOINT_NAMES = ("joint1", "joint2")
LINK_COLOURS = ((0.15, 0.39, 0.78, 1.0), (0.90, 0.45, 0.10, 1.0))
BAR_WIDTH = 0.05  # [m], the thickness of each drawn bar (visual only)
MARKER_RADIUS = 0.06  # [m]
MARKER_LENGTH = 0.08  # [m]


def _numbers(*values: float) -> str:
    """Space-separated shortest round-trip decimals (``repr`` of each float)."""
    return " ".join(repr(float(x)) for x in values)


def _origin(parent: ET.Element, xyz: tuple[float, float, float] = (0.0, 0.0, 0.0),
            rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
    ET.SubElement(parent, "origin", xyz=_numbers(*xyz), rpy=_numbers(*rpy))


def _visual(link: ET.Element, name: str, shape: str, size: dict[str, str], xyz: tuple[float, float, float],
            material: str, rgba: tuple[float, ...]) -> None:
    """A ``<visual>``: its geometry, origin and coloured material, in that order."""
    visual = ET.SubElement(link, "visual", name=name)
    ET.SubElement(ET.SubElement(visual, "geometry"), shape, size)
    _origin(visual, xyz)
    ET.SubElement(ET.SubElement(visual, "material", name=material), "color", rgba=_numbers(*rgba))


def _link(robot: ET.Element, name: str, mass: float, com: float, inertia: float, length: float,
          colour: tuple[float, ...]) -> None:
    link = ET.SubElement(robot, "link", name=name)
    inertial = ET.SubElement(link, "inertial")
    _origin(inertial, (com, 0.0, 0.0))
    ET.SubElement(inertial, "mass", value=_numbers(mass))
    # Planar motion sees only izz; a slender bar along x has iyy = izz and ixx ~ 0.
    ET.SubElement(inertial, "inertia", ixx="0.0", ixy="0.0", ixz="0.0", iyy=_numbers(inertia), iyz="0.0",
                  izz=_numbers(inertia))
    _visual(link, f"{name}_bar", "box", {"size": _numbers(length, BAR_WIDTH, BAR_WIDTH)}, (length / 2.0, 0.0, 0.0),
            f"{name}_colour", colour)
    _visual(link, f"{name}_joint_marker", "cylinder",
            {"radius": _numbers(MARKER_RADIUS), "length": _numbers(MARKER_LENGTH)}, (0.0, 0.0, 0.0),
            "joint_marker", (0.2, 0.2, 0.2, 1.0))


def _joint(robot: ET.Element, name: str, kind: str, parent: str, child: str, *,
           xyz: tuple[float, float, float] = (0.0, 0.0, 0.0), rpy: tuple[float, float, float] = (0.0, 0.0, 0.0),
           damping: float | None = None) -> None:
    joint = ET.SubElement(robot, "joint", name=name, type=kind)
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    _origin(joint, xyz, rpy)
    if kind == "continuous":
        ET.SubElement(joint, "axis", xyz="0.0 0.0 1.0")
    if damping is not None:
        ET.SubElement(joint, "dynamics", damping=_numbers(damping))


def twolink_urdf(
    params: TwoLinkParameters,
    *,
    springs: Mapping[str, Spring] | Sequence[Spring | None] | None = None,
    damping: Mapping[str, float] | Sequence[float | None] | None = None,
    name: str = "twolink",
) -> str:
    """The URDF text of the arm ``params``, with optional springs and damping.

    Args:
        params: Geometry and inertia. Gravity is not part of a URDF.
        springs: Per joint (mapping ``"joint1"``/``"joint2"`` -> :class:`Spring`, or a
            sequence of two, ``None`` for no spring).
        damping: Per joint viscous damping [N m s/rad], mapping or sequence of two.
        name: The ``<robot name>``.
    """
    spring_list: list[Spring | None] = []
    for joint, s in zip(JOINT_NAMES, per_joint("springs", JOINT_NAMES, [None, None], springs)):
        if s is not None and not isinstance(s, Spring):
            raise ParameterError(f"springs[{joint}] must be a Spring, got {s!r}", name="springs")
        spring_list.append(s)
    damping_list = [None if d is None else nonnegative(d, f"damping[{joint}]", "N m s/rad", error=ParameterError)
                    for joint, d in zip(JOINT_NAMES, per_joint("damping", JOINT_NAMES, [None, None], damping))]

    root = ET.Element("robot", name=name)
    base = ET.SubElement(root, "link", name="base_link")
    _visual(base, "base_block", "box", {"size": _numbers(0.2, 0.2, 0.1)}, (0.0, 0.0, -0.05), "base_colour",
            (0.5, 0.5, 0.5, 1.0))
    ET.SubElement(root, "link", name="shoulder")
    _link(root, "link1", params.m1, params.lc1, params.I1, params.l1, LINK_COLOURS[0])
    _link(root, "link2", params.m2, params.lc2, params.I2, params.l2, LINK_COLOURS[1])
    tip = ET.SubElement(root, "link", name="tip")
    _visual(tip, "tip_marker", "sphere", {"radius": _numbers(0.04)}, (0.0, 0.0, 0.0), "tip_colour",
            (0.8, 0.1, 0.1, 1.0))
    _joint(root, "mount", "fixed", "base_link", "shoulder", rpy=(math.pi / 2.0, 0.0, 0.0))
    for i, (parent, child) in enumerate((("shoulder", "link1"), ("link1", "link2"))):
        _joint(root, JOINT_NAMES[i], "continuous", parent, child, xyz=(params.l1 if i else 0.0, 0.0, 0.0),
               damping=damping_list[i])
    _joint(root, "tip_joint", "fixed", "link2", "tip", xyz=(params.l2, 0.0, 0.0))
    for joint_name, spring in zip(JOINT_NAMES, spring_list):
        if spring is None:
            continue
        gz = ET.SubElement(root, "gazebo", reference=joint_name)
        ET.SubElement(gz, "springStiffness").text = repr(spring.stiffness)
        ET.SubElement(gz, "springReference").text = repr(spring.rest_angle)
    _clean_zero_signs(root)
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _clean_zero_signs(root: ET.Element) -> None:
    """Replace ``-0.0`` by ``0.0`` so the written files read cleanly."""
    for element in root.iter():
        for key, value in element.attrib.items():
            parts = value.split()
            if any(p == "-0.0" for p in parts):
                element.set(key, " ".join("0.0" if p == "-0.0" else p for p in parts))
