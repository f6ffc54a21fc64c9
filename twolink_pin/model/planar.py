r"""The planar two-link chain, recognised from a Pinocchio model: its constants and
the one readable form of its equations that the compiled kernels are held to.

An arm is the planar two-link chain when its model has exactly two revolute joints,
the second carried by the first, with parallel axes (either sign).  Then, with
``s = +1`` or ``-1`` (joint 2's axis parallel or antiparallel to joint 1's) and the
relative angles ``θ = (q1, s q2)`` about joint 1's axis:

.. math::

    M_θ = \begin{bmatrix} m_{11,0} + 2a\cos(θ_2+δ) & b + a\cos(θ_2+δ) \\
                          b + a\cos(θ_2+δ) & b \end{bmatrix}, \quad
    h = a \sin(θ_2 + δ), \quad C_θ = (-h (2\dotθ_1\dotθ_2 + \dotθ_2^2),\; h\dotθ_1^2)

    V = V_0 + g_1 \sin(θ_1 + φ_1) + g_2 \sin(θ_1 + θ_2 + φ_2), \quad
    G_θ = (g_1\cos(θ_1+φ_1) + g_2\cos(θ_1+θ_2+φ_2),\; g_2\cos(θ_1+θ_2+φ_2))

    M_θ \ddot θ + C_θ + G_θ = S (τ - k∘(q - r) - d∘\dot q), \quad S = \mathrm{diag}(1, s),
    \quad \ddot q = S \ddot θ

``δ`` is the angle from joint 2's offset to body 2's centre of mass, ``φ1, φ2`` place
the centres of mass against gravity (both 0 for the paper's arm, whose centres of mass
lie on the line of the joints and whose zero angle is horizontal).

The constants are derived from the model's inertias and joint placements
(:func:`planar_chain`), in the operations of the paper's formulas, so that an arm built
from :class:`~twolink_pin.model.parameters.TwoLinkParameters` gets the very floats of
:meth:`PlanarTwoLink.from_parameters`; then :func:`prove` compares :func:`accelerations`
with Pinocchio's ABA plus the passive torques at a few random states.  Rounding in
evaluations of Pinocchio's CRBA and RNEA would instead leave the constants a few bits
off the paper's, and the paper's arm would lose its bits.
"""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass, fields

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..checks import FloatArray
from .parameters import TwoLinkParameters
from .passive import passive_torque

#: Largest relative difference of :func:`accelerations` from Pinocchio's ABA that
#: :func:`prove` accepts.
PROOF_TOLERANCE = 1e-12

#: Random states :func:`prove` compares at (fixed seed: a model gets the same verdict at every load).
PROOF_STATES = 4

#: Joint 2's axis counts as parallel to joint 1's when the sine of the angle between
#: them is at most this (the proof then decides).
AXIS_TOLERANCE = 1e-9

COMPILED = "compiled: planar two-link chain"


@dataclass(frozen=True)
class PlanarTwoLink:
    """The constants of the planar two-link chain (the module's equations), in the
    order the kernels take them (:meth:`packed`).

    Attributes:
        m11_0, a, b: Mass matrix terms [kg m^2].
        delta: Angle from joint 2's offset to body 2's centre of mass, about joint 1's axis [rad].
        s: +1.0 or -1.0: joint 2's axis parallel or antiparallel to joint 1's.
        g1, g2: Gravity energy amplitudes [J] (= N m).
        phi1, phi2: Their phases [rad].
        V0: Gravity energy that does not change with the angles [J].
        k1, k2: Spring stiffness [N m/rad]; r1, r2: rest angles [rad]; d1, d2: damping
            [N m s/rad], on the joint angles q (not θ).
    """

    m11_0: float
    a: float
    b: float
    delta: float
    s: float
    g1: float
    phi1: float
    g2: float
    phi2: float
    V0: float
    k1: float
    k2: float
    r1: float
    r2: float
    d1: float
    d2: float

    @classmethod
    def from_parameters(
        cls,
        p: TwoLinkParameters,
        *,
        stiffness: ArrayLike | None = None,
        rest_angle: ArrayLike | None = None,
        damping: ArrayLike | None = None,
    ) -> PlanarTwoLink:
        """The paper's arm ``p`` (``δ = φ = V0 = 0``, ``s = 1``) with springs and damping per joint."""
        k1, k2 = _pair(stiffness)
        r1, r2 = _pair(rest_angle)
        d1, d2 = _pair(damping)
        return cls(m11_0=p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2) + p.I1 + p.I2, a=p.m2 * p.l1 * p.lc2,
                   b=p.m2 * p.lc2**2 + p.I2, delta=0.0, s=1.0, g1=(p.m1 * p.lc1 + p.m2 * p.l1) * p.g, phi1=0.0,
                   g2=p.m2 * p.lc2 * p.g, phi2=0.0, V0=0.0, k1=k1, k2=k2, r1=r1, r2=r2, d1=d1, d2=d2)

    def packed(self) -> NDArray[np.float64]:
        """The constants as the float64 array the compiled kernels take, in field order."""
        return np.array(astuple(self), dtype=np.float64)


#: Names of the packed constants, in the kernels' order.
FIELDS = tuple(f.name for f in fields(PlanarTwoLink))
#: Index of each packed constant.
INDEX = {name: i for i, name in enumerate(FIELDS)}


def _pair(x: ArrayLike | None) -> tuple[float, float]:
    if x is None:
        return 0.0, 0.0
    a, b = np.broadcast_to(np.asarray(x, dtype=float), (2,))
    return float(a), float(b)


def accelerations(c: PlanarTwoLink, q1: float, q2: float, v1: float, v2: float, tau1: float = 0.0,
                  tau2: float = 0.0) -> tuple[float, float]:
    """Joint accelerations ``(q1'', q2'')`` [rad/s^2] under the torques ``tau`` [N m]:
    the module's equations on Python floats, the operations of the compiled
    ``derivative`` (plus ``torque_acceleration``), which the tests hold to these bits."""
    s = c.s
    t2, w2 = s * q2, s * v2
    cos_2 = math.cos(t2 + c.delta)
    h = c.a * math.sin(t2 + c.delta)
    m11 = c.m11_0 + 2.0 * c.a * cos_2
    m12 = c.b + c.a * cos_2
    g12 = c.g2 * math.cos(q1 + t2 + c.phi2)
    rhs1 = h * (2.0 * v1 * w2 + w2 * w2) - c.g1 * math.cos(q1 + c.phi1) - g12 - c.k1 * (q1 - c.r1) - c.d1 * v1
    rhs2 = -h * v1 * v1 - g12 - s * c.k2 * (q2 - c.r2) - s * c.d2 * v2
    det = m11 * c.b - m12 * m12
    a1 = (c.b * rhs1 - m12 * rhs2) / det
    a2 = s * ((m11 * rhs2 - m12 * rhs1) / det)
    if tau1 == 0.0 and tau2 == 0.0:
        return a1, a2
    u2 = s * tau2
    return a1 + (c.b * tau1 - m12 * u2) / det, a2 + s * ((m11 * u2 - m12 * tau1) / det)


# ---------------------------------------------------------------------------------------
# Recognition from a Pinocchio model.

def _revolute_axis(model: pin.Model, data: pin.Data, joint: int) -> NDArray[np.float64] | None:
    """The unit axis of ``joint`` in its own frame, or ``None`` unless it is revolute."""
    column = model.idx_vs[joint]
    if model.nvs[joint] != 1:
        return None
    motion = pin.getJointJacobian(model, data, joint, pin.ReferenceFrame.LOCAL)[:, column]
    linear, angular = np.array(motion[:3]), np.array(motion[3:])
    norm = float(np.linalg.norm(angular))
    if np.any(linear != 0.0) or abs(norm - 1.0) > 1e-12:
        return None
    return angular / norm if norm != 1.0 else angular


def _plane_basis(n: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Unit vectors ``e1, e2`` with ``e1 x e2 = n``: a turn by θ about ``n`` takes ``e1``
    towards ``e2`` (the coordinate axis least along ``n`` gives ``e1``, exactly for an axis
    along x, y or z)."""
    k = int(np.argmin(np.abs(n)))
    e1 = np.zeros(3)
    e1[k] = 1.0
    e1 = e1 - float(e1 @ n) * n
    e1 = e1 / float(np.linalg.norm(e1))
    return e1, np.cross(n, e1)


def planar_chain(
    model: pin.Model, stiffness: ArrayLike, rest_angle: ArrayLike, damping: ArrayLike
) -> tuple[PlanarTwoLink | None, str]:
    """The arm's :class:`PlanarTwoLink` derived from ``model`` (its gravity set), and the
    reason as :attr:`twolink_pin.Arm.fast_path` says it; ``None`` and the reason it is not
    one (the proof is :func:`prove`'s)."""
    moving = model.njoints - 1
    if moving != 2:
        return None, f"pinocchio: {moving} moving joints, not two"
    if model.parents[2] != 1:
        return None, f"pinocchio: joint '{model.names[2]}' is not carried by joint '{model.names[1]}'"
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    axes = []
    for j in (1, 2):
        axis = _revolute_axis(model, data, j)
        if axis is None:
            return None, f"pinocchio: joint '{model.names[j]}' is not a revolute joint about one axis"
        axes.append(axis)
    n, a2 = axes
    joint2 = model.jointPlacements[2]
    r2 = np.array(joint2.rotation)
    along = r2 @ a2
    if float(np.linalg.norm(np.cross(along, n))) > AXIS_TOLERANCE:
        return None, f"pinocchio: joint '{model.names[2]}''s axis is not parallel to joint '{model.names[1]}''s"
    s = 1.0 if float(along @ n) > 0.0 else -1.0
    e1, e2 = _plane_basis(n)

    def plane(w: NDArray[np.float64]) -> tuple[float, float]:
        return float(w @ e1), float(w @ e2)

    body1, body2 = model.inertias[1], model.inertias[2]
    m1, m2 = float(body1.mass), float(body2.mass)
    c1 = np.array(body1.lever)
    c2 = r2 @ np.array(body2.lever)  # body 2's centre of mass from joint 2, in joint 1's frame at q2 = 0
    p2 = np.array(joint2.translation)
    i1 = float(n @ np.array(body1.inertia) @ n)
    i2 = float(a2 @ np.array(body2.inertia) @ a2)
    (c1x, c1y), (px, py), (c2x, c2y) = plane(c1), plane(p2), plane(c2)
    lc1, l1, lc2 = math.hypot(c1x, c1y), math.hypot(px, py), math.hypot(c2x, c2y)
    delta = math.atan2(px * c2y - py * c2x, px * c2x + py * c2y) if l1 > 0.0 and lc2 > 0.0 else 0.0
    # Gravity in joint 1's frame: its part in the plane gives the torques, its part along
    # the axis a constant energy.
    joint1 = model.jointPlacements[1]
    g_world = np.array(model.gravity.linear)
    gamma = np.array(joint1.rotation).T @ g_world
    gx, gy = plane(gamma)
    g = math.hypot(gx, gy)
    u1x, u1y = m1 * c1x + m2 * px, m1 * c1y + m2 * py
    u2x, u2y = m2 * c2x, m2 * c2y
    # V = -sum m gamma . x = |gamma| |u| sin(θ + arg u - arg gamma - pi/2) for each body's u.
    arg_g = math.atan2(gy, gx) + 0.5 * math.pi

    def phase(ux: float, uy: float) -> float:
        return math.remainder(math.atan2(uy, ux) - arg_g, 2.0 * math.pi) if g > 0.0 and (ux or uy) else 0.0

    along_axis = float(gamma @ n) * (m1 * float(c1 @ n) + m2 * (float(p2 @ n) + float(c2 @ n)))
    v0 = -(m1 + m2) * float(g_world @ np.array(joint1.translation)) - along_axis
    k1, k2 = _pair(stiffness)
    r1, r2_ = _pair(rest_angle)
    d1, d2 = _pair(damping)
    constants = PlanarTwoLink(
        m11_0=m1 * lc1**2 + m2 * (l1**2 + lc2**2) + i1 + i2, a=m2 * l1 * lc2, b=m2 * lc2**2 + i2, delta=delta,
        s=s, g1=math.hypot(u1x, u1y) * g, phi1=phase(u1x, u1y), g2=math.hypot(u2x, u2y) * g, phi2=phase(u2x, u2y),
        V0=v0, k1=k1, k2=k2, r1=r1, r2=r2_, d1=d1, d2=d2)
    return constants, COMPILED


def prove(c: PlanarTwoLink, model: pin.Model, *, states: int = PROOF_STATES) -> str | None:
    """``None`` when :func:`accelerations` equals Pinocchio's ABA plus the passive torques
    ``-k (q - r) - d q'`` and an input torque, to :data:`PROOF_TOLERANCE` relative, at
    ``states`` random states; else what differs (the reason for Pinocchio's path)."""
    data = model.createData()
    rng = np.random.default_rng(21)
    k, r, d = np.array([c.k1, c.k2]), np.array([c.r1, c.r2]), np.array([c.d1, c.d2])
    for _ in range(states):
        q = rng.uniform(-math.pi, math.pi, 2)
        v = rng.uniform(-2.0, 2.0, 2)
        tau = rng.uniform(-1.0, 1.0, 2) * (1.0 + abs(c.g1) + abs(c.g2))
        for torque in (np.zeros(2), tau):
            with np.errstate(over="ignore", invalid="ignore"):
                passive = passive_torque(k, r, d, q, v)
            if not np.all(np.isfinite(passive)):
                return (f"pinocchio: the spring and damping torques overflow float64 at q = {q.tolist()} rad, "
                        f"v = {v.tolist()} rad/s (stiffness {k.tolist()} N m/rad, damping {d.tolist()} N m s/rad)")
            reference: FloatArray = pin.aba(model, data, q, v, torque + passive)
            try:
                ours = accelerations(c, float(q[0]), float(q[1]), float(v[0]), float(v[1]), float(torque[0]),
                                     float(torque[1]))
            except ZeroDivisionError:  # a singular mass matrix (a massless link): load_arm says so
                return f"pinocchio: the planar two-link mass matrix is singular at q = {q.tolist()}"
            scale = float(np.max(np.abs(reference)))
            error = float(np.max(np.abs(np.array(ours) - reference))) / scale if scale > 0.0 else math.inf
            if not error <= PROOF_TOLERANCE:
                return (f"pinocchio: the planar two-link form differs from Pinocchio's ABA by {error:.2g} "
                        f"(relative) at q = {q.tolist()}, v = {v.tolist()}")
    return None


def recognise(
    model: pin.Model, stiffness: ArrayLike, rest_angle: ArrayLike, damping: ArrayLike
) -> tuple[PlanarTwoLink | None, str]:
    """:func:`planar_chain` proven by :func:`prove`: the constants of the compiled path, or
    ``None``, and the reason (:attr:`twolink_pin.Arm.fast_path`)."""
    constants, reason = planar_chain(model, stiffness, rest_angle, damping)
    if constants is None:
        return None, reason
    refused = prove(constants, model)
    if refused is not None:
        return None, refused
    return constants, reason
