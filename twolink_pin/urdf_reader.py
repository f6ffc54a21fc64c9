"""Reading an untrusted URDF: screening, validation, spring and damping tags.

The text is screened before any XML parser sees it (no DTD, so no entity expansion and
no external entities), parsed with the standard library, and checked element by element
so that every problem is reported with the file and the link or joint it concerns.
The result, :class:`URDFDescription`, holds what the library needs and a rewritten URDF
that Pinocchio parses: continuous joints become revolute joints with one plain angle.
"""

from __future__ import annotations

import math
import re
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

from .errors import URDFError, URDFWarning
from .parameters import Spring

SUPPORTED_JOINT_TYPES = ("revolute", "continuous", "fixed")
_FORBIDDEN = re.compile(r"<!\s*(DOCTYPE|ENTITY|ELEMENT|ATTLIST|NOTATION)", re.IGNORECASE)
_MAX_BYTES = 50_000_000


@dataclass(frozen=True)
class JointInfo:
    """A moving joint as the URDF gives it.

    Attributes:
        name: Joint name.
        type: ``"revolute"`` or ``"continuous"`` (as written in the URDF).
        parent: Parent link.
        child: Child link.
        axis: Unit axis in the joint frame.
        lower: Lower position limit [rad] (``-inf`` when unbounded). Not enforced.
        upper: Upper position limit [rad] (``+inf`` when unbounded). Not enforced.
        damping: Viscous damping from ``<dynamics damping>`` [N m s/rad].
        friction: Coulomb friction from ``<dynamics friction>`` [N m] (not simulated).
        spring: Spring from the Gazebo extension tags, or ``None``.
    """

    name: str
    type: str
    parent: str
    child: str
    axis: tuple[float, float, float]
    lower: float
    upper: float
    damping: float
    friction: float
    spring: Spring | None


@dataclass(frozen=True)
class URDFDescription:
    """A URDF that passed every check.

    Attributes:
        source: The file path or a short description of the text, for messages.
        text: The URDF text as given.
        pinocchio_text: The text rewritten for Pinocchio (continuous -> revolute).
        robot_name: The ``<robot name>``.
        joints: The moving joints, in document order.
        root_link: The link with no parent.
        tip_link: The last leaf link of the longest chain (where "the tip" is drawn).
        mesh_files: Mesh filenames the visuals reference.
    """

    source: str
    text: str
    pinocchio_text: str
    robot_name: str
    joints: tuple[JointInfo, ...]
    root_link: str
    tip_link: str
    mesh_files: tuple[str, ...] = field(default=())


def _float(source: str, where: str, attr: str, text: str | None, default: float | None = None) -> float:
    if text is None:
        if default is None:
            raise URDFError(f"{source}: {where} has no '{attr}' value", source=source, element=where)
        return default
    try:
        value = float(text)
    except ValueError as err:
        raise URDFError(
            f"{source}: {where} {attr}={text!r} is not a number", source=source, element=where
        ) from err
    if not math.isfinite(value):
        raise URDFError(
            f"{source}: {where} {attr}={text!r} is not finite", source=source, element=where
        )
    return value


def _vector(source: str, where: str, attr: str, text: str | None, n: int, default: tuple) -> tuple:
    if text is None:
        return default
    parts = text.split()
    if len(parts) != n:
        raise URDFError(
            f"{source}: {where} {attr}={text!r} must have {n} numbers", source=source, element=where
        )
    return tuple(_float(source, where, attr, part) for part in parts)


def screen(text: str, source: str) -> None:
    """Refuse text that no URDF needs and that XML attacks use (DTDs, entities)."""
    if len(text) > _MAX_BYTES:
        raise URDFError(f"{source}: URDF is larger than {_MAX_BYTES} bytes", source=source)
    if not text.strip():
        raise URDFError(f"{source}: URDF is empty", source=source)
    match = _FORBIDDEN.search(text)
    if match:
        raise URDFError(
            f"{source}: URDF contains a document type declaration ({match.group(0)!r}); "
            "DTDs and XML entities are refused (they allow entity-expansion and external-entity attacks)",
            source=source,
        )


def _check_inertial(source: str, link: ET.Element) -> None:
    name = link.get("name")
    inertial = link.find("inertial")
    if inertial is None:
        return
    where = f"link '{name}'"
    origin = inertial.find("origin")
    if origin is not None:
        _vector(source, where + " inertial origin", "xyz", origin.get("xyz"), 3, (0.0,) * 3)
        _vector(source, where + " inertial origin", "rpy", origin.get("rpy"), 3, (0.0,) * 3)
    mass_el = inertial.find("mass")
    mass = _float(source, where, "mass", None if mass_el is None else mass_el.get("value"), 0.0)
    if mass < 0.0:
        raise URDFError(
            f"{source}: {where} has mass {mass!r} kg; a mass must be >= 0",
            source=source,
            element=name,
        )
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        return
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    vals = {k: _float(source, where + " inertia", k, inertia_el.get(k), 0.0) for k in keys}
    tensor = np.array(
        [
            [vals["ixx"], vals["ixy"], vals["ixz"]],
            [vals["ixy"], vals["iyy"], vals["iyz"]],
            [vals["ixz"], vals["iyz"], vals["izz"]],
        ]
    )
    eig = np.linalg.eigvalsh(tensor)
    scale = max(1.0, float(np.abs(tensor).max()))
    if eig.min() < -1e-12 * scale:
        raise URDFError(
            f"{source}: {where} inertia is not positive semi-definite "
            f"(eigenvalues {', '.join(f'{e:.6g}' for e in eig)} kg m^2)",
            source=source,
            element=name,
        )


def _springs(source: str, root: ET.Element, joint_names: set[str]) -> dict[str, Spring]:
    springs: dict[str, Spring] = {}
    for gz in root.findall("gazebo"):
        k_el = gz.find("springStiffness")
        q0_el = gz.find("springReference")
        if k_el is None and q0_el is None:
            continue
        ref = gz.get("reference")
        if ref not in joint_names:
            raise URDFError(
                f"{source}: <gazebo reference={ref!r}> carries spring tags but names no moving joint "
                f"(moving joints: {', '.join(sorted(joint_names)) or 'none'})",
                source=source,
                element=ref,
            )
        where = f"joint '{ref}' spring"
        k = _float(source, where, "springStiffness", None if k_el is None else (k_el.text or "").strip(), 0.0)
        q0 = _float(
            source, where, "springReference", None if q0_el is None else (q0_el.text or "").strip(), 0.0
        )
        if k < 0.0:
            raise URDFError(
                f"{source}: {where} stiffness {k!r} N m/rad is negative; a spring needs k >= 0",
                source=source,
                element=ref,
            )
        springs[ref] = Spring(k, q0)
    return springs


def read_urdf(text: str, source: str) -> URDFDescription:
    """Screen, parse and validate URDF ``text``; ``source`` names it in messages."""
    screen(text, source)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        raise URDFError(f"{source}: not well-formed XML ({err})", source=source) from err
    if root.tag != "robot":
        raise URDFError(f"{source}: root element is <{root.tag}>, expected <robot>", source=source)
    robot_name = root.get("name") or ""

    links: dict[str, ET.Element] = {}
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            raise URDFError(f"{source}: a <link> has no name", source=source)
        if name in links:
            raise URDFError(f"{source}: link '{name}' is defined twice", source=source, element=name)
        links[name] = link
        _check_inertial(source, link)
    if not links:
        raise URDFError(f"{source}: URDF has no <link>", source=source)

    parent_of: dict[str, str] = {}
    children: dict[str, list[str]] = {name: [] for name in links}
    joints: list[JointInfo] = []
    seen_joints: set[str] = set()
    for joint in root.findall("joint"):
        name = joint.get("name")
        if not name:
            raise URDFError(f"{source}: a <joint> has no name", source=source)
        if name in seen_joints:
            raise URDFError(f"{source}: joint '{name}' is defined twice", source=source, element=name)
        seen_joints.add(name)
        where = f"joint '{name}'"
        jtype = joint.get("type")
        if jtype not in SUPPORTED_JOINT_TYPES:
            raise URDFError(
                f"{source}: {where} has type {jtype!r}; supported types are "
                f"{', '.join(SUPPORTED_JOINT_TYPES)}",
                source=source,
                element=name,
            )
        parent_el, child_el = joint.find("parent"), joint.find("child")
        parent = None if parent_el is None else parent_el.get("link")
        child = None if child_el is None else child_el.get("link")
        for role, link_name in (("parent", parent), ("child", child)):
            if link_name not in links:
                raise URDFError(
                    f"{source}: {where} names unknown {role} link {link_name!r}",
                    source=source,
                    element=name,
                )
        if child in parent_of:
            raise URDFError(
                f"{source}: link '{child}' is the child of two joints; only trees are supported",
                source=source,
                element=name,
            )
        parent_of[child] = parent
        children[parent].append(child)
        origin = joint.find("origin")
        if origin is not None:
            _vector(source, where + " origin", "xyz", origin.get("xyz"), 3, (0.0,) * 3)
            _vector(source, where + " origin", "rpy", origin.get("rpy"), 3, (0.0,) * 3)
        if jtype == "fixed":
            continue
        axis_el = joint.find("axis")
        axis = _vector(source, where, "axis", None if axis_el is None else axis_el.get("xyz"), 3, (1.0, 0.0, 0.0))
        norm = math.sqrt(sum(a * a for a in axis))
        if norm < 1e-12:
            raise URDFError(f"{source}: {where} has a zero axis", source=source, element=name)
        axis = tuple(a / norm for a in axis)
        limit = joint.find("limit")
        lower, upper = -math.inf, math.inf
        if jtype == "revolute":
            if limit is None:
                raise URDFError(
                    f"{source}: {where} is revolute but has no <limit> (use type 'continuous' for an unbounded joint)",
                    source=source,
                    element=name,
                )
            lower = _float(source, where + " limit", "lower", limit.get("lower"), 0.0)
            upper = _float(source, where + " limit", "upper", limit.get("upper"), 0.0)
        if limit is not None:
            for attr in ("effort", "velocity"):
                _float(source, where + " limit", attr, limit.get(attr), 0.0)
        dyn = joint.find("dynamics")
        damping = _float(source, where + " dynamics", "damping", None if dyn is None else dyn.get("damping"), 0.0)
        friction = _float(source, where + " dynamics", "friction", None if dyn is None else dyn.get("friction"), 0.0)
        if damping < 0.0:
            raise URDFError(
                f"{source}: {where} damping {damping!r} N m s/rad is negative; expected >= 0",
                source=source,
                element=name,
            )
        joints.append(
            JointInfo(name, jtype, parent, child, axis, lower, upper, damping, friction, None)
        )

    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        raise URDFError(
            f"{source}: expected one root link, found {len(roots)} ({', '.join(roots[:5])})",
            source=source,
        )
    if not joints:
        raise URDFError(f"{source}: URDF has no revolute or continuous joint; nothing can move", source=source)

    # Depth of every link (iterative, so a deep chain cannot overflow the stack).
    depth = {roots[0]: 0}
    order = [roots[0]]
    for name in order:
        for child in children[name]:
            depth[child] = depth[name] + 1
            order.append(child)
    unreachable = [name for name in links if name not in depth]
    if unreachable:
        raise URDFError(
            f"{source}: link(s) {', '.join(unreachable[:5])} cannot be reached from the root link "
            f"'{roots[0]}' (a loop of joints?)",
            source=source,
            element=unreachable[0],
        )
    leaves = [name for name in order if not children[name]]
    tip_link = max(leaves, key=lambda n: (depth[n], order.index(n)))

    springs = _springs(source, root, {j.name for j in joints})
    joints = [
        JointInfo(**{**j.__dict__, "spring": springs.get(j.name)}) for j in joints
    ]
    for j in joints:
        if j.friction != 0.0:
            warnings.warn(
                f"{source}: joint '{j.name}' has friction {j.friction!r} N m, which a smooth "
                "simulation cannot honour; it is ignored (damping is kept)",
                URDFWarning,
                stacklevel=4,
            )

    # Rewrite for Pinocchio: continuous joints become revolute with a placeholder limit
    # (the model's position limits are reset to +-inf after parsing).
    for joint in root.findall("joint"):
        if joint.get("type") == "continuous":
            joint.set("type", "revolute")
            limit = joint.find("limit")
            if limit is None:
                limit = ET.SubElement(joint, "limit")
            limit.set("lower", "0")
            limit.set("upper", "0")
            limit.set("effort", limit.get("effort", "0"))
            limit.set("velocity", limit.get("velocity", "0"))
    mesh_files = tuple(
        m.get("filename", "") for link in links.values() for m in link.iter("mesh")
    )
    return URDFDescription(
        source=source,
        text=text,
        pinocchio_text=ET.tostring(root, encoding="unicode"),
        robot_name=robot_name,
        joints=tuple(joints),
        root_link=roots[0],
        tip_link=tip_link,
        mesh_files=mesh_files,
    )
