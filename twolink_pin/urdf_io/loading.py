"""Building an :class:`~twolink_pin.model.arm.Arm` from a URDF file, URDF text, parameters or
a robot shipped by example-robot-data (``"erd:NAME"``)."""

from __future__ import annotations

import glob
import importlib.metadata
import math
import os
import re
import stat
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import TwoLinkError, URDFError
from ..model.arm import Arm
from ..model.parameters import Spring, TwoLinkParameters
from ..model.passive import (
    DampingArg,
    SpringsArg,
    resolve_damping,
    resolve_gravity,
    resolve_springs,
)
from ._native_output import capture_stderr
from .reader import DEFAULT_MAX_JOINTS, MAX_URDF_BYTES, read_urdf, triangle_violation
from .writer import twolink_urdf

DEFAULT_GRAVITY = 9.81  # [m/s^2], for a URDF (which carries no gravity)

Source = str | os.PathLike | TwoLinkParameters


def example_robot_data_dir() -> Path:
    """The ``robots`` folder of the installed example-robot-data package."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as err:
        raise URDFError(
            "example-robot-data is not installed; 'pip install example-robot-data' to use erd: sources",
            source="erd:",
        ) from err
    path = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not path.is_dir():
        raise URDFError(f"example-robot-data has no robots folder at {path}", source="erd:")
    return path


def example_robot_names() -> list[str]:
    """Names accepted after ``erd:`` (URDF file stems of example-robot-data)."""
    return sorted({p.stem for p in example_robot_data_dir().glob("*/urdf/*.urdf")})


#: What a robot name of example-robot-data may hold: it is a file stem, taken literally.
ROBOT_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*")


def _find_erd(name: str) -> Path:
    if not ROBOT_NAME.fullmatch(name) or ".." in name:
        raise URDFError(f"erd:{name}: a robot name is letters, digits and _ . + - (taken literally, not a pattern); "
                        "see example_robot_names()", source=f"erd:{name}")
    robots = example_robot_data_dir()
    stem = glob.escape(name)
    candidates = sorted(robots.glob(f"*/urdf/{stem}.urdf")) or sorted(robots.glob(f"*/urdf/{stem}_robot.urdf"))
    if not candidates:
        names = example_robot_names()
        close = [n for n in names if name.lower() in n.lower()][:8]
        if close:
            hint = f"; similar: {', '.join(close)}"
        else:
            hint = f"; {len(names)} robots are available (e.g. {', '.join(names[:6])})"
        raise URDFError(f"erd:{name}: no such robot in example-robot-data{hint}", source=f"erd:{name}")
    return candidates[0]


def _read_text(path: Path, label: str, limit: int = MAX_URDF_BYTES) -> str:
    """A URDF file's text, checked before it is read: a regular file (not a FIFO, a
    device or a folder) of at most ``limit`` bytes, read to at most ``limit`` bytes."""
    try:
        info = path.stat()
    except FileNotFoundError as err:
        raise URDFError(f"{label}: no such file", source=label) from err
    except OSError as err:
        raise URDFError(f"{label}: cannot be read ({err.strerror})", source=label) from err
    if stat.S_ISDIR(info.st_mode):
        raise URDFError(f"{label}: is a directory, expected a URDF file", source=label)
    if not stat.S_ISREG(info.st_mode):
        raise URDFError(f"{label}: is not a regular file (a pipe, socket or device?), expected a URDF file",
                        source=label)
    if info.st_size > limit:
        raise URDFError(f"{label}: is {info.st_size} bytes, larger than the {limit} bytes a URDF may have",
                        source=label)
    try:
        with path.open("rb") as fh:
            data = fh.read(limit + 1)  # a file that grew since the check is still bounded
    except OSError as err:
        raise URDFError(f"{label}: cannot be read ({err.strerror})", source=label) from err
    if len(data) > limit:
        raise URDFError(f"{label}: is larger than the {limit} bytes a URDF may have", source=label)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise URDFError(f"{label}: is not UTF-8 text (byte {err.start})", source=label) from err


def _build(
    text: str,
    label: str,
    *,
    springs: SpringsArg,
    damping: DampingArg,
    gravity: float,
    parameters: TwoLinkParameters | None,
    package_dirs: Sequence[str],
    max_joints: int = DEFAULT_MAX_JOINTS,
) -> Arm:
    desc = read_urdf(text, label, max_joints=max_joints, package_dirs=package_dirs)
    try:
        with capture_stderr() as printed:
            model = pin.buildModelFromXML(desc.pinocchio_text)
    except Exception as err:  # Pinocchio raises ValueError/RuntimeError from C++
        detail = " ".join(printed.text.split()) if printed.text else str(err)
        detail = re.sub(r"\s*at line \d+ in \S+", "", detail)
        raise URDFError(f"{label}: Pinocchio could not build the model ({detail})", source=label) from err
    if model.nq != model.nv:
        raise URDFError(
            f"{label}: the model has {model.nq} coordinates for {model.nv} velocities; "
            "only revolute and continuous joints with one plain angle are supported",
            source=label,
        )
    _check_derived_quantities(model, label)
    _check_bodies(model, label)
    by_name = {j.name: j for j in desc.joints}
    names = [model.names[i] for i in range(1, model.njoints)]
    infos = [by_name[n] for n in names]
    model.lowerPositionLimit = np.array([j.lower for j in infos], dtype=float)
    model.upperPositionLimit = np.array([j.upper for j in infos], dtype=float)
    tip = desc.tip_link if model.existFrame(desc.tip_link) else model.frames[len(model.frames) - 1].name
    arm = Arm(
        model=model,
        urdf=text,
        pinocchio_urdf=desc.pinocchio_text,
        joint_names=names,
        joint_types=[j.type for j in infos],
        joint_axes=[j.axis for j in infos],
        springs=resolve_springs(names, [j.spring or Spring(0.0) for j in infos], springs),
        damping=resolve_damping(names, [j.damping for j in infos], damping),
        gravity=gravity,
        tip_frame=tip,
        source=label,
        parameters=parameters,
        package_dirs=package_dirs,
    )
    arm.check_parameters()
    return arm


def _check_derived_quantities(model: pin.Model, label: str) -> None:
    """Refuse a model whose finite inputs give non-finite results (masses or inertias
    near the largest float overflow in the mass matrix or the gravity torque)."""
    data = model.createData()
    q = pin.neutral(model)
    total = float(pin.computeTotalMass(model))
    mass_matrix = pin.crba(model, data, q)
    gravity = pin.computeGeneralizedGravity(model, data, q)
    if math.isfinite(total) and np.all(np.isfinite(mass_matrix)) and np.all(np.isfinite(gravity)):
        return
    heaviest = max(range(1, model.njoints), key=lambda i: model.inertias[i].mass)
    raise URDFError(
        f"{label}: the masses and inertias overflow (total mass {total:g} kg; the mass matrix or the gravity torque "
        f"is not finite): link of joint '{model.names[heaviest]}' carries {model.inertias[heaviest].mass:g} kg",
        source=label, element=model.names[heaviest])


def _check_bodies(model: pin.Model, label: str) -> None:
    """Refuse a model in which a joint moves a body (its links, fixed children merged, as
    Pinocchio simulates it) whose principal moments of inertia violate the triangle
    inequality: the dynamics would be those of a body that cannot exist."""
    for j in range(1, model.njoints):
        moments = triangle_violation(model.inertias[j].inertia)
        if moments is not None:
            i1, i2, i3 = moments
            raise URDFError(
                f"{label}: the body joint '{model.names[j]}' moves (its links, fixed children merged) has principal "
                f"moments of inertia {i1:.6g}, {i2:.6g}, {i3:.6g} kg m^2, and {i1:.6g} + {i2:.6g} < {i3:.6g}: "
                "no rigid body has such an inertia (the triangle inequality); check the links' <inertia>",
                source=label, element=model.names[j])


def load_arm(
    source: Source,
    *,
    springs: SpringsArg = None,
    damping: DampingArg = None,
    gravity: float | None = None,
    max_joints: int = DEFAULT_MAX_JOINTS,
    package_dirs: Sequence[str | os.PathLike[str]] = (),
) -> Arm:
    """Build an :class:`Arm` from a URDF path, URDF text, parameters or ``"erd:NAME"``.

    Args:
        source: A path to a ``.urdf`` file; URDF text (a string starting with ``<``);
            a :class:`TwoLinkParameters` (the planar arm, written to URDF by
            :func:`~twolink_pin.urdf_io.writer.twolink_urdf`); or ``"erd:NAME"`` for a robot
            shipped by example-robot-data (``erd:double_pendulum_simple``, ``erd:ur5``).
        springs: Overrides of the URDF's spring tags: a mapping joint name ->
            :class:`Spring` (or stiffness [N m/rad], or ``None`` for none), or a
            sequence with one entry per joint.
        damping: Overrides of ``<dynamics damping>`` [N m s/rad], mapping or sequence.
        gravity: Magnitude of gravity along world -z [m/s^2]. Defaults to the
            parameters' ``g``, or 9.81 for a URDF.
        max_joints: The most moving joints a URDF may have (default 128, about 100 MB of
            Pinocchio data at most; 300 joints take 1.7 GB), checked before Pinocchio
            sees the text.
        package_dirs: Folders where the URDF's meshes may be (``package://PKG/PATH`` is
            ``DIR/PKG/PATH``), searched after the URDF file's own folder (or
            example-robot-data's). Meshes are read only inside these folders, never through
            ``..`` or a symbolic link out of them; a visual whose mesh is elsewhere is left
            out with a :class:`~twolink_pin.errors.URDFWarning`.

    Raises:
        URDFError: the URDF is missing, unsafe, malformed or unsupported; says a thing
            twice (two spring blocks for a joint, two ``<limit>``); or describes what
            cannot exist (lower limit above upper, a non-finite origin, a moved body whose
            inertia breaks the triangle inequality, masses that overflow).
        ParameterError: an override is invalid, or the arm's mass matrix is singular.

    Warns:
        URDFWarning: what is read but not honoured: joint friction, ``<mimic>`` (the joint
            moves on its own), a link's own impossible inertia inside a physical body, a
            mesh outside the package folders (that visual is left out).
    """
    g = None if gravity is None else resolve_gravity(gravity)
    if isinstance(source, TwoLinkParameters):
        params = source if g is None else source.replace(g=g)
        text = twolink_urdf(params)
        return _build(text, params.label(), springs=springs, damping=damping,
                      gravity=params.g, parameters=params, package_dirs=())
    if isinstance(source, os.PathLike):
        source = os.fspath(source)
    if not isinstance(source, str):
        raise URDFError(
            f"source must be a URDF path, URDF text, TwoLinkParameters or 'erd:NAME', got {type(source).__name__}",
            source=repr(source)[:60],
        )
    gravity_value = DEFAULT_GRAVITY if g is None else g
    if "\0" in source:
        if source.lstrip().startswith("<"):
            where = "the URDF text"
        else:
            where = f"{source[:60]!r}: the " + ("robot name" if source.startswith("erd:") else "path")
        raise URDFError(f"{where} contains a NUL character (at offset {source.index(chr(0))}); a URDF is text",
                        source=repr(source[:60]))
    extra_dirs = tuple(os.fspath(d) for d in package_dirs)
    if source.lstrip().startswith("<"):
        return _build(source, "<URDF text>", springs=springs, damping=damping,
                      gravity=gravity_value, parameters=None, package_dirs=extra_dirs, max_joints=max_joints)
    if source.startswith("erd:"):
        path = _find_erd(source[4:])
        erd_dirs = (str(example_robot_data_dir().parent.parent), *extra_dirs)
        return _build(_read_text(path, source), source, springs=springs, damping=damping,
                      gravity=gravity_value, parameters=None, package_dirs=erd_dirs,
                      max_joints=max_joints)
    path = Path(source)
    text = _read_text(path, str(path))
    return _build(text, str(path), springs=springs, damping=damping,
                  gravity=gravity_value, parameters=None, package_dirs=(str(path.resolve().parent), *extra_dirs),
                  max_joints=max_joints)


def rebuild_arm(
    *,
    urdf: str,
    source: str,
    parameters: Mapping[str, float] | None,
    stiffness: Sequence[float],
    rest_angles: Sequence[float],
    damping: Sequence[float],
    gravity: float,
) -> Arm:
    """The arm a run was recorded on, from what the run recorded of it.

    From :class:`TwoLinkParameters` when ``parameters`` are given, else from the URDF
    text.  When ``source`` (a path or ``erd:NAME``) still holds the same URDF text, it is
    loaded from there, so ``package://`` meshes resolve as before.  The springs, damping
    and gravity are the recorded ones.

    Raises:
        TwoLinkError: the description cannot be rebuilt (the subclass says why).
    """
    springs = [Spring(k, q0) for k, q0 in zip(stiffness, rest_angles)]

    def load(what: Source) -> Arm:
        return load_arm(what, springs=springs, damping=list(damping), gravity=gravity)

    if parameters is not None:
        return load(TwoLinkParameters(**parameters))
    on_disk = bool(source) and not source.startswith("<") and Path(source).is_file()
    if source.startswith("erd:") or on_disk:
        try:
            candidate: Arm | None = load(source)
        except TwoLinkError:
            candidate = None
        if candidate is not None and candidate.urdf == urdf:
            return candidate
    return load(urdf)
