r"""The meshcat scene of an arm: its URDF visuals hung on a tree of joint nodes.

Every moving joint ``j`` of the Pinocchio model gets one scene node, nested under its
parent joint's node, whose transform is the joint's placement relative to its parent,
``liMi[j](q)`` (so a node's world placement is the product along the chain,
``oMi[j] = oMi[parent(j)] liMi[j]``).  The URDF visual geometries hang under the node
of their parent joint with the fixed placement Pinocchio gives them (``jMg``, mesh
scale included).  Moving the arm therefore needs only one transform per joint, and for
a revolute joint only its rotation changes, so interpolating the keyframes' quaternions
(slerp) is exactly linear interpolation of the joint angle.

On top of the arm: a coil on each joint with a spring (stiffness > 0), drawn around the
joint axis and coloured by its torque ``-k (q - q0)`` (blue negative, grey zero, red
positive), and the tip's path.  Lengths are [m], in the world frame of the arm (z up,
gravity along -z).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from twolink_pin.checks import FloatArray
from twolink_pin.errors import TrajectoryMismatchError, VizError
from twolink_pin.model.arm import Arm

ROOT = "/meshcat/arm"
TRAIL_PATH = "/meshcat/overlay/tip_trail"
TIME_PATH = "/meshcat/overlay/time"
NEUTRAL_COIL = np.array([0.55, 0.55, 0.55])
POSITIVE_COIL = np.array([0.85, 0.10, 0.10])
NEGATIVE_COIL = np.array([0.10, 0.30, 0.90])
TRAIL_COLOUR = 0x2E8B57  # sea green: unlike any link colour


def _safe(name: str) -> str:
    """A scene-path element: no slashes, nothing meshcat would split or mangle."""
    return re.sub(r"[^A-Za-z0-9_.\-]", "_", name) or "_"


@dataclass(frozen=True)
class Command:
    """One meshcat command, lowered (plain dicts/lists/bytes, msgpack-ready)."""

    type: str
    path: str
    data: dict


def set_object(path: str, obj: mg.Object) -> Command:
    """The command that puts ``obj`` (a meshcat object) at the scene node ``path``."""
    return Command("set_object", path, {"type": "set_object", "path": path, "object": obj.lower()})


def set_transform(path: str, matrix: ArrayLike) -> Command:
    """The command that sets the node ``path``'s 4x4 homogeneous transform (translation in [m])."""
    m = np.asarray(matrix, dtype=float)
    return Command("set_transform", path,
                   {"type": "set_transform", "path": path, "matrix": [float(x) for x in m.T.flatten()]})


def set_property(path: str, key: str, value: object) -> Command:
    """The command that sets one property (``visible``, ``color`` ...) of the node ``path``."""
    return Command("set_property", path, {"type": "set_property", "path": path, "property": key, "value": value})


def _hex(rgba: Sequence[float] | FloatArray) -> int:
    r, g, b = (round(255 * min(max(float(c), 0.0), 1.0)) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def _material(rgba: Sequence[float] | FloatArray) -> mg.MeshPhongMaterial:
    opacity = float(rgba[3]) if len(rgba) > 3 else 1.0
    return mg.MeshPhongMaterial(color=_hex(rgba), opacity=opacity, transparent=opacity < 1.0)


class _MeshFile(mg.Geometry):
    """A mesh file's bytes or text for the browser's loaders (meshcat's current
    ``_meshfile_geometry`` form; its Python classes still emit the deprecated one)."""

    def __init__(self, contents: object, mesh_format: str) -> None:
        super().__init__()
        self.contents = contents
        self.mesh_format = mesh_format

    def lower(self, object_data: object) -> dict:
        return {"type": "_meshfile_geometry", "uuid": self.uuid, "format": self.mesh_format, "data": self.contents}


def _mesh_geometry(path: str) -> mg.Geometry:
    suffix = Path(path).suffix.lower()
    loaders = {".stl": mg.StlMeshGeometry, ".dae": mg.DaeMeshGeometry, ".obj": mg.ObjMeshGeometry}
    if suffix not in loaders:
        raise VizError(f"visual mesh {path}: unsupported format {suffix!r}; expected .stl, .dae or .obj")
    try:
        base = loaders[suffix].from_file(path)
    except (OSError, UnicodeDecodeError) as err:
        raise VizError(f"cannot read the visual mesh {path}: {err}") from err
    return _MeshFile(base.contents, base.mesh_format)


_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])  # three.js cylinders lie along y


def _geometry(obj: pin.GeometryObject) -> tuple[mg.Geometry, FloatArray]:
    """The meshcat geometry of a Pinocchio visual and the extra local transform it needs."""
    g = obj.geometry
    kind = type(g).__name__
    extra = np.eye(4)
    if kind == "Box":
        return mg.Box(list(2.0 * np.asarray(g.halfSide))), extra
    if kind == "Sphere":
        return mg.Sphere(float(g.radius)), extra
    if kind == "Cylinder":
        return mg.Cylinder(2.0 * float(g.halfLength), float(g.radius)), _Y_TO_Z
    if kind == "Capsule":  # drawn as its cylinder; the caps are a small difference
        return mg.Cylinder(2.0 * float(g.halfLength) + 2.0 * float(g.radius), float(g.radius)), _Y_TO_Z
    if obj.meshPath:
        extra = np.diag(list(np.asarray(obj.meshScale, dtype=float)) + [1.0])
        return _mesh_geometry(obj.meshPath), extra
    raise VizError(f"visual {obj.name!r}: geometry type {kind} is not supported (box, sphere, cylinder, mesh)")


def coil_geometry(radius: float, length: float, turns: int = 5, wire: float | None = None,
                  segments: int = 240, sides: int = 8) -> mg.TriangularMeshGeometry:
    """A helical tube around the local z axis, centred at the origin: ``turns`` turns of
    the given coil ``radius`` [m] over ``length`` [m], wire radius ``wire`` [m]."""
    wire = radius * 0.14 if wire is None else wire
    s = np.linspace(0.0, 1.0, segments)
    angle = 2.0 * np.pi * turns * s
    centre = np.stack([radius * np.cos(angle), radius * np.sin(angle), length * (s - 0.5)], axis=1)
    tangent = np.gradient(centre, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)], axis=1)
    binormal = np.cross(tangent, normal)
    phi = 2.0 * np.pi * np.arange(sides) / sides
    ring = (np.cos(phi)[None, :, None] * normal[:, None, :] + np.sin(phi)[None, :, None] * binormal[:, None, :])
    vertices = (centre[:, None, :] + wire * ring).reshape(-1, 3)
    faces = []
    for i in range(segments - 1):
        for j in range(sides):
            a, b = i * sides + j, i * sides + (j + 1) % sides
            c, d = a + sides, b + sides
            faces += [(a, c, b), (b, c, d)]
    return mg.TriangularMeshGeometry(vertices, np.array(faces))


def coil_colour(torque: ArrayLike, scale: float) -> FloatArray:
    """RGB in [0, 1] for spring torques [N m]: grey at 0, blending to red at ``+scale``
    and to blue at ``-scale`` (clipped beyond).  Shape ``(..., 3)``."""
    tau = np.asarray(torque, dtype=float)
    s = np.clip(tau / scale, -1.0, 1.0)[..., None] if scale > 0 else np.zeros(tau.shape + (1,))
    target = np.where(s >= 0, POSITIVE_COIL, NEGATIVE_COIL)
    return NEUTRAL_COIL + np.abs(s) * (target - NEUTRAL_COIL)


def _rotation_z_to(axis: ArrayLike) -> FloatArray:
    """4x4 rotation taking local z onto the unit vector ``axis``."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    z = np.array([0.0, 0.0, 1.0])
    out = np.eye(4)
    v, c = np.cross(z, a), float(np.dot(z, a))
    if np.linalg.norm(v) < 1e-12:
        out[:3, :3] = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
        return out
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    out[:3, :3] = np.eye(3) + vx + vx @ vx / (1.0 + c)
    return out


class ArmScene:
    """The scene of one arm: the commands that build it and the joint transforms that move it.

    Attributes:
        arm: The arm.
        joint_paths: Scene path of each Pinocchio joint ``1 .. njoints-1`` (its node).
        coil_paths: ``{joint index (0-based, as in q): path of the coil's mesh}``, one per spring.
        reach: A length scale of the arm [m]: the largest distance from the first joint of
            a joint, the tip, or (from the world origin) a visual's bounding sphere, at
            q = 0 (at least 0.1).  It sizes the coils and places the camera.
    """

    def __init__(self, arm: Arm) -> None:
        self.arm = arm
        model = arm.model
        if model.nq != model.nv:
            raise VizError(f"arm {arm.source}: nq = {model.nq} != nv = {model.nv}; only plain joints can be drawn")
        names = [_safe(n) for n in model.names]
        paths = [ROOT]
        for j in range(1, model.njoints):
            paths.append(f"{paths[model.parents[j]]}/{names[j]}")
        self._node_paths = paths
        self.joint_paths = tuple(paths[1:])
        points = arm.joint_positions(np.zeros(arm.nv))
        self.reach = max(0.1, float(np.max(np.linalg.norm(points - points[0], axis=1))))
        self._data = model.createData()
        self.commands: list[Command] = []
        self._build_visuals()  # may enlarge reach to the visuals' extent
        self.coil_paths = self._build_coils()
        self.tip_frame = arm.tip_frame

    # ------------------------------------------------------------------ building
    def _build_visuals(self) -> None:
        arm = self.arm
        try:
            geom_model = pin.buildGeomFromUrdfString(
                arm.model, arm.pinocchio_urdf, pin.GeometryType.VISUAL, package_dirs=list(arm.package_dirs)
            )
        except (RuntimeError, ValueError) as err:
            raise VizError(f"arm {arm.source}: Pinocchio could not build its visuals: {err}") from err
        geom_data = geom_model.createData()
        pin.forwardKinematics(arm.model, self._data, np.zeros(arm.model.nq))
        pin.updateGeometryPlacements(arm.model, self._data, geom_model, geom_data)
        seen: set[str] = set()
        for k, obj in enumerate(geom_model.geometryObjects):
            obj.geometry.computeLocalAABB()
            scale = float(np.max(np.abs(obj.meshScale))) if obj.meshPath else 1.0
            extent = float(np.linalg.norm(geom_data.oMg[k].translation)) + scale * float(obj.geometry.aabb_radius)
            if np.isfinite(extent):
                self.reach = max(self.reach, extent)
            geometry, extra = _geometry(obj)
            name = _safe(obj.name)
            while name in seen:
                name += "_"
            seen.add(name)
            path = f"{self._node_paths[obj.parentJoint]}/visuals/{name}"
            colour = np.asarray(obj.meshColor, dtype=float)
            self.commands.append(set_object(path, mg.Mesh(geometry, _material(colour))))
            self.commands.append(set_transform(path, np.asarray(obj.placement.homogeneous) @ extra))
        # The joint nodes' static part (q = 0) so the scene is drawn before any motion.
        for path, local in zip(self.joint_paths, self.local_transforms(np.zeros((1, arm.nv)))[0]):
            self.commands.append(set_transform(path, local))

    def _build_coils(self) -> dict[int, str]:
        arm = self.arm
        model = arm.model
        out: dict[int, str] = {}
        geometry = coil_geometry(radius=0.06 * self.reach, length=0.08 * self.reach)
        for i, k in enumerate(arm.stiffness):
            if k <= 0.0:
                continue
            j = model.getJointId(arm.joint_names[i])
            parent = self._node_paths[model.parents[j]]
            node = f"{parent}/springs/{_safe(arm.joint_names[i])}"
            mesh_path = f"{node}/<object>"
            placement = np.asarray(model.jointPlacements[j].homogeneous) @ _rotation_z_to(arm.joint_axes[i])
            self.commands.append(set_object(node, mg.Mesh(geometry, _material(list(NEUTRAL_COIL) + [1.0]))))
            self.commands.append(set_transform(node, placement))
            out[i] = mesh_path
        return out

    def view_direction(self) -> FloatArray:
        """Unit vector from the origin to the camera (world frame).

        A planar arm (all joint axes parallel at q = 0) is seen along its axis, from the
        side of world -y (of +x for an axis along x); any other
        arm from a three-quarter view."""
        model, data = self.arm.model, self._data
        pin.forwardKinematics(model, data, np.zeros(model.nq))
        axes = []
        for i, name in enumerate(self.arm.joint_names):
            j = model.getJointId(name)
            axes.append(data.oMi[j].rotation @ np.asarray(self.arm.joint_axes[i], dtype=float))
        axes = [a / np.linalg.norm(a) for a in axes if np.linalg.norm(a) > 0]
        if axes and all(abs(float(np.dot(a, axes[0]))) > 1 - 1e-9 for a in axes):
            n = axes[0]
            if abs(n[1]) > 1e-9:
                n = n if n[1] < 0 else -n
            elif abs(n[0]) > 1e-9:
                n = n if n[0] > 0 else -n
            else:  # a horizontal arm turning about z: look down on it
                n = np.array([0.0, -0.3, 1.0])
            n = n + np.array([0.0, 0.0, 0.1])
        else:
            n = np.array([1.0, -1.2, 0.6])
        return n / np.linalg.norm(n)

    def view_commands(self) -> list[Command]:
        """Camera on :meth:`view_direction` at 1.6 reach, a light background, the grid
        hidden (arms swing below z = 0)."""
        p = 1.6 * self.reach * self.view_direction()
        return [
            # meshcat's camera lives in a y-up frame: (x, y, z)_three = (x, z, -y)_world
            set_property("/Cameras/default/rotated/<object>", "position", [float(p[0]), float(p[2]), float(-p[1])]),
            set_property("/Background", "top_color", [1.0, 1.0, 1.0]),
            set_property("/Background", "bottom_color", [0.82, 0.84, 0.88]),
            set_property("/Grid", "visible", False),
        ]

    def label_placement(self) -> FloatArray:
        """4x4 world placement of a text label at the top left of the view, facing the camera."""
        n = self.view_direction()
        right = np.cross([0.0, 0.0, 1.0], n)
        right = right / np.linalg.norm(right) if np.linalg.norm(right) > 1e-9 else np.array([1.0, 0.0, 0.0])
        up = np.cross(n, right)
        out = np.eye(4)
        out[:3, :3] = np.column_stack([right, up, n])
        out[:3, 3] = self.reach * (-1.1 * right + 0.95 * up + 0.1 * n)
        return out

    # ------------------------------------------------------------------ motion
    def check_trajectory(self, joint_names: Sequence[str], nv: int) -> None:
        """Refuse a trajectory whose joints are not this arm's (names, order and count)."""
        expected = tuple(self.arm.joint_names)
        got = tuple(joint_names)
        if nv != len(expected) or (got and got != expected):
            raise TrajectoryMismatchError(
                f"the trajectory's joints {list(got) or nv} do not match the arm {self.arm.source}'s "
                f"joints {list(expected)}",
                expected=expected, got=got,
            )

    def local_transforms(self, q: ArrayLike) -> FloatArray:
        """``liMi`` of every moving joint at each configuration: ``(N, njoints-1, 4, 4)`` for ``q (N, nq)``."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        model, data = self.arm.model, self._data
        out = np.empty((q.shape[0], model.njoints - 1, 4, 4))
        for n, qn in enumerate(q):
            pin.forwardKinematics(model, data, qn)
            for j in range(1, model.njoints):
                out[n, j - 1] = data.liMi[j].homogeneous
        return out

    def tip_positions(self, q: ArrayLike) -> FloatArray:
        """World position [m] of the tip frame at each configuration: ``(N, 3)``."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        model, data = self.arm.model, self._data
        fid = model.getFrameId(self.tip_frame)
        out = np.empty((q.shape[0], 3))
        for n, qn in enumerate(q):
            pin.forwardKinematics(model, data, qn)
            out[n] = pin.updateFramePlacement(model, data, fid).translation
        return out

    def spring_torques(self, q: ArrayLike) -> FloatArray:
        """Torque ``-k (q - q0)`` [N m] of each spring: ``(N, nv)``."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        return -self.arm.stiffness * (q - self.arm.rest_angles)

    def torque_scale(self, q: ArrayLike) -> float:
        """The |spring torque| [N m] drawn fully red/blue: the largest over ``q``."""
        tau = self.spring_torques(q)
        return float(np.max(np.abs(tau))) if tau.size else 0.0


def trail_object(points: ArrayLike, colour: int = TRAIL_COLOUR) -> mg.Line:
    """The tip's path as a line through ``points (M, 3)`` [m]."""
    pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    return mg.Line(mg.PointsGeometry(pts.T), mg.LineBasicMaterial(color=colour, linewidth=2))


def text_object(text: str, width: float) -> dict:
    """A lowered meshcat object: ``text`` drawn on a square plane ``width`` [m] wide in
    its local x-y plane, facing +z.  Returned as the ``object`` of a set_object."""
    uid = [f"{abs(hash((text, width, i))) & 0xFFFFFFFF:08x}-0000-4000-8000-000000000000" for i in range(4)]
    return {
        "metadata": {"version": 4.5, "type": "Object"},
        "geometries": [{"uuid": uid[0], "type": "PlaneGeometry", "width": width, "height": width}],
        "textures": [{"uuid": uid[1], "type": "_text", "text": text, "font_size": 64, "font_face": "sans-serif"}],
        "materials": [{"uuid": uid[2], "type": "MeshBasicMaterial", "map": uid[1], "transparent": True,
                       "side": 2, "color": 0xFFFFFF}],
        "object": {"uuid": uid[3], "type": "Mesh", "geometry": uid[0], "material": uid[2],
                   "matrix": [float(x) for x in np.eye(4).flatten()]},
    }


def text_command(path: str, text: str, width: float) -> Command:
    """The command that puts :func:`text_object` (``text`` on a plane ``width`` [m] wide) at ``path``."""
    return Command("set_object", path, {"type": "set_object", "path": path, "object": text_object(text, width)})

