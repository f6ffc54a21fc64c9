r"""The arm: a Pinocchio model with torsion springs and viscous damping on its joints.

.. math::

    M(q)\,\ddot q + C(q, \dot q)\,\dot q + G(q) = \tau - K (q - q_0) - D \dot q

Spring and damping torques enter as joint-space forces on the right-hand side:
Pinocchio's ABA and RNEA know neither (its ``aba`` ignores ``model.damping`` and its
potential energy is gravity only), so this class adds them.  Angles [rad], velocities
[rad/s], accelerations [rad/s^2], torques [N m], energies [J].

An :class:`Arm` owns one ``pinocchio.Data``; its methods are not thread-safe.  Use
:meth:`Arm.copy` for one arm per thread.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..checks import FloatArray, joint_vector
from ..checks import poses as checked_poses
from ..errors import ParameterError, StateError
from .energy import Energy
from .parameters import Spring, TwoLinkParameters
from .passive import (
    damping_torque,
    passive_torque,
    resolve_damping,
    resolve_gravity,
    resolve_springs,
    spring_energy,
    spring_torque,
)
from .planar import PlanarTwoLink, recognise


@dataclass(frozen=True)
class JointSummary:
    """What :meth:`Arm.describe` reports of one moving joint."""

    name: str
    type: str
    axis: tuple[float, float, float]
    child_link: str
    mass: float  # [kg] of the body the joint carries (fixed children merged)
    com: tuple[float, float, float]  # [m] in the joint frame
    inertia: tuple[tuple[float, ...], ...]  # [kg m^2] about the centre of mass, joint frame
    spring: Spring
    damping: float  # [N m s/rad]


class Arm:
    """A fixed-base serial arm with a torsion spring and a damper on each moving joint.

    Build one with :func:`twolink_pin.load_arm`. Attributes are read-only.

    Attributes:
        joint_names: Names of the moving joints, in Pinocchio's (depth-first) order.
        nv: Number of moving joints (= number of coordinates; every angle is plain).
        springs: One :class:`Spring` per joint (stiffness 0 where there is none).
        damping: Viscous damping per joint [N m s/rad], shape ``(nv,)``.
        gravity: Magnitude of gravity along world -z [m/s^2].
        urdf: The URDF text the arm was built from (as given, before any override).
        parameters: The :class:`TwoLinkParameters` the arm was built from, or ``None``
            when it came from a URDF.
        planar: The constants of the planar two-link chain when the model is one
            (:mod:`twolink_pin.model.planar`, proven against Pinocchio at load), else ``None``.
        fast_path: Which path the arm's simulations take, and why.
        source: Where the arm came from: a path, ``"erd:NAME"``, ``"<URDF text>"``, or for
            parameters their :meth:`TwoLinkParameters.label` (``"paper:slender-rod"``).
    """

    def __init__(
        self,
        *,
        model: pin.Model,
        urdf: str,
        pinocchio_urdf: str,
        joint_names: Sequence[str],
        joint_types: Sequence[str],
        joint_axes: Sequence[tuple[float, float, float]],
        springs: Sequence[Spring],
        damping: ArrayLike,
        gravity: float,
        tip_frame: str,
        source: str,
        parameters: TwoLinkParameters | None = None,
        package_dirs: Sequence[str] = (),
    ) -> None:
        self._model = model
        self._data = model.createData()
        self._urdf = urdf
        self._pinocchio_urdf = pinocchio_urdf
        self._joint_names = tuple(joint_names)
        self._joint_types = tuple(joint_types)
        self._joint_axes = tuple(_xyz(a) for a in joint_axes)
        self._springs = tuple(springs)
        self._damping = np.array(damping, dtype=float)
        self._damping.setflags(write=False)
        self._stiffness = np.array([s.stiffness for s in self._springs], dtype=float)
        self._stiffness.setflags(write=False)
        self._rest = np.array([s.rest_angle for s in self._springs], dtype=float)
        self._rest.setflags(write=False)
        # For the per-call fast path: whether K and D are zero.
        self._has_springs = bool(np.any(self._stiffness != 0.0))
        self._has_damping = bool(np.any(self._damping != 0.0))
        self._shape = (int(model.nv),)
        self._gravity = float(gravity)
        self._model.gravity = pin.Motion(np.array([0.0, 0.0, -self._gravity]), np.zeros(3))
        self._tip_frame = tip_frame
        self._tip_id = model.getFrameId(tip_frame)
        self._source = source
        self._parameters = parameters
        self._package_dirs = tuple(package_dirs)
        self._planar, self._fast_path = recognise(model, self._stiffness, self._rest, self._damping)

    # ------------------------------------------------------------------ properties
    @property
    def model(self) -> pin.Model:
        """The Pinocchio model (gravity set; spring and damping are *not* in it)."""
        return self._model

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the moving joints, in Pinocchio's (depth-first) order."""
        return self._joint_names

    @property
    def joint_types(self) -> tuple[str, ...]:
        """URDF type of each moving joint (``"revolute"`` or ``"continuous"``)."""
        return self._joint_types

    @property
    def joint_axes(self) -> tuple[tuple[float, float, float], ...]:
        """Unit axis of each moving joint, in the joint's own frame (from the URDF)."""
        return self._joint_axes

    @property
    def nv(self) -> int:
        """Number of moving joints (= number of coordinates)."""
        return self._model.nv

    @property
    def springs(self) -> tuple[Spring, ...]:
        """One :class:`Spring` per joint (stiffness 0 where there is none)."""
        return self._springs

    @property
    def stiffness(self) -> FloatArray:
        """Spring stiffness per joint [N m/rad], shape ``(nv,)``, read-only."""
        return self._stiffness

    @property
    def rest_angles(self) -> FloatArray:
        """Spring rest angle per joint [rad], shape ``(nv,)``, read-only."""
        return self._rest

    @property
    def damping(self) -> FloatArray:
        """Viscous damping per joint [N m s/rad], shape ``(nv,)``, read-only."""
        return self._damping

    @property
    def gravity(self) -> float:
        """Magnitude of gravity along world -z [m/s^2]."""
        return self._gravity

    @property
    def urdf(self) -> str:
        """The URDF text the arm was built from (as given, before any override)."""
        return self._urdf

    @property
    def pinocchio_urdf(self) -> str:
        """The URDF text as Pinocchio parsed it (continuous joints made revolute)."""
        return self._pinocchio_urdf

    @property
    def parameters(self) -> TwoLinkParameters | None:
        """The :class:`TwoLinkParameters` the arm was built from, or ``None`` for a URDF."""
        return self._parameters

    @property
    def source(self) -> str:
        """Where the arm came from (a path, ``"erd:NAME"``, ``"paper:slender-rod"`` ...)."""
        return self._source

    @property
    def tip_frame(self) -> str:
        """Name of the Pinocchio frame drawn as the arm's tip."""
        return self._tip_frame

    @property
    def package_dirs(self) -> tuple[str, ...]:
        """Folders that resolve ``package://`` mesh paths of the URDF."""
        return self._package_dirs

    @property
    def planar(self) -> PlanarTwoLink | None:
        """The constants of the planar two-link chain the model is (:mod:`twolink_pin.model.planar`),
        derived from the model and proven against Pinocchio's ABA when the arm was built;
        ``None`` when the model is not that chain (the compiled kernels then do not apply)."""
        return self._planar

    @property
    def fast_path(self) -> str:
        """Which path the arm's simulations take and why, e.g. ``"compiled: planar two-link
        chain"`` or ``"pinocchio: 6 moving joints, not two"``."""
        return self._fast_path

    @property
    def is_planar_two_link(self) -> bool:
        """True when the model is the planar two-link chain (:attr:`planar` is not ``None``),
        wherever the arm came from: the compiled kernels apply."""
        return self._planar is not None

    def inertials(self) -> str:
        """The arm's inertial values in one line, per moving joint in order: the mass it
        carries m [kg], the link length l to the next joint (or the tip) [m], the distance
        lc to the carried centre of mass [m] and the centroidal inertia I about the joint
        axis [kg m^2] (for the two-link arm: m1, m2, l1, l2, lc1, lc2, I1, I2)."""
        joints = self.describe()
        lengths = [self._link_length(self._model.getJointId(j.name)) for j in joints]
        columns = (
            ("m", [j.mass for j in joints], "kg"),
            ("l", lengths, "m"),
            ("lc", [float(np.linalg.norm(j.com)) for j in joints], "m"),
            ("I", [float(np.asarray(j.axis) @ np.asarray(j.inertia) @ np.asarray(j.axis)) for j in joints], "kg m^2"),
        )
        return "; ".join(f"{name} = ({', '.join(f'{x:.4g}' for x in values)}) {unit}"
                         for name, values, unit in columns)

    def _link_length(self, jid: int) -> float:
        """Distance [m] from joint ``jid`` to its first child joint, else to the tip frame
        when the tip hangs on it, else NaN (a link with nothing after it)."""
        for child in range(jid + 1, self._model.njoints):
            if self._model.parents[child] == jid:
                return float(np.linalg.norm(self._model.jointPlacements[child].translation))
        tip = self._model.frames[self._tip_id]
        if tip.parentJoint == jid:
            return float(np.linalg.norm(tip.placement.translation))
        return math.nan

    def __repr__(self) -> str:
        return (
            f"Arm(source={self._source!r}, {self.inertials()}, joints={list(self._joint_names)}, "
            f"stiffness={self._stiffness.tolist()}, rest_angles={self._rest.tolist()}, "
            f"damping={self._damping.tolist()}, gravity={self._gravity})"
        )

    # ------------------------------------------------------------------ variants
    def copy(self) -> Arm:
        """An independent arm (own Pinocchio model and data) with the same settings."""
        return self.replace()

    def replace(
        self,
        *,
        springs: Mapping[str, Spring] | Sequence[Spring | None] | None = None,
        damping: Mapping[str, float] | Sequence[float] | None = None,
        gravity: float | None = None,
    ) -> Arm:
        """A new arm with some springs, damping values or gravity changed.

        ``springs`` and ``damping`` follow :func:`twolink_pin.load_arm`: a mapping joint
        name -> value changes only the joints it names; a sequence gives every joint.
        """
        parameters = self._parameters
        if parameters is not None and gravity is not None:
            parameters = parameters.replace(g=resolve_gravity(gravity))
        return Arm(
            model=self._model.copy(),
            urdf=self._urdf,
            pinocchio_urdf=self._pinocchio_urdf,
            joint_names=self._joint_names,
            joint_types=self._joint_types,
            joint_axes=self._joint_axes,
            springs=resolve_springs(self._joint_names, self._springs, springs),
            damping=resolve_damping(self._joint_names, self._damping, damping),
            gravity=self._gravity if gravity is None else resolve_gravity(gravity),
            tip_frame=self._tip_frame,
            source=self._source if parameters is None else parameters.label(),
            parameters=parameters,
            package_dirs=self._package_dirs,
        )

    # ------------------------------------------------------------------ checks
    def _vector(self, name: str, x: ArrayLike) -> FloatArray:
        return joint_vector(x, name, self._joint_names)

    def _as_given(self, name: str, x: ArrayLike) -> FloatArray:
        """``x`` unchecked when it already is a float64 vector of the right shape (its
        finiteness is checked on the result, which a NaN or inf reaches); else checked."""
        if type(x) is np.ndarray and x.dtype == np.float64 and x.shape == self._shape:
            return x
        return joint_vector(x, name, self._joint_names)

    def _passive(self, q: FloatArray, v: FloatArray) -> FloatArray:
        """-K (q - q0) - D v [N m] with the terms that are zero skipped."""
        if self._has_springs:
            if self._has_damping:
                return passive_torque(self._stiffness, self._rest, self._damping, q, v)
            return spring_torque(self._stiffness, self._rest, q)
        return damping_torque(self._damping, v) if self._has_damping else np.zeros(self._shape)

    def _check_result(self, out: FloatArray, **inputs: ArrayLike | None) -> FloatArray:
        """``out`` if finite; else the error naming the non-finite input (or the result)."""
        # A Python sum of the list is 4x cheaper than NumPy's for a few joints; NaN and
        # inf propagate through it (an overflowing sum of finite terms is checked below).
        if math.isfinite(sum(out.tolist())) or np.all(np.isfinite(out)):
            return out
        for name, x in inputs.items():
            if x is not None:
                joint_vector(x, name, self._joint_names)  # raises naming the joints
        raise StateError(f"the result is not finite for finite inputs: {out.tolist()}", name="result",
                         value=out.tolist())

    # ------------------------------------------------------------------ joint-space forces
    def spring_torque(self, q: ArrayLike) -> FloatArray:
        """Torque the springs apply, -K (q - q0) [N m], shape ``(nv,)``."""
        return spring_torque(self._stiffness, self._rest, self._vector("q", q))

    def damping_torque(self, v: ArrayLike) -> FloatArray:
        """Torque the dampers apply, -D v [N m], shape ``(nv,)``."""
        return damping_torque(self._damping, self._vector("v", v))

    def passive_torque(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """Spring plus damping torque [N m], shape ``(nv,)``."""
        return passive_torque(self._stiffness, self._rest, self._damping, self._vector("q", q), self._vector("v", v))

    # ------------------------------------------------------------------ dynamics
    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike | None = None) -> FloatArray:
        """Joint accelerations [rad/s^2] from ABA, springs and damping included.

        ``a = ABA(q, v, tau - K (q - q0) - D v)``; ``tau`` [N m] defaults to zero.
        """
        # The checks of _as_given and _check_result written out for good input: users call
        # this in their own loops, where each Python call costs a tenth of the ABA (issue 11).
        shape = self._shape
        if not (type(q) is np.ndarray and q.dtype == np.float64 and q.shape == shape):
            q = joint_vector(q, "q", self._joint_names)
        if not (type(v) is np.ndarray and v.dtype == np.float64 and v.shape == shape):
            v = joint_vector(v, "v", self._joint_names)
        tau_total = self._passive(q, v)
        if tau is not None:
            tau_total += self._as_given("tau", tau)
        a = pin.aba(self._model, self._data, q, v, tau_total).copy()
        if math.isfinite(sum(a.tolist())):  # NaN and inf propagate through the sum
            return a
        return self._check_result(a, q=q, v=v, tau=tau)

    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> FloatArray:
        """Motor torque [N m] that gives accelerations ``a``: RNEA + K (q - q0) + D v."""
        q = self._as_given("q", q)
        v = self._as_given("v", v)
        a = self._as_given("a", a)
        tau = pin.rnea(self._model, self._data, q, v, a) - self._passive(q, v)
        return self._check_result(tau, q=q, v=v, a=a)

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """Joint-space inertia matrix M(q) [kg m^2], full and symmetric: ``(nv, nv)`` for a
        pose ``(nv,)``, ``(P, nv, nv)`` for poses ``(P, nv)``."""
        poses, stacked = checked_poses(q, "q", self._joint_names)
        m = np.array([pin.crba(self._model, self._data, pose) for pose in poses])
        m = np.triu(m) + np.swapaxes(np.triu(m, 1), -1, -2)
        return m if stacked else m[0]

    def gravity_torque(self, q: ArrayLike) -> FloatArray:
        """Generalised gravity G(q) = dV/dq [N m]: ``(nv,)`` for a pose, ``(P, nv)`` for poses ``(P, nv)``."""
        poses, stacked = checked_poses(q, "q", self._joint_names)
        g = np.array([pin.computeGeneralizedGravity(self._model, self._data, pose) for pose in poses])
        return g if stacked else g[0]

    def coriolis_matrix(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """Coriolis matrix C(q, v) [kg m^2/s] (``dM/dt - 2C`` skew), ``(nv, nv)``."""
        q = self._vector("q", q)
        v = self._vector("v", v)
        return np.array(pin.computeCoriolisMatrix(self._model, self._data, q, v))

    def nonlinear_effects(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """C(q, v) v + G(q) [N m] (no springs or damping), shape ``(nv,)``."""
        q = self._vector("q", q)
        v = self._vector("v", v)
        return np.array(pin.nonLinearEffects(self._model, self._data, q, v))

    def forward_dynamics_derivatives(
        self, q: ArrayLike, v: ArrayLike, tau: ArrayLike | None = None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Jacobians of :meth:`forward_dynamics`: ``(da/dq, da/dv, da/dtau)``, each ``(nv, nv)``.

        From Pinocchio's ABA derivatives evaluated at the total joint torque, with the
        passive terms' chain rule: ``da/dq = ABA_q - M^-1 K`` and ``da/dv = ABA_v - M^-1 D``.
        Units: [1/s^2], [1/s] and [1/(kg m^2)].
        """
        q = self._vector("q", q)
        v = self._vector("v", v)
        tau_total = passive_torque(self._stiffness, self._rest, self._damping, q, v)
        if tau is not None:
            tau_total = tau_total + self._vector("tau", tau)
        ddq_dq, ddq_dv, minv = pin.computeABADerivatives(self._model, self._data, q, v, tau_total)
        minv = np.array(minv)
        minv = np.triu(minv) + np.triu(minv, 1).T
        da_dq = np.array(ddq_dq) - minv * self._stiffness[np.newaxis, :]
        da_dv = np.array(ddq_dv) - minv * self._damping[np.newaxis, :]
        return da_dq, da_dv, minv

    # ------------------------------------------------------------------ energy
    def energy(self, q: ArrayLike, v: ArrayLike) -> Energy:
        """Kinetic, gravitational, spring and total energy [J] at the state (q, v)."""
        q = self._vector("q", q)
        v = self._vector("v", v)
        kinetic = float(pin.computeKineticEnergy(self._model, self._data, q, v))
        gravity = float(pin.computePotentialEnergy(self._model, self._data, q))
        spring = float(np.sum(spring_energy(self._stiffness, self._rest, q)))
        return Energy(kinetic, gravity, spring, kinetic + gravity + spring)

    # ------------------------------------------------------------------ kinematics
    def joint_positions(self, q: ArrayLike) -> FloatArray:
        """World positions [m] of each moving joint's origin, then the tip: ``(nv + 1, 3)``."""
        q = self._vector("q", q)
        pin.framesForwardKinematics(self._model, self._data, q)
        points = [np.array(self._data.oMi[i].translation) for i in range(1, self._model.njoints)]
        points.append(np.array(self._data.oMf[self._tip_id].translation))
        return np.array(points)

    def tip_position(self, q: ArrayLike) -> FloatArray:
        """World position [m] of the tip frame, shape ``(3,)``."""
        return self.joint_positions(q)[-1]

    def frame_placements(self, q: ArrayLike) -> dict[str, FloatArray]:
        """World placement (4x4 homogeneous) of every Pinocchio frame, by frame name."""
        q = self._vector("q", q)
        pin.framesForwardKinematics(self._model, self._data, q)
        return {f.name: np.array(self._data.oMf[i].homogeneous) for i, f in enumerate(self._model.frames)}

    # ------------------------------------------------------------------ description
    def describe(self) -> list[JointSummary]:
        """Per moving joint: axis, carried mass, centre of mass, inertia, spring, damping."""
        out = []
        for i, name in enumerate(self._joint_names):
            jid = self._model.getJointId(name)
            inertia = self._model.inertias[jid]
            body_frames = [f.name for f in self._model.frames if f.parentJoint == jid and f.type == pin.FrameType.BODY]
            axis = self._joint_axes[i]
            out.append(
                JointSummary(
                    name=name,
                    type=self._joint_types[i],
                    axis=axis,
                    child_link=body_frames[0] if body_frames else "",
                    mass=float(inertia.mass),
                    com=_xyz(inertia.lever),
                    inertia=tuple(tuple(float(x) for x in row) for row in np.array(inertia.inertia)),
                    spring=self._springs[i],
                    damping=float(self._damping[i]),
                )
            )
        return out

    def total_mass(self) -> float:
        """Mass of all moving bodies [kg]."""
        return float(sum(self._model.inertias[i].mass for i in range(1, self._model.njoints)))

    def check_parameters(self) -> None:
        """Raise :class:`ParameterError` unless M(q) is positive definite at q = 0."""
        m = self.mass_matrix(np.zeros(self.nv))
        try:
            np.linalg.cholesky(m)
        except np.linalg.LinAlgError as err:
            diag = np.diag(m)
            worst = int(np.argmin(diag))
            raise ParameterError(
                f"{self._source}: the mass matrix is singular; joint '{self._joint_names[worst]}' "
                f"moves no mass or inertia about its axis (M[{worst},{worst}] = {diag[worst]:.3g} kg m^2)",
                name=self._joint_names[worst], value=float(diag[worst]),
            ) from err


def _xyz(values: Iterable[float]) -> tuple[float, float, float]:
    """Three coordinates as floats (an axis, a point [m])."""
    x, y, z = (float(c) for c in values)
    return x, y, z
