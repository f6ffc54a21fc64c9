"""A recorded motion: samples of state, acceleration, torque and energy, with the
metadata that lets it be replayed and re-simulated without the original files."""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..checks import FloatArray
from ..errors import TrajectoryFileError, TwoLinkError
from ..model.arm import Arm
from ..model.energy import Energy
from ..model.parameters import TwoLinkParameters
from ..urdf_io.loading import rebuild_arm
from . import rosbag_io, trajectory_io


@dataclass(frozen=True)
class TrajectoryMetadata:
    """What produced a trajectory.

    Attributes:
        joint_names: Moving joints, in the order of the columns of ``q``.
        urdf: The URDF text of the arm (as given, before overrides).
        source: Where the arm came from (path, ``"erd:NAME"``, ``"paper:slender-rod"``, ...).
        parameters: The two-link parameters as a dict, when the arm was built from them.
        stiffness: Spring stiffness per joint [N m/rad].
        rest_angles: Spring rest angle per joint [rad].
        damping: Viscous damping per joint [N m s/rad].
        gravity: Magnitude of gravity along world -z [m/s^2].
        method: Integrator (a SciPy method name).
        rtol: Relative tolerance given to the integrator.
        atol: Absolute tolerance given to the integrator.
        has_torque: Whether an input torque function drove the motion.
    """

    joint_names: tuple[str, ...]
    urdf: str
    source: str
    parameters: dict[str, float] | None
    stiffness: tuple[float, ...]
    rest_angles: tuple[float, ...]
    damping: tuple[float, ...]
    gravity: float
    method: str
    rtol: float
    atol: float
    has_torque: bool = False
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-compatible form (tuples as lists)."""
        return {
            "joint_names": list(self.joint_names),
            "urdf": self.urdf,
            "source": self.source,
            "parameters": None if self.parameters is None else dict(self.parameters),
            "stiffness": list(self.stiffness),
            "rest_angles": list(self.rest_angles),
            "damping": list(self.damping),
            "gravity": self.gravity,
            "method": self.method,
            "rtol": self.rtol,
            "atol": self.atol,
            "has_torque": self.has_torque,
            "extra": dict(self.extra),
        }

    @classmethod
    def of_arm(cls, arm: Arm, method: str, *, rtol: float = 0.0, atol: float = 0.0, has_torque: bool = False,
               extra: dict[str, Any] | None = None) -> TrajectoryMetadata:
        """The metadata of a motion of ``arm`` made by ``method`` (its description, springs,
        damping and gravity as they are now)."""
        return cls(
            joint_names=arm.joint_names, urdf=arm.urdf, source=arm.source,
            parameters=None if arm.parameters is None else dataclasses.asdict(arm.parameters),
            stiffness=tuple(float(x) for x in arm.stiffness), rest_angles=tuple(float(x) for x in arm.rest_angles),
            damping=tuple(float(x) for x in arm.damping), gravity=arm.gravity, method=method, rtol=float(rtol),
            atol=float(atol), has_torque=bool(has_torque), extra=dict(extra or {}),
        )

    @classmethod
    def from_dict(cls, raw: dict[str, Any], path: str | os.PathLike = "trajectory") -> TrajectoryMetadata:
        """The inverse of :meth:`to_dict`, checking every field (``raw`` is untrusted).

        The keys must be those :meth:`to_dict` writes (``has_torque`` and ``extra`` may be
        missing); each value must have its type, ``parameters`` the fields of
        :class:`~twolink_pin.model.parameters.TwoLinkParameters`, and ``source`` at most
        :data:`MAX_SOURCE_LENGTH` characters.

        Raises:
            TrajectoryFileError: a key is missing, unknown or of the wrong type, naming
                the key and ``path``.
        """
        def bad(what: str) -> TrajectoryFileError:
            return trajectory_io.bad_file(path, f"metadata {what}")

        if not isinstance(raw, dict):
            raise bad("is not a JSON object")
        unknown = sorted(set(raw) - set(_METADATA_KEYS))
        if unknown:
            raise bad(f"has unknown key(s) {', '.join(map(repr, unknown))}; expected {', '.join(_METADATA_KEYS)}")
        missing = [k for k in _METADATA_KEYS if k not in raw and k not in ("has_torque", "extra")]
        if missing:
            raise bad(f"lacks the field {missing[0]!r}")
        names = raw["joint_names"]
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise bad("joint_names must be a list of strings")
        for key in ("urdf", "source", "method"):
            if not isinstance(raw[key], str):
                raise bad(f"{key!r} must be a string, got {type(raw[key]).__name__}")
        if len(raw["source"]) > MAX_SOURCE_LENGTH or "\0" in raw["source"]:
            raise bad(f"'source' must be a name or path of at most {MAX_SOURCE_LENGTH} characters without NUL, "
                      f"got {len(raw['source'])} characters")
        parameters = raw["parameters"]
        if parameters is not None:
            if not isinstance(parameters, dict):
                raise bad(f"'parameters' must be an object or null, got {type(parameters).__name__}")
            fields = [f.name for f in dataclasses.fields(TwoLinkParameters)]
            extra_keys = sorted(set(parameters) - set(fields))
            if extra_keys:
                raise bad(f"'parameters' has unknown key(s) {', '.join(map(repr, extra_keys))}; "
                          f"expected {', '.join(fields)}")
            lacking = [f for f in fields if f not in parameters]
            if lacking:
                raise bad(f"'parameters' lacks {', '.join(map(repr, lacking))}")
            parameters = {k: _number(parameters[k], f"parameters.{k}", bad) for k in fields}
        nv = len(names)
        vectors = {}
        for key in ("stiffness", "rest_angles", "damping"):
            value = raw[key]
            if not isinstance(value, list):
                raise bad(f"{key!r} must be a list of numbers, got {type(value).__name__}")
            if len(value) != nv:
                raise bad(f"{key} has {len(value)} entries for {nv} joints")
            vectors[key] = tuple(_number(x, f"{key}[{i}]", bad) for i, x in enumerate(value))
        has_torque = raw.get("has_torque", False)
        if not isinstance(has_torque, bool):
            raise bad(f"'has_torque' must be true or false, got {has_torque!r:.40}")
        extra = raw.get("extra", {})
        if not isinstance(extra, dict):
            raise bad(f"'extra' must be an object, got {type(extra).__name__}")
        return cls(
            joint_names=tuple(names), urdf=raw["urdf"], source=raw["source"], parameters=parameters,
            stiffness=vectors["stiffness"], rest_angles=vectors["rest_angles"], damping=vectors["damping"],
            gravity=_number(raw["gravity"], "gravity", bad), method=raw["method"],
            rtol=_number(raw["rtol"], "rtol", bad), atol=_number(raw["atol"], "atol", bad),
            has_torque=has_torque, extra=dict(extra),
        )


#: The keys of the metadata object, in the order :meth:`TrajectoryMetadata.to_dict` writes them.
_METADATA_KEYS = ("joint_names", "urdf", "source", "parameters", "stiffness", "rest_angles", "damping", "gravity",
                  "method", "rtol", "atol", "has_torque", "extra")
#: [characters] longest recorded ``source`` (a path or ``erd:NAME``; the system's PATH_MAX is 4096).
MAX_SOURCE_LENGTH = 4096


def _number(value: Any, key: str, bad: Callable[[str], TrajectoryFileError]) -> float:
    """A JSON number of the metadata as a finite float (not a bool, not a string)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
        raise bad(f"{key!r} must be a finite number, got {value!r:.40}")
    return float(value)


def _frozen(x: ArrayLike) -> FloatArray:
    arr = np.array(x, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, repr=False)
class Trajectory:
    """Samples of one motion; arrays are read-only.

    Shapes (N samples, nv joints): ``t (N,)`` [s], ``q (N, nv)`` [rad], ``v (N, nv)``
    [rad/s], ``a (N, nv)`` [rad/s^2], ``tau (N, nv)`` input torque [N m] (zeros when
    there was none), ``energy`` an :class:`Energy` of ``(N,)`` arrays [J],
    ``dissipated (N,)`` energy taken out by damping since t = 0 [J], ``input_work (N,)``
    work done by the input torque since t = 0 [J].

    Attributes:
        success: False when the integrator gave up before ``t_final``.
        message: The integrator's message.
        nfev: Number of right-hand-side evaluations.
        metadata: :class:`TrajectoryMetadata`.
    """

    t: FloatArray
    q: FloatArray
    v: FloatArray
    a: FloatArray
    tau: FloatArray
    energy: Energy
    dissipated: FloatArray
    input_work: FloatArray
    success: bool
    message: str
    nfev: int
    metadata: TrajectoryMetadata

    def __post_init__(self) -> None:
        for name in ("t", "q", "v", "a", "tau", "dissipated", "input_work"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        object.__setattr__(self, "energy", Energy(*(_frozen(e) for e in self.energy)))

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the arm's moving joints, in the order of the columns of ``q``."""
        return self.metadata.joint_names

    @property
    def nv(self) -> int:
        """Number of joints (columns of ``q``)."""
        return self.q.shape[1]

    def __len__(self) -> int:
        return self.t.shape[0]

    def energy_balance(self) -> FloatArray:
        """``E(t) + dissipated(t) - input_work(t) - E(0)`` [J], shape ``(N,)``: zero if exact."""
        total = np.asarray(self.energy.total)
        return total + self.dissipated - self.input_work - total[0]

    def energy_drift(self) -> float:
        """Largest relative error of the energy ledger over the run.

        ``max_t |E(t) + dissipated(t) - input_work(t) - E(0)| / scale`` with
        ``scale = max(|E(0)|, max_t T(t))`` (so a run that starts at E = 0 still has a
        meaningful scale).  Dimensionless.
        """
        balance = self.energy_balance()
        e0 = float(np.asarray(self.energy.total)[0])
        scale = max(abs(e0), float(np.max(np.abs(self.energy.kinetic))), 1e-300)
        return float(np.max(np.abs(balance)) / scale)

    # ------------------------------------------------------------------ report
    def summary(self) -> str:
        """A text table: minimum, maximum, initial and final value of every quantity.

        First the arm (its source, joints, gravity and :meth:`Arm.inertials`), then one row
        per joint quantity (``q[joint1] [rad]``, ...) and per energy term, then a line
        with the solver, its outcome and the energy drift.
        """
        m = self.metadata
        lines = [f"arm {m.source}; joints {', '.join(m.joint_names)}; gravity {m.gravity:g} m/s^2",
                 f"inertia {self._inertials()}"]
        rows: list[tuple[str, np.ndarray]] = []
        for name, unit in (("q", "rad"), ("v", "rad/s"), ("a", "rad/s^2"), ("tau", "N m")):
            values = getattr(self, name)
            rows += [(f"{name}[{j}] [{unit}]", values[:, i]) for i, j in enumerate(self.joint_names)]
        rows += [(f"{name} [J]", np.asarray(getattr(self.energy, name))) for name in self.energy._fields]
        rows += [("dissipated [J]", self.dissipated), ("input_work [J]", self.input_work)]
        width = max(len(label) for label, _ in rows)
        head = f"{'quantity':<{width}}  {'min':>14} {'max':>14} {'initial':>14} {'final':>14}"
        lines += [head, "-" * len(head)]
        for label, x in rows:
            lines.append(f"{label:<{width}}  {x.min():>14.6g} {x.max():>14.6g} {x[0]:>14.6g} {x[-1]:>14.6g}")
        lines.append(
            f"{len(self)} samples over [{self.t[0]:g}, {self.t[-1]:g}] s; {m.method} rtol={m.rtol:g} "
            f"atol={m.atol:g}; nfev={self.nfev}; success={self.success}; energy drift={self.energy_drift():.3e}"
        )
        if not self.success:
            lines.append(f"solver: {self.message}")
        return "\n".join(lines)

    def _inertials(self) -> str:
        """The recorded arm's :meth:`Arm.inertials`, or why they cannot be had."""
        try:
            return self.arm().inertials()
        except TrajectoryFileError as err:
            return f"unknown ({err})"

    def __repr__(self) -> str:
        m = self.metadata
        t = f"[{self.t[0]:g}, {self.t[-1]:g}] s" if len(self) else "no time"
        return (f"Trajectory({len(self)} samples over {t}, arm={m.source!r}, {self._inertials()}, "
                f"method={m.method!r}, rtol={m.rtol:g}, atol={m.atol:g}, success={self.success})")

    # ------------------------------------------------------------------ files and replay
    def arrays(self) -> dict[str, np.ndarray]:
        """Every sampled quantity by its file name (:data:`trajectory_io.ARRAY_NAMES`)."""
        return {"t": self.t, "q": self.q, "v": self.v, "a": self.a, "tau": self.tau,
                **{name: np.asarray(getattr(self.energy, name)) for name in self.energy._fields},
                "dissipated": self.dissipated, "input_work": self.input_work}

    def save(self, path: str | os.PathLike) -> Path:
        """Write to ``path`` (``.npz``, ``.csv`` or ``.mcap``, by suffix), atomically; returns the path.

        See :mod:`twolink_pin.simulation.trajectory_io` for the file formats and
        :mod:`twolink_pin.simulation.rosbag_io` for the ROS 2 bag (``.mcap``: joint states, the links'
        TF frames from the arm rebuilt from the metadata, and every array of the run).

        Raises:
            TrajectoryFileError: unknown suffix, missing folder or a failed write.
            DependencyError: ``.mcap`` without the rosbags package (the ``ros`` extra).
        """
        header = trajectory_io.file_header(success=self.success, message=self.message, nfev=self.nfev,
                                           metadata=self.metadata.to_dict())
        if Path(path).suffix.lower() == rosbag_io.SUFFIX:
            return rosbag_io.write_run(path, header, self.arrays(), self.joint_names, self.arm())
        return trajectory_io.write(path, header, self.arrays(), self.joint_names)

    @classmethod
    def load(cls, path: str | os.PathLike, arm: Arm | None = None, *, max_bytes: int | None = None) -> Trajectory:
        """Read a ``.npz`` or ``.csv`` trajectory file, or a ROS 2 bag :meth:`save` wrote (``.mcap``).

        When ``arm`` is given, the file must have been recorded on the same joints.
        ``max_bytes`` raises the size limit of an untrusted file (default 1 GiB for
        ``.npz`` and bags, 256 MiB for ``.csv``; see :mod:`twolink_pin.simulation.trajectory_io`).

        Raises:
            TrajectoryFileError: missing, corrupt, oversized or pickled file, metadata
                of the wrong schema, or another arm's.
        """
        if rosbag_io.is_bag(path):
            raw = rosbag_io.read_run(path, max_bytes=max_bytes)
        else:
            raw = trajectory_io.read(path, max_bytes=max_bytes)
        meta = TrajectoryMetadata.from_dict(raw.header["metadata"], path)
        a = raw.arrays
        trajectory = cls(
            t=a["t"], q=a["q"], v=a["v"], a=a["a"], tau=a["tau"],
            energy=Energy(a["kinetic"], a["gravity"], a["spring"], a["total"]),
            dissipated=a["dissipated"], input_work=a["input_work"],
            success=raw.header["success"], message=raw.header["message"], nfev=raw.header["nfev"], metadata=meta,
        )
        if arm is not None:
            trajectory.check_arm(arm, path)
        return trajectory

    def check_arm(self, arm: Arm, path: str | os.PathLike | None = None) -> None:
        """Raise :class:`TrajectoryFileError` unless ``arm`` has this run's joints (count,
        names and order); ``path`` names the file in the message."""
        label = "trajectory" if path is None else str(path)
        names = self.joint_names
        where = None if path is None else str(path)
        if len(names) != arm.nv:
            raise TrajectoryFileError(
                f"{label}: recorded on an arm with {len(names)} joints ({', '.join(names)}), "
                f"but the arm has {arm.nv} ({', '.join(arm.joint_names)})", path=where)
        if tuple(names) != tuple(arm.joint_names):
            raise TrajectoryFileError(
                f"{label}: recorded on joints {', '.join(names)}, but the arm's joints are "
                f"{', '.join(arm.joint_names)}", path=where)

    def arm(self) -> Arm:
        """The arm this motion was recorded on, rebuilt from the metadata alone.

        Raises:
            TrajectoryFileError: the recorded description cannot be rebuilt, or rebuilds
                with other joints or another gravity.
        """
        m = self.metadata
        try:
            arm = rebuild_arm(urdf=m.urdf, source=m.source, parameters=m.parameters, stiffness=m.stiffness,
                              rest_angles=m.rest_angles, damping=m.damping, gravity=m.gravity)
        except (TwoLinkError, OSError, ValueError, TypeError) as err:  # OSError: a source no file can have
            raise TrajectoryFileError(f"the recorded arm ({m.source:.200}) cannot be rebuilt: {err}") from err
        if tuple(arm.joint_names) != tuple(m.joint_names):
            raise TrajectoryFileError(
                f"the recorded arm ({m.source}) rebuilds with joints {', '.join(arm.joint_names)}, "
                f"not the recorded {', '.join(m.joint_names)}")
        if arm.gravity != m.gravity:
            raise TrajectoryFileError(f"the recorded arm ({m.source}) rebuilds with gravity {arm.gravity}, "
                                      f"not {m.gravity}")
        return arm
