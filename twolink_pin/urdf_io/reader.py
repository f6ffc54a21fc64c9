"""Reading an untrusted URDF: screening, validation, spring and damping tags.

The text is screened before any XML parser sees it (no DTD, so no entity expansion and
no external entities), parsed with the standard library, and checked element by element
so that every problem is reported with the file and the link or joint it concerns.
The result, :class:`URDFDescription`, holds what the library needs and a rewritten URDF
that Pinocchio parses: continuous joints become revolute joints with one plain angle.
"""

from __future__ import annotations

import math
import os
import re
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Container, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import URDFError, URDFWarning
from ..model.parameters import Spring
from .meshes import resolve_meshes

SUPPORTED_JOINT_TYPES = ("revolute", "continuous", "fixed")
_FORBIDDEN = re.compile(r"<!\s*(DOCTYPE|ENTITY|ELEMENT|ATTLIST|NOTATION)", re.IGNORECASE)
#: The largest URDF accepted [bytes] (files are checked before they are read).
MAX_URDF_BYTES = 50_000_000
#: Moving joints accepted by default (``max_joints`` raises it). Pinocchio's model data
#: grows fast with the depth of a chain: 300 joints take 1.7 GB, 1 000 over 24 GB, and
#: 5 000 crash its URDF parser; 128 joints stay under about 100 MB.
DEFAULT_MAX_JOINTS = 128
#: Links and joints of any type accepted (fixed ones cost little, but each is checked).
MAX_ELEMENTS = 20_000
#: Deepest element nesting accepted: a URDF nests about 6 deep (robot, link, visual,
#: geometry, mesh); the limit keeps every later step (ElementTree's recursive writer
#: included) far from Python's recursion limit.
MAX_NESTING = 64


@dataclass(frozen=True)
class JointInfo:
    """A moving joint as the URDF gives it.

    Attributes:
        name: Joint name.
        type: ``"revolute"`` or ``"continuous"`` (as written in the URDF).
        parent: Parent link.
        child: Child link.
        axis: Unit axis in the joint frame.
        lower: Lower position limit [rad] (``-inf`` when unbounded). Not enforced (a
            URDFWarning says so at load).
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
        mesh_files: Mesh filenames the visuals and collisions reference, as written.
        implicit_world: The root link is :data:`WORLD_LINK`, named as a parent but not
            declared: the fixed world frame.
    """

    source: str
    text: str
    pinocchio_text: str
    robot_name: str
    joints: tuple[JointInfo, ...]
    root_link: str
    tip_link: str
    mesh_files: tuple[str, ...] = field(default=())
    implicit_world: bool = False


#: The number syntax of the C++ URDF parser (urdfdom's ``strToDouble``: a C++ stream in
#: the classic locale, which must reach the end of the text): ASCII digits with an
#: optional sign, decimal point and exponent, after optional leading ASCII whitespace.
#: Python's ``float()`` reads more (``2_000``, full-width digits, a trailing space or
#: non-breaking space, ``inf``, ``nan``) where the C++ parser fails and Pinocchio keeps 0
#: or drops the element, so only this syntax is accepted.
URDF_NUMBER = re.compile(r"[ \t\n\r]*[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NOT_FINITE_WORDS = re.compile(r"\s*[+-]?(?:inf|infinity|nan)\s*", re.IGNORECASE)
_SYNTAX_HINT = ("(the URDF parser reads ASCII digits such as 2, -0.5, 1e-3: no '_', no spaces after the number, "
                "no other digits or spaces)")


def urdf_number(text: str) -> float | None:
    """``text`` as the C++ URDF parser reads it, or None where it would fail.

    The same value as Python's ``float()`` for every text of :data:`URDF_NUMBER` whose
    value is a finite double; None for every other text (a value beyond the largest
    double overflows in C++ too).
    """
    if not URDF_NUMBER.fullmatch(text):
        return None
    value = float(text)
    return value if math.isfinite(value) else None


def _float(source: str, where: str, attr: str, text: str | None, default: float | None = None) -> float:
    """The number of attribute ``attr`` of element ``where``: :func:`urdf_number`, or a URDFError naming both."""
    if text is None:
        if default is None:
            raise URDFError(f"{source}: {where} has no '{attr}' value", source=source, element=where)
        return default
    value = urdf_number(text)
    if value is not None:
        return value
    if _NOT_FINITE_WORDS.fullmatch(text):
        reason = "is not finite"
    elif URDF_NUMBER.fullmatch(text):
        reason = "is beyond the largest double"
    else:
        reason = f"is not a number {_SYNTAX_HINT}"
    raise URDFError(f"{source}: {where} {attr}={text!r} {reason}", source=source, element=where)


def _vector(source: str, where: str, attr: str, text: str | None, n: int, default: tuple) -> tuple:
    """``n`` numbers separated by ASCII spaces, as the C++ parser splits them (only on ' ')."""
    if text is None:
        return default
    values = tuple(_float(source, where, attr, part) for part in text.split(" ") if part)
    if len(values) != n:
        raise URDFError(
            f"{source}: {where} {attr}={text!r} must have {n} numbers separated by spaces",
            source=source, element=where,
        )
    return values


def screen(text: str, source: str) -> None:
    """Refuse text that no URDF needs and that XML attacks use (DTDs, entities)."""
    if len(text) > MAX_URDF_BYTES:
        raise URDFError(f"{source}: URDF is larger than {MAX_URDF_BYTES} bytes", source=source)
    if not text.strip():
        raise URDFError(f"{source}: URDF is empty", source=source)
    match = _FORBIDDEN.search(text)
    if match:
        raise URDFError(
            f"{source}: URDF contains a document type declaration ({match.group(0)!r}); "
            "DTDs and XML entities are refused (they allow entity-expansion and external-entity attacks)",
            source=source,
        )


def _one(source: str, parent: ET.Element, tag: str, where: str) -> ET.Element | None:
    """The ``<tag>`` child of ``parent``, or None; two of them are refused (the C++ parser
    reads the first and silently ignores the rest)."""
    found = parent.findall(tag)
    if len(found) > 1:
        raise URDFError(f"{source}: {where} has {len(found)} <{tag}> elements; it may have one",
                        source=source, element=where)
    return found[0] if found else None


#: Relative tolerance of the triangle inequality of principal moments of inertia
#: (``I1 + I2 >= I3``, times the largest moment): room for inertias printed with about
#: seven significant digits, none for a body that cannot exist.
TRIANGLE_TOLERANCE = 1e-6


def triangle_violation(inertia: np.ndarray) -> tuple[float, float, float] | None:
    """The principal moments ``(I1, I2, I3)`` [kg m^2] (eigenvalues, ascending) of a
    symmetric 3x3 rotational ``inertia`` when they violate the triangle inequality
    ``I1 + I2 >= I3`` (beyond :data:`TRIANGLE_TOLERANCE`), else None.  Every rigid body
    satisfies it: ``I1 + I2 - I3 = 2 * integral of the squared distance along the third
    principal axis``."""
    e1, e2, e3 = (float(e) for e in np.linalg.eigvalsh(np.asarray(inertia, dtype=float)))
    return (e1, e2, e3) if e1 + e2 < e3 - TRIANGLE_TOLERANCE * e3 else None


def _check_inertial(source: str, link: ET.Element) -> None:
    """Check a link's optional ``<inertial>``: origin, mass >= 0 [kg], an inertia [kg m^2]
    that is positive semi-definite.  Principal moments that violate the triangle
    inequality (no rigid body has them) are warned about here: the body a joint moves,
    fixed children merged, may still be physical, and :func:`~twolink_pin.urdf_io.loading.load_arm`
    refuses the arm when it is not."""
    name = link.get("name")
    where = f"link '{name}'"
    inertial = _one(source, link, "inertial", where)
    if inertial is None:
        return
    _check_origin(source, _one(source, inertial, "origin", where + " inertial"), where + " inertial origin")
    # urdfdom drops an inertial without <mass value> or a full <inertia> (the link then
    # weighs nothing), so they are required here rather than defaulted.
    mass_el = _one(source, inertial, "mass", where + " inertial")
    if mass_el is None:
        raise URDFError(f"{source}: {where} inertial has no <mass>; the URDF parser would drop the whole inertial",
                        source=source, element=name)
    mass = _float(source, where + " mass", "value", mass_el.get("value"))
    if mass < 0.0:
        raise URDFError(
            f"{source}: {where} has mass {mass!r} kg; a mass must be >= 0",
            source=source,
            element=name,
        )
    inertia_el = _one(source, inertial, "inertia", where + " inertial")
    if inertia_el is None:
        raise URDFError(f"{source}: {where} inertial has no <inertia>; the URDF parser would drop the whole "
                        "inertial", source=source, element=name)
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    vals = {k: _float(source, where + " inertia", k, inertia_el.get(k)) for k in keys}
    tensor = np.array(
        [
            [vals["ixx"], vals["ixy"], vals["ixz"]],
            [vals["ixy"], vals["iyy"], vals["iyz"]],
            [vals["ixz"], vals["iyz"], vals["izz"]],
        ]
    )
    eig = np.linalg.eigvalsh(tensor)
    listed = ", ".join(f"{e:.6g}" for e in eig)
    scale = max(1.0, float(np.abs(tensor).max()))
    if eig.min() < -1e-12 * scale:
        raise URDFError(
            f"{source}: {where} inertia is not positive semi-definite (eigenvalues {listed} kg m^2)",
            source=source,
            element=name,
        )
    moments = triangle_violation(tensor)
    if moments is not None:
        _warn(f"{source}: {where} inertia violates the triangle inequality: principal moments {listed} kg m^2, "
              f"and {moments[0]:.6g} + {moments[1]:.6g} < {moments[2]:.6g}: no rigid body has such an inertia "
              "(accepted while the body a joint moves, this link merged into it, is physical)")


def _spring_value(source: str, block: ET.Element, tag: str, where: str) -> float | None:
    """The number of the one ``<tag>`` of a ``<gazebo>`` block, None without one."""
    element = _one(source, block, tag, where)
    if element is None:
        return None
    # Element text: surrounding ASCII whitespace (pretty printing) is not part of the number.
    return _float(source, where, tag, (element.text or "").strip(" \t\n\r"))


def _springs(source: str, root: ET.Element, joint_names: set[str]) -> dict[str, Spring]:
    """The springs of the Gazebo ``springStiffness`` [N m/rad] and ``springReference`` [rad] tags, by joint.

    One ``<gazebo>`` block per joint carries them, each tag at most once.
    """
    springs: dict[str, Spring] = {}
    for gz in root.findall("gazebo"):
        if gz.find("springStiffness") is None and gz.find("springReference") is None:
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
        if ref in springs:
            raise URDFError(
                f"{source}: {where}: two <gazebo reference='{ref}'> blocks carry spring tags; put "
                "springStiffness and springReference in one block",
                source=source, element=ref,
            )
        k = _spring_value(source, gz, "springStiffness", where)
        q0 = _spring_value(source, gz, "springReference", where)
        k, q0 = (0.0 if k is None else k), (0.0 if q0 is None else q0)
        if k < 0.0:
            raise URDFError(
                f"{source}: {where} stiffness {k!r} N m/rad is negative; a spring needs k >= 0",
                source=source,
                element=ref,
            )
        springs[ref] = Spring(k, q0)
    return springs


def _parse(text: str, source: str, max_joints: int = DEFAULT_MAX_JOINTS) -> ET.Element:
    """Screen ``text`` (see :func:`screen`), parse it, check that its root is ``<robot>``,
    that it nests at most :data:`MAX_NESTING` deep and has at most :data:`MAX_ELEMENTS`
    links and joints and ``max_joints`` moving joints."""
    screen(text, source)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        raise URDFError(f"{source}: not well-formed XML ({err})", source=source) from err
    _check_nesting(source, root)
    _drop_default_namespace(root)
    if root.tag != "robot":
        raise URDFError(f"{source}: root element is <{root.tag}>, expected <robot>", source=source)
    links, joints = root.findall("link"), root.findall("joint")
    if len(links) + len(joints) > MAX_ELEMENTS:
        raise URDFError(f"{source}: {len(links)} links and {len(joints)} joints, more than the {MAX_ELEMENTS} "
                        "accepted", source=source)
    moving = sum(1 for j in joints if j.get("type") in ("revolute", "continuous"))
    if moving > max_joints:
        raise URDFError(f"{source}: {moving} moving joints, more than max_joints = {max_joints} (Pinocchio's data "
                        "for a chain grows fast with its depth: 300 joints take 1.7 GB); pass max_joints= to "
                        "accept more", source=source)
    return root


def _check_nesting(source: str, root: ET.Element) -> None:
    """Refuse elements nested deeper than :data:`MAX_NESTING` (an iterative walk)."""
    stack = [(root, 1)]
    while stack:
        element, depth = stack.pop()
        if depth > MAX_NESTING:
            raise URDFError(f"{source}: elements nest {depth} deep (<{element.tag}>), more than the {MAX_NESTING} a "
                            "URDF needs", source=source, element=element.tag)
        stack.extend((child, depth + 1) for child in element)


def _drop_default_namespace(root: ET.Element) -> None:
    """Read ``<robot xmlns="URI">`` (Drake's URDFs) as the C++ parser does, which ignores
    namespaces: elements of the root's own namespace lose it (in place).  Elements of
    other namespaces (``<drake:joint>``) keep theirs, so they stay unknown and ignored."""
    if not root.tag.startswith("{"):
        return
    prefix = root.tag[: root.tag.index("}") + 1]
    for element in root.iter():
        if isinstance(element.tag, str) and element.tag.startswith(prefix):
            element.tag = element.tag[len(prefix):]


def _links(source: str, root: ET.Element) -> dict[str, ET.Element]:
    """The ``<link>`` elements by name, each named once, with valid inertials, visuals and
    collisions; at least one."""
    links: dict[str, ET.Element] = {}
    for link in root.findall("link"):
        links[_new_name(source, link, "link", links)] = link
        _check_inertial(source, link)
        _check_shapes(source, link)
    if not links:
        raise URDFError(f"{source}: URDF has no <link>", source=source)
    return links


def _joints(
    source: str, root: ET.Element, links: dict[str, ET.Element]
) -> tuple[list[JointInfo], dict[str, str], dict[str, list[str]]]:
    """Check every ``<joint>``; return the moving joints and the tree they make with the fixed ones.

    Returns:
        ``(joints, parent_of, children)``: the moving joints in document order (without
        springs), the parent link of every child link, and the child links of every link.
    """
    parent_of: dict[str, str] = {}
    children: dict[str, list[str]] = {name: [] for name in links}
    joints: list[JointInfo] = []
    seen_joints: set[str] = set()
    for joint in root.findall("joint"):
        name = _new_name(source, joint, "joint", seen_joints)
        seen_joints.add(name)
        jtype = _joint_type(source, joint, name)
        where = f"joint '{name}'"
        for tag in _JOINT_CHILDREN:
            element = _one(source, joint, tag, where)
            if element is not None:
                for attr in _JOINT_NUMBERS.get(tag, ()):
                    _float(source, f"{where} {tag}", attr, element.get(attr), 0.0)
        parent, child = _joint_links(source, joint, where, links, parent_of)
        parent_of[child] = parent
        children[parent].append(child)
        _check_origin(source, joint.find("origin"), where + " origin")
        if jtype != "fixed":
            joints.append(_moving_joint(source, joint, jtype, parent, child))
    return joints, parent_of, children


#: The children a ``<joint>`` has at most once (the C++ parser reads only the first).
_JOINT_CHILDREN = ("origin", "parent", "child", "axis", "limit", "dynamics", "mimic", "calibration",
                   "safety_controller")
#: Numeric attributes of joint children that nothing here uses but the C++ parser reads
#: (a text it cannot read fails the whole model): checked to name them.
_JOINT_NUMBERS = {"mimic": ("multiplier", "offset"), "calibration": ("rising", "falling"),
                  "safety_controller": ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity")}
#: Shapes of ``<geometry>`` and their numeric attributes: (attribute, count, required).
#: urdfdom drops a visual whose shape lacks a required one.
_SHAPES: dict[str, tuple[tuple[str, int, bool], ...]] = {
    "box": (("size", 3, True),), "cylinder": (("radius", 1, True), ("length", 1, True)),
    "sphere": (("radius", 1, True),), "capsule": (("radius", 1, True), ("length", 1, True)),
    "mesh": (("scale", 3, False),),
}


def _check_shapes(source: str, link: ET.Element) -> None:
    """Check each ``<visual>`` and ``<collision>`` of ``link`` as the C++ parser reads it
    (which drops, with a message no one sees, one that fails): one origin (finite xyz
    [m], rpy [rad]), one geometry of exactly one shape with its sizes [m] (a mesh with
    its file name), a colour of four numbers.  (A material without a name draws all the
    same, so example-robot-data's are accepted.)"""
    name = link.get("name")
    counts = {"visual": 0, "collision": 0}
    for shape_el in link:
        if shape_el.tag not in counts:
            continue
        counts[shape_el.tag] += 1
        label = shape_el.get("name")
        where = f"link '{name}' {shape_el.tag} {counts[shape_el.tag]}" + (f" '{label}'" if label else "")
        _check_origin(source, _one(source, shape_el, "origin", where), where + " origin")
        geometry = _one(source, shape_el, "geometry", where)
        shapes = [] if geometry is None else [g for g in geometry if isinstance(g.tag, str)]
        if len(shapes) != 1:
            found = f"{len(shapes)} shapes ({', '.join(f'<{g.tag}>' for g in shapes)})" if shapes else "no shape"
            raise URDFError(f"{source}: {where} " + ("has no <geometry>" if geometry is None else
                                                     f"geometry has {found}") + "; it needs one",
                            source=source, element=name)
        _check_shape(source, f"{where} {shapes[0].tag}", shapes[0])
        material = _one(source, shape_el, "material", where)
        colour = None if material is None else _one(source, material, "color", where + " material")
        if colour is not None:
            _vector(source, where + " material color", "rgba", colour.get("rgba"), 4, (1.0,) * 4)


def _check_shape(source: str, where: str, shape: ET.Element) -> None:
    """The sizes [m] of one ``<box>``, ``<cylinder>``, ``<sphere>``, ``<capsule>`` or
    ``<mesh>`` (which also needs a file name); other shapes are left to Pinocchio."""
    if shape.tag == "mesh" and not shape.get("filename"):
        raise URDFError(f"{source}: {where} has no filename", source=source, element=where)
    for attr, n, required in _SHAPES.get(shape.tag, ()):
        text = shape.get(attr)
        if text is None and required:
            raise URDFError(f"{source}: {where} has no '{attr}' value", source=source, element=where)
        if n == 1:
            _float(source, where, attr, text, 1.0)
        else:
            _vector(source, where, attr, text, n, (1.0,) * n)


def _new_name(source: str, element: ET.Element, kind: str, seen: Container[str]) -> str:
    """The name of a ``<link>`` or ``<joint>`` (``kind``): present and not among ``seen``."""
    name = element.get("name")
    if not name:
        raise URDFError(f"{source}: a <{kind}> has no name", source=source)
    if name in seen:
        raise URDFError(f"{source}: {kind} '{name}' is defined twice", source=source, element=name)
    return name


def _joint_type(source: str, joint: ET.Element, name: str) -> str:
    """The type of ``joint``, one of :data:`SUPPORTED_JOINT_TYPES`."""
    jtype = joint.get("type")
    if jtype not in SUPPORTED_JOINT_TYPES:
        raise URDFError(
            f"{source}: joint '{name}' has type {jtype!r}; supported types are "
            f"{', '.join(SUPPORTED_JOINT_TYPES)}",
            source=source,
            element=name,
        )
    return jtype


def _joint_links(
    source: str, joint: ET.Element, where: str, links: dict[str, ET.Element], parent_of: dict[str, str]
) -> tuple[str, str]:
    """The ``(parent, child)`` links of ``joint``: both defined, the child not yet any joint's child."""
    name = joint.get("name")

    def link(role: str) -> str:
        element = joint.find(role)
        link_name = None if element is None else element.get("link")
        if link_name is None or link_name not in links:
            raise URDFError(
                f"{source}: {where} names unknown {role} link {link_name!r}",
                source=source,
                element=name,
            )
        return link_name

    parent, child = link("parent"), link("child")
    if child in parent_of:
        raise URDFError(
            f"{source}: link '{child}' is the child of two joints; only trees are supported",
            source=source,
            element=name,
        )
    return parent, child


def _check_origin(source: str, origin: ET.Element | None, where: str) -> None:
    """Check the ``xyz`` [m] and ``rpy`` [rad] of an optional ``<origin>``: three finite numbers each."""
    if origin is not None:
        _vector(source, where, "xyz", origin.get("xyz"), 3, (0.0,) * 3)
        _vector(source, where, "rpy", origin.get("rpy"), 3, (0.0,) * 3)


def _moving_joint(source: str, joint: ET.Element, jtype: str, parent: str, child: str) -> JointInfo:
    """The :class:`JointInfo` (no spring yet) of a revolute or continuous ``joint``."""
    name = joint.get("name") or ""
    where = f"joint '{name}'"
    axis = _axis(source, joint, where)
    lower, upper = _limits(source, joint, where, jtype)
    damping, friction = _dynamics(source, joint, where)
    return JointInfo(name, jtype, parent, child, axis, lower, upper, damping, friction, None)


def _axis(source: str, joint: ET.Element, where: str) -> tuple[float, float, float]:
    """The unit axis of ``joint`` (default x); a zero axis is refused."""
    axis_el = joint.find("axis")
    axis = _vector(source, where, "axis", None if axis_el is None else axis_el.get("xyz"), 3, (1.0, 0.0, 0.0))
    norm = math.sqrt(sum(a * a for a in axis))
    if norm < 1e-12:
        raise URDFError(f"{source}: {where} has a zero axis", source=source, element=joint.get("name"))
    x, y, z = (a / norm for a in axis)
    return x, y, z


def _limits(source: str, joint: ET.Element, where: str, jtype: str) -> tuple[float, float]:
    """``(lower, upper)`` [rad]: a revolute joint's ``<limit>``, ``(-inf, inf)`` for a continuous one.

    A revolute joint must have a ``<limit>`` with ``effort`` [N m] and ``velocity``
    [rad/s] (the URDF parser requires them), finite numbers where given (they are not used).
    """
    limit = joint.find("limit")
    lower, upper = -math.inf, math.inf
    if jtype == "revolute":
        if limit is None:
            raise URDFError(
                f"{source}: {where} is revolute but has no <limit> (use type 'continuous' for an unbounded joint)",
                source=source,
                element=joint.get("name"),
            )
        lower = _float(source, where + " limit", "lower", limit.get("lower"), 0.0)
        upper = _float(source, where + " limit", "upper", limit.get("upper"), 0.0)
        if lower > upper:
            raise URDFError(
                f"{source}: {where} limit lower={limit.get('lower')!r} is above upper={limit.get('upper')!r} "
                f"({lower:g} > {upper:g} rad); expected lower <= upper",
                source=source, element=joint.get("name"),
            )
    if limit is not None:
        for attr in ("effort", "velocity"):
            _float(source, where + " limit", attr, limit.get(attr), None if jtype == "revolute" else 0.0)
    return lower, upper


def _dynamics(source: str, joint: ET.Element, where: str) -> tuple[float, float]:
    """``(damping [N m s/rad], friction [N m])`` from ``<dynamics>`` (default 0); damping must be >= 0."""
    dyn = joint.find("dynamics")
    damping = _float(source, where + " dynamics", "damping", None if dyn is None else dyn.get("damping"), 0.0)
    friction = _float(source, where + " dynamics", "friction", None if dyn is None else dyn.get("friction"), 0.0)
    if damping < 0.0:
        raise URDFError(
            f"{source}: {where} damping {damping!r} N m s/rad is negative; expected >= 0",
            source=source,
            element=joint.get("name"),
        )
    return damping, friction


def _root_link(source: str, links: dict[str, ET.Element], parent_of: dict[str, str]) -> str:
    """The one link that is no joint's child."""
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        raise URDFError(
            f"{source}: expected one root link, found {len(roots)} ({', '.join(roots[:5])})",
            source=source,
        )
    return roots[0]


def _require_moving_joint(source: str, joints: list[JointInfo]) -> None:
    """Refuse a URDF with no revolute or continuous joint."""
    if not joints:
        raise URDFError(f"{source}: URDF has no revolute or continuous joint; nothing can move", source=source)


def _tip_link(source: str, links: dict[str, ET.Element], children: dict[str, list[str]], root_link: str) -> str:
    """The last leaf link of the longest chain from ``root_link``; every link must be reachable from it."""
    # Depth of every link (iterative, so a deep chain cannot overflow the stack).
    depth = {root_link: 0}
    order = [root_link]
    for name in order:
        for child in children[name]:
            depth[child] = depth[name] + 1
            order.append(child)
    unreachable = [name for name in links if name not in depth]
    if unreachable:
        raise URDFError(
            f"{source}: link(s) {', '.join(unreachable[:5])} cannot be reached from the root link "
            f"'{root_link}' (a loop of joints?)",
            source=source,
            element=unreachable[0],
        )
    leaves = [name for name in order if not children[name]]
    position = {name: i for i, name in enumerate(order)}  # not order.index: linear per call
    return max(leaves, key=lambda n: (depth[n], position[n]))


def _with_springs(source: str, root: ET.Element, joints: list[JointInfo]) -> list[JointInfo]:
    """``joints`` with the springs of the Gazebo extension tags (see :func:`_springs`)."""
    springs = _springs(source, root, {j.name for j in joints})
    return [replace(j, spring=springs.get(j.name)) for j in joints]


def _warn(message: str) -> None:
    """A :class:`URDFWarning` from :func:`read_urdf`, shown at the caller of ``load_arm``."""
    warnings.warn(message, URDFWarning, stacklevel=6)  # this, the check, read_urdf, _build, load_arm
    # (deeper checks, such as an inertial's, point a frame or two further in: cosmetic)


def _warn_friction(source: str, joints: list[JointInfo]) -> None:
    """Warn (:class:`URDFWarning`) for each joint whose Coulomb friction [N m] will be ignored."""
    for j in joints:
        if j.friction != 0.0:
            _warn(f"{source}: joint '{j.name}' has friction {j.friction!r} N m, which a smooth "
                  "simulation cannot honour; it is ignored (damping is kept)")


_LIMITS_NAMED = 4  #: revolute joints named in the limits warning; the rest are counted


def _warn_limits(source: str, joints: list[JointInfo]) -> None:
    """Warn (:class:`URDFWarning`), once per URDF, that the position limits of its
    revolute joints are not enforced: a simulation lets a joint turn past them (they are
    kept in :class:`JointInfo` and the model, and ``twolink info`` shows the type)."""
    limited = [j for j in joints if j.type == "revolute"]
    if not limited:
        return
    named = ", ".join(f"'{j.name}' [{j.lower:g}, {j.upper:g}] rad" for j in limited[:_LIMITS_NAMED])
    more = f" and {len(limited) - _LIMITS_NAMED} more" if len(limited) > _LIMITS_NAMED else ""
    _warn(f"{source}: the position limits of revolute joint{'s' if len(limited) > 1 else ''} {named}{more} are "
          "not enforced: a simulation lets the joints turn past them")


def _warn_mimic(source: str, root: ET.Element, joints: list[JointInfo]) -> None:
    """Warn (:class:`URDFWarning`) for each moving joint with a ``<mimic>``: the coupling is
    not modelled, so the joint moves on its own (one more degree of freedom than the
    robot has).  A warning, not a refusal: the rest of the arm is read right, and a
    user who fixes or couples the joint knows which one it is."""
    moving = {j.name for j in joints}
    for joint in root.findall("joint"):
        mimic = joint.find("mimic")
        if mimic is not None and joint.get("name") in moving:
            _warn(f"{source}: joint '{joint.get('name')}' has <mimic joint={mimic.get('joint')!r}>, which is "
                  "ignored: coupled joints are not modelled, so it moves as an independent joint")


def _pinocchio_text(root: ET.Element) -> str:
    """The URDF rewritten for Pinocchio (``root`` is changed in place).

    Continuous joints become revolute with a placeholder limit of 0 rad both ways
    (the model's position limits are reset to +-inf after parsing).
    """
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
    return ET.tostring(root, encoding="unicode")


#: The link a URDF may name as a parent without declaring it: the fixed world frame
#: (Drake's, Gazebo's and ROS tutorials' convention).
WORLD_LINK = "world"


def _declare_world(root: ET.Element, links: dict[str, ET.Element]) -> bool:
    """Declare :data:`WORLD_LINK` (a link with no inertia, in place) when joints name it as
    a parent but the URDF does not declare it, and no joint names it as a child.  Returns
    whether it did."""
    if WORLD_LINK in links:
        return False
    roles = [(role, j.find(role)) for j in root.findall("joint") for role in ("parent", "child")]
    named = {role for role, el in roles if el is not None and el.get("link") == WORLD_LINK}
    if named != {"parent"}:
        return False
    world = ET.Element("link", {"name": WORLD_LINK})
    root.insert(0, world)
    links[WORLD_LINK] = world
    return True


def read_urdf(text: str, source: str, *, max_joints: int = DEFAULT_MAX_JOINTS,
              package_dirs: Sequence[str | os.PathLike[str]] = ()) -> URDFDescription:
    """Screen, parse and validate URDF ``text``; ``source`` names it in messages.

    ``max_joints`` caps the moving joints (:data:`DEFAULT_MAX_JOINTS`), checked before
    Pinocchio sees the text.  Meshes are resolved inside ``package_dirs`` only (see
    :func:`~twolink_pin.urdf_io.meshes.resolve_mesh`); a visual whose mesh is not is left
    out, with a warning.  A
    parent link ``world`` that the URDF does not declare is the fixed world frame.

    Raises:
        URDFError: the text is unsafe, malformed, or describes what the library refuses.

    Warns:
        URDFWarning: content that is read but not honoured (friction, revolute limits,
            ``<mimic>``, a mesh outside the package folders).
    """
    root = _parse(text, source, max_joints)
    links = _links(source, root)
    implicit_world = _declare_world(root, links)
    joints, parent_of, children = _joints(source, root, links)
    root_link = _root_link(source, links, parent_of)
    _require_moving_joint(source, joints)
    tip_link = _tip_link(source, links, children, root_link)
    joints = _with_springs(source, root, joints)
    _warn_friction(source, joints)
    _warn_limits(source, joints)
    _warn_mimic(source, root, joints)
    mesh_files = tuple(m.get("filename", "") for link in links.values() for m in link.iter("mesh"))
    for message in resolve_meshes(root, package_dirs):
        _warn(f"{source}: {message}")
    return URDFDescription(
        source=source,
        text=text,
        pinocchio_text=_pinocchio_text(root),
        robot_name=root.get("name") or "",
        joints=tuple(joints),
        root_link=root_link,
        tip_link=tip_link,
        mesh_files=mesh_files,
        implicit_world=implicit_world,
    )
