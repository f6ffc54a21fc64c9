"""Writing identified values into the source arm's URDF: inertials, the project's Gazebo
spring tags (``springStiffness``, ``springReference``) and ``<dynamics damping friction>``.

Pinocchio merges the links fixed to a moving joint's child into one body; the identified
body is written on the child link (its frame is the joint frame), and the ``<inertial>``
of the links fixed below it is removed, so that Pinocchio rebuilds the same body.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..checks import FloatArray
from ..errors import IdentificationError
from ..model.arm import Arm


def _fixed_descendants(root: ET.Element, link: str) -> list[str]:
    """Links attached to ``link`` through fixed joints only (recursively)."""
    out, todo = [], [link]
    while todo:
        parent = todo.pop()
        for joint in root.findall("joint"):
            parent_el, child_el = joint.find("parent"), joint.find("child")
            if joint.get("type") == "fixed" and parent_el is not None and parent_el.get("link") == parent \
                    and child_el is not None:
                child = str(child_el.get("link"))
                out.append(child)
                todo.append(child)
    return out


def _set_inertial(link: ET.Element, dynamic_parameters: FloatArray, where: str) -> None:
    """Replace the ``<inertial>`` of ``link`` by the body of Pinocchio's ten dynamic parameters."""
    inertia = pin.Inertia.FromDynamicParameters(np.asarray(dynamic_parameters, dtype=float))
    mass = float(inertia.mass)
    tensor = np.array(inertia.inertia)
    if not mass > 0.0 or np.linalg.eigvalsh(0.5 * (tensor + tensor.T)).min() < -1e-12 * max(1.0, abs(tensor).max()):
        raise IdentificationError(
            f"{where}: the identified body (mass {mass:.6g} kg, inertia eigenvalues "
            f"{', '.join(f'{e:.4g}' for e in np.linalg.eigvalsh(tensor))} kg m^2) is not physical; only its base "
            "parameters are identified, and the grouped ones taken from the source arm do not fit them "
            "(take the source's inertias: arm(inertia=False), --inertia source)", name=where)
    for old in link.findall("inertial"):
        link.remove(old)
    inertial = ET.SubElement(link, "inertial")
    com = np.array(inertia.lever)
    ET.SubElement(inertial, "origin", xyz=" ".join(repr(float(x)) for x in com), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=repr(mass))
    ET.SubElement(inertial, "inertia", ixx=repr(float(tensor[0, 0])), ixy=repr(float(tensor[0, 1])),
                  ixz=repr(float(tensor[0, 2])), iyy=repr(float(tensor[1, 1])), iyz=repr(float(tensor[1, 2])),
                  izz=repr(float(tensor[2, 2])))


def identified_urdf(arm: Arm, *, inertials: Sequence[FloatArray] | None, stiffness: FloatArray,
                    rest_angles: FloatArray, damping: FloatArray, friction: FloatArray | None) -> str:
    """The URDF of ``arm`` with the given values per joint: ``inertials`` (Pinocchio's ten
    dynamic parameters of each joint's body, or ``None`` to keep the URDF's), spring
    stiffness [N m/rad], rest angle [rad], damping [N m s/rad] and Coulomb friction [N m]."""
    root = ET.fromstring(arm.urdf)
    joints = {j.get("name"): j for j in root.findall("joint")}
    links = {link.get("name"): link for link in root.findall("link")}
    for gz in root.findall("gazebo"):
        if gz.get("reference") in arm.joint_names:
            for tag in ("springStiffness", "springReference"):
                for el in gz.findall(tag):
                    gz.remove(el)
            if len(gz) == 0:
                root.remove(gz)
    for j, name in enumerate(arm.joint_names):
        joint = joints[name]
        dynamics = joint.find("dynamics")
        if dynamics is None:
            dynamics = ET.SubElement(joint, "dynamics")
        dynamics.set("damping", repr(float(damping[j])))
        if friction is not None:
            dynamics.set("friction", repr(float(friction[j])))
        elif "friction" in dynamics.attrib:
            del dynamics.attrib["friction"]
        if stiffness[j] > 0.0:
            gz = ET.SubElement(root, "gazebo", reference=name)
            ET.SubElement(gz, "springStiffness").text = repr(float(stiffness[j]))
            ET.SubElement(gz, "springReference").text = repr(float(rest_angles[j]))
        if inertials is not None:
            child_el = joint.find("child")
            child = "" if child_el is None else str(child_el.get("link"))
            _set_inertial(links[child], inertials[j], f"joint '{name}' body (link '{child}')")
            for fixed in _fixed_descendants(root, child):
                for old in links[fixed].findall("inertial"):
                    links[fixed].remove(old)
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
