"""Writing the URDF of a planar two-link arm, springs and damping included.

The structure (SPEC.md section 1): ``base_link`` -> fixed ``mount`` joint rotated by
rpy = (pi/2, 0, 0), so that the arm moves in the world x-z plane -> ``joint1`` about its
local z axis -> ``link1`` -> ``joint2`` at (l1, 0, 0) -> ``link2`` -> fixed ``tip_joint``
at (l2, 0, 0) -> ``tip``.  Both moving joints are ``continuous``: a torsion spring winds
up, so the angles are never bounded or wrapped.

yourdfpy writes the links and joints; it drops ``<gazebo>`` elements, so the spring tags
(``springStiffness``, ``springReference``) are added here after it.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence

import numpy as np
import yourdfpy

from .errors import ParameterError
from .parameters import Spring, TwoLinkParameters

JOINT_NAMES = ("joint1", "joint2")
LINK_COLOURS = ((0.15, 0.39, 0.78, 1.0), (0.90, 0.45, 0.10, 1.0))
BAR_WIDTH = 0.05  # [m], the thickness of each drawn bar (visual only)
MARKER_RADIUS = 0.06  # [m]
MARKER_LENGTH = 0.08  # [m]


def _translation(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = (x, y, z)
    return out


def _per_joint(name: str, values: Mapping | Sequence | None, n: int = 2) -> list:
    if values is None:
        return [None] * n
    if isinstance(values, Mapping):
        unknown = set(values) - set(JOINT_NAMES)
        if unknown:
            raise ParameterError(
                f"{name} names unknown joint(s) {', '.join(sorted(unknown))}; expected {', '.join(JOINT_NAMES)}",
                name=name,
            )
        return [values.get(j) for j in JOINT_NAMES]
    values = list(values)
    if len(values) != n:
        raise ParameterError(f"{name} must give {n} values (one per joint), got {len(values)}", name=name)
    return values


def _link(name: str, mass: float, com: float, inertia: float, length: float, colour: tuple) -> yourdfpy.Link:
    material = yourdfpy.Material(name=f"{name}_colour", color=yourdfpy.Color(rgba=np.array(colour)))
    bar = yourdfpy.Visual(
        name=f"{name}_bar",
        origin=_translation(length / 2.0),
        geometry=yourdfpy.Geometry(box=yourdfpy.Box(size=np.array([length, BAR_WIDTH, BAR_WIDTH]))),
        material=material,
    )
    marker = yourdfpy.Visual(
        name=f"{name}_joint_marker",
        origin=_translation(),
        geometry=yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=MARKER_RADIUS, length=MARKER_LENGTH)),
        material=yourdfpy.Material(name="joint_marker", color=yourdfpy.Color(rgba=np.array([0.2, 0.2, 0.2, 1.0]))),
    )
    # Planar motion sees only izz; a slender bar along x has iyy = izz and ixx ~ 0.
    inertial = yourdfpy.Inertial(
        origin=_translation(com), mass=mass, inertia=np.diag([0.0, inertia, inertia])
    )
    return yourdfpy.Link(name=name, inertial=inertial, visuals=[bar, marker])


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
    spring_list = _per_joint("springs", springs)
    damping_list = _per_joint("damping", damping)
    for i, s in enumerate(spring_list):
        if s is not None and not isinstance(s, Spring):
            raise ParameterError(f"springs[{JOINT_NAMES[i]}] must be a Spring, got {s!r}", name="springs")
    for i, d in enumerate(damping_list):
        if d is not None and (not math.isfinite(float(d)) or float(d) < 0.0):
            raise ParameterError(
                f"damping[{JOINT_NAMES[i]}] must be finite and >= 0 N m s/rad, got {d!r}", name="damping"
            )

    base_visual = yourdfpy.Visual(
        name="base_block",
        origin=_translation(z=-0.05),
        geometry=yourdfpy.Geometry(box=yourdfpy.Box(size=np.array([0.2, 0.2, 0.1]))),
        material=yourdfpy.Material(name="base_colour", color=yourdfpy.Color(rgba=np.array([0.5, 0.5, 0.5, 1.0]))),
    )
    tip_visual = yourdfpy.Visual(
        name="tip_marker",
        origin=_translation(),
        geometry=yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=0.04)),
        material=yourdfpy.Material(name="tip_colour", color=yourdfpy.Color(rgba=np.array([0.8, 0.1, 0.1, 1.0]))),
    )
    links = [
        yourdfpy.Link(name="base_link", visuals=[base_visual]),
        yourdfpy.Link(name="shoulder"),
        _link("link1", params.m1, params.lc1, params.I1, params.l1, LINK_COLOURS[0]),
        _link("link2", params.m2, params.lc2, params.I2, params.l2, LINK_COLOURS[1]),
        yourdfpy.Link(name="tip", visuals=[tip_visual]),
    ]
    mount = np.eye(4)
    mount[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]  # rpy = (pi/2, 0, 0)
    z_axis = np.array([0.0, 0.0, 1.0])

    def dynamics(i: int) -> yourdfpy.Dynamics | None:
        d = damping_list[i]
        return None if d is None else yourdfpy.Dynamics(damping=float(d))

    joints = [
        yourdfpy.Joint(name="mount", type="fixed", parent="base_link", child="shoulder", origin=mount),
        yourdfpy.Joint(
            name="joint1", type="continuous", parent="shoulder", child="link1",
            origin=np.eye(4), axis=z_axis, dynamics=dynamics(0),
        ),
        yourdfpy.Joint(
            name="joint2", type="continuous", parent="link1", child="link2",
            origin=_translation(params.l1), axis=z_axis, dynamics=dynamics(1),
        ),
        yourdfpy.Joint(name="tip_joint", type="fixed", parent="link2", child="tip", origin=_translation(params.l2)),
    ]
    robot = yourdfpy.Robot(name=name, links=links, joints=joints)
    urdf = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)
    root = ET.fromstring(urdf.write_xml_string())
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
    """Replace yourdfpy's ``-0.0`` by ``0.0`` so the committed files read cleanly."""
    for element in root.iter():
        for key, value in element.attrib.items():
            parts = value.split()
            if any(p == "-0.0" for p in parts):
                element.set(key, " ".join("0.0" if p == "-0.0" else p for p in parts))
