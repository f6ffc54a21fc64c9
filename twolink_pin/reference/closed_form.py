r"""The paper's two-link arm in closed form: docs/model.md §2, written out by hand.

This module is the readable form of the paper's *corrected* equations of motion and the
independent reference the Pinocchio model is tested against.  It uses nothing but
NumPy, and every function broadcasts over leading batch axes: ``q`` and ``v`` may have
shape ``(2,)`` or ``(..., 2)``.

.. math::

    M(q)\,\ddot q + C(q, \dot q)\,\dot q + G(q) + K (q - q_0) + D \dot q = \tau

    M_{11} = m_1 l_{c1}^2 + m_2 (l_1^2 + l_{c2}^2 + 2 l_1 l_{c2} \cos q_2) + I_1 + I_2

    M_{12} = M_{21} = m_2 (l_{c2}^2 + l_1 l_{c2} \cos q_2) + I_2, \quad
    M_{22} = m_2 l_{c2}^2 + I_2

    h = m_2 l_1 l_{c2} \sin q_2, \quad
    C \dot q = [-h (2 \dot q_1 \dot q_2 + \dot q_2^2),\; h \dot q_1^2]

    G = [(m_1 l_{c1} + m_2 l_1) g \cos q_1 + m_2 l_{c2} g \cos(q_1 + q_2),\;
         m_2 l_{c2} g \cos(q_1 + q_2)]

Angles are [rad], velocities [rad/s], torques [N m], energies [J].
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from ..checks import FloatArray
from ..model.energy import Energy
from ..model.parameters import TwoLinkParameters
from ..model.planar import PlanarTwoLink, accelerations


def _pair(x: ArrayLike | None, default: float = 0.0) -> FloatArray:
    if x is None:
        return np.full(2, default)
    return np.broadcast_to(np.asarray(x, dtype=float), (2,))


def mass_matrix(p: TwoLinkParameters, q: ArrayLike) -> FloatArray:
    """Joint-space inertia matrix M(q) [kg m^2], shape ``(..., 2, 2)``."""
    q = np.asarray(q, dtype=float)
    c2 = np.cos(q[..., 1])
    m11 = p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2 + 2.0 * p.l1 * p.lc2 * c2) + p.I1 + p.I2
    m12 = p.m2 * (p.lc2**2 + p.l1 * p.lc2 * c2) + p.I2
    m22 = np.broadcast_to(p.m2 * p.lc2**2 + p.I2, m11.shape)
    out = np.empty(q.shape[:-1] + (2, 2))
    out[..., 0, 0] = m11
    out[..., 0, 1] = m12
    out[..., 1, 0] = m12
    out[..., 1, 1] = m22
    return out


def coriolis_vector(p: TwoLinkParameters, q: ArrayLike, v: ArrayLike) -> FloatArray:
    """Coriolis and centrifugal torque C(q, v) v [N m], shape ``(..., 2)``."""
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    h = p.m2 * p.l1 * p.lc2 * np.sin(q[..., 1])
    v1, v2 = v[..., 0], v[..., 1]
    return np.stack([-h * (2.0 * v1 * v2 + v2 * v2), h * v1 * v1], axis=-1)


def coriolis_matrix(p: TwoLinkParameters, q: ArrayLike, v: ArrayLike) -> FloatArray:
    """The Christoffel-symbol Coriolis matrix C(q, v) [kg m^2/s], shape ``(..., 2, 2)``.

    With this choice ``dM/dt - 2 C`` is skew-symmetric:
    ``C = [[-h v2, -h (v1 + v2)], [h v1, 0]]``.
    """
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    h = p.m2 * p.l1 * p.lc2 * np.sin(q[..., 1])
    v1, v2 = v[..., 0], v[..., 1]
    out = np.zeros(np.broadcast_shapes(q.shape, v.shape)[:-1] + (2, 2))
    out[..., 0, 0] = -h * v2
    out[..., 0, 1] = -h * (v1 + v2)
    out[..., 1, 0] = h * v1
    return out


def gravity_torque(p: TwoLinkParameters, q: ArrayLike) -> FloatArray:
    """Gravity torque G(q) = dV/dq [N m], shape ``(..., 2)``."""
    q = np.asarray(q, dtype=float)
    c12 = np.cos(q[..., 0] + q[..., 1])
    g2 = p.m2 * p.lc2 * p.g * c12
    g1 = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g * np.cos(q[..., 0]) + g2
    return np.stack([g1, g2], axis=-1)


def spring_torque(
    q: ArrayLike, stiffness: ArrayLike | None = None, rest_angle: ArrayLike | None = None
) -> FloatArray:
    """Torque the springs apply to the joints, -K (q - q0) [N m], shape ``(..., 2)``."""
    q = np.asarray(q, dtype=float)
    return -_pair(stiffness) * (q - _pair(rest_angle))


def damping_torque(v: ArrayLike, damping: ArrayLike | None = None) -> FloatArray:
    """Torque viscous joint damping applies to the joints, -D v [N m], shape ``(..., 2)``."""
    return -_pair(damping) * np.asarray(v, dtype=float)


def forward_dynamics(
    p: TwoLinkParameters,
    q: ArrayLike,
    v: ArrayLike,
    tau: ArrayLike | None = None,
    *,
    stiffness: ArrayLike | None = None,
    rest_angle: ArrayLike | None = None,
    damping: ArrayLike | None = None,
) -> FloatArray:
    """Joint accelerations [rad/s^2] solving the equation of motion of docs/model.md §2.1, shape ``(..., 2)``.

    ``a = M^-1 (tau - C v - G - K (q - q0) - D v)``, with the 2x2 inverse written out.
    """
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    rhs = (
        -coriolis_vector(p, q, v)
        - gravity_torque(p, q)
        + spring_torque(q, stiffness, rest_angle)
        + damping_torque(v, damping)
    )
    if tau is not None:
        rhs = rhs + np.asarray(tau, dtype=float)
    m = mass_matrix(p, q)
    det = m[..., 0, 0] * m[..., 1, 1] - m[..., 0, 1] * m[..., 1, 0]
    a1 = (m[..., 1, 1] * rhs[..., 0] - m[..., 0, 1] * rhs[..., 1]) / det
    a2 = (m[..., 0, 0] * rhs[..., 1] - m[..., 1, 0] * rhs[..., 0]) / det
    return np.stack([a1, a2], axis=-1)


def inverse_dynamics(
    p: TwoLinkParameters,
    q: ArrayLike,
    v: ArrayLike,
    a: ArrayLike,
    *,
    stiffness: ArrayLike | None = None,
    rest_angle: ArrayLike | None = None,
    damping: ArrayLike | None = None,
) -> FloatArray:
    """Motor torque tau [N m] that produces accelerations ``a``, shape ``(..., 2)``."""
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    a = np.asarray(a, dtype=float)
    m = mass_matrix(p, q)
    return (
        np.einsum("...ij,...j->...i", m, a)
        + coriolis_vector(p, q, v)
        + gravity_torque(p, q)
        - spring_torque(q, stiffness, rest_angle)
        - damping_torque(v, damping)
    )


def energy(
    p: TwoLinkParameters,
    q: ArrayLike,
    v: ArrayLike,
    *,
    stiffness: ArrayLike | None = None,
    rest_angle: ArrayLike | None = None,
) -> Energy:
    """Kinetic, gravitational, spring and total energy [J] (docs/model.md §2.2)."""
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    m = mass_matrix(p, q)
    kinetic = 0.5 * np.einsum("...i,...ij,...j->...", v, m, v)
    gravity = p.m1 * p.g * p.lc1 * np.sin(q[..., 0]) + p.m2 * p.g * (
        p.l1 * np.sin(q[..., 0]) + p.lc2 * np.sin(q[..., 0] + q[..., 1])
    )
    spring = 0.5 * np.sum(_pair(stiffness) * (q - _pair(rest_angle)) ** 2, axis=-1)
    return Energy(kinetic, gravity, spring, kinetic + gravity + spring)


def joint_positions(p: TwoLinkParameters, q: ArrayLike) -> FloatArray:
    """World (x, z) positions [m] of joint 1, joint 2 and the tip, shape ``(..., 3, 2)``."""
    q = np.asarray(q, dtype=float)
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    out = np.zeros(q.shape[:-1] + (3, 2))
    out[..., 1, 0] = p.l1 * np.cos(q1)
    out[..., 1, 1] = p.l1 * np.sin(q1)
    out[..., 2, 0] = out[..., 1, 0] + p.l2 * np.cos(q12)
    out[..., 2, 1] = out[..., 1, 1] + p.l2 * np.sin(q12)
    return out


def state_derivative(
    p: TwoLinkParameters,
    *,
    stiffness: ArrayLike | None = None,
    rest_angle: ArrayLike | None = None,
    damping: ArrayLike | None = None,
) -> Callable[[float, FloatArray], FloatArray]:
    """``f(t, x) -> dx/dt`` for the state ``x = [q1, q2, q1', q2']`` of the free arm.

    The equations of :func:`forward_dynamics` in the general form of
    :mod:`twolink_pin.model.planar` (:func:`~twolink_pin.model.planar.accelerations`, the operations of
    the compiled kernels) on Python floats, one state at a time: an ODE solver that calls
    it once per stage pays about a tenth of the NumPy call overhead.  Units as
    :func:`forward_dynamics`.
    """
    c = PlanarTwoLink.from_parameters(p, stiffness=stiffness, rest_angle=rest_angle, damping=damping)

    def f(_t: float, x: FloatArray) -> FloatArray:
        q1, q2, v1, v2 = float(x[0]), float(x[1]), float(x[2]), float(x[3])
        return np.array([v1, v2, *accelerations(c, q1, q2, v1, v2)])

    return f
