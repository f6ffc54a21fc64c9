r"""The continuous-time linear model of an arm about a state, from ABA derivatives.

With the state :math:`x = (q, \dot q)` and input :math:`\tau`, the arm is
:math:`\dot x = f(x, \tau) = (\dot q,\ \mathrm{FD}(q, \dot q, \tau))` where FD is
:meth:`Arm.forward_dynamics` (springs and damping included).  About
:math:`(\bar q, \bar v, \bar\tau)`:

.. math::

    \delta\dot x = A\,\delta x + B\,\delta\tau, \qquad
    A = \begin{bmatrix} 0 & I \\ \partial a/\partial q & \partial a/\partial \dot q \end{bmatrix},
    \qquad
    B = \begin{bmatrix} 0 \\ M^{-1} \end{bmatrix}

with the Jacobians from Pinocchio's ``computeABADerivatives`` and the springs' and
dampers' chain rule (:meth:`Arm.forward_dynamics_derivatives`).  At rest
:math:`\partial a/\partial q = -M^{-1} (\partial G/\partial q + K)`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..checks import FloatArray, joint_vector, poses
from ..errors import StateError
from .arm import Arm
from .statics import potential_hessian, static_residual


@dataclass(frozen=True)
class LinearModel:
    """``d(dx)/dt = A dx + B dtau + drift`` about ``(q, v, tau)``.

    Attributes:
        q: Angles [rad] of the linearisation point, ``(nv,)``.
        v: Velocities [rad/s], ``(nv,)``.
        tau: Motor torque [N m], ``(nv,)``.
        A: State matrix, ``(2 nv, 2 nv)``; state order ``(q, v)``.
        B: Input matrix [1/(kg m^2)], ``(2 nv, nv)``.
        drift: ``f(q, v, tau)`` itself, ``(2 nv,)``: zero at an equilibrium.
        mass_matrix: ``M(q)`` [kg m^2], ``(nv, nv)``.
    """

    q: FloatArray
    v: FloatArray
    tau: FloatArray
    A: FloatArray
    B: FloatArray
    drift: FloatArray
    mass_matrix: FloatArray

    @property
    def nv(self) -> int:
        """Number of joints (the size of ``q``)."""
        return self.q.shape[0]

    @property
    def is_equilibrium(self) -> bool:
        """Whether the point is (to rounding) an equilibrium: ``drift`` vanishes."""
        scale = max(1.0, float(np.max(np.abs(self.A))))
        return bool(np.max(np.abs(self.drift)) <= 1e-9 * scale)


def linearise(arm: Arm, q: ArrayLike, v: ArrayLike | None = None, tau: ArrayLike | None = None) -> LinearModel:
    """Linearise the arm about ``(q, v, tau)``.

    Args:
        arm: The arm.
        q: Angles [rad], ``(nv,)``.
        v: Velocities [rad/s], default zero.
        tau: Motor torque [N m]. Default: the torque that holds the arm still at ``q``
            (``G(q) + K (q - q0)``, zero at a free equilibrium), so that ``(q, 0)``
            is an equilibrium of the linear model when ``v`` is zero.

    Returns:
        The :class:`LinearModel`.
    """
    q = joint_vector(q, "q", arm.joint_names)
    v = np.zeros(arm.nv) if v is None else joint_vector(v, "v", arm.joint_names)
    if tau is None:
        with np.errstate(over="ignore", invalid="ignore"):
            tau = static_residual(arm, q)  # G(q) + K (q - q0)
        _refuse_overflow(arm, q, tau)
    else:
        tau = joint_vector(tau, "tau", arm.joint_names)
    da_dq, da_dv, minv = arm.forward_dynamics_derivatives(q, v, tau)
    nv = arm.nv
    a = np.zeros((2 * nv, 2 * nv))
    a[:nv, nv:] = np.eye(nv)
    a[nv:, :nv] = da_dq
    a[nv:, nv:] = da_dv
    b = np.zeros((2 * nv, nv))
    b[nv:, :] = minv
    drift = np.concatenate([v, arm.forward_dynamics(q, v, tau)])
    return LinearModel(q=q, v=v, tau=np.asarray(tau, dtype=float), A=a, B=b, drift=drift,
                       mass_matrix=arm.mass_matrix(q))


def _refuse_overflow(arm: Arm, q: FloatArray, tau: FloatArray) -> None:
    """Refuse a holding torque ``tau`` [N m] at ``q`` [rad] that overflows float64, naming the joints."""
    overflowing = [name for name, t in zip(arm.joint_names, tau, strict=True) if not np.isfinite(t)]
    if overflowing:
        raise StateError(
            f"the torque that holds the arm still at q = {q.tolist()} rad, G(q) + K (q - q0), overflows "
            f"float64 at joint(s) {', '.join(overflowing)}: stiffness {arm.stiffness.tolist()} N m/rad",
            name="q", value=q.tolist())


def rest_state_matrices(arm: Arm, q: ArrayLike) -> FloatArray:
    r"""The state matrix ``A`` of :func:`linearise` at rest, held still at each pose:
    ``(P, 2 nv, 2 nv)`` for poses ``q (P, nv)`` [rad].

    Held by the torque :math:`G(q) + K (q - q_0)`, the arm's acceleration has
    :math:`\partial a/\partial q = -M^{-1} (\partial G/\partial q + K)` and
    :math:`\partial a/\partial \dot q = -M^{-1} D`: from the mass matrix and the
    potential's Hessian (:func:`~twolink_pin.model.statics.potential_hessian`) instead of
    ABA's derivatives, the same matrix (the term of :math:`\partial M^{-1}/\partial q`
    multiplies the zero net torque) at a fraction of the cost per pose.  A holding torque
    that overflows is refused, as by :func:`linearise`.
    """
    q, _ = poses(q, "q", arm.joint_names)
    with np.errstate(over="ignore", invalid="ignore"):
        holding = static_residual(arm, q)  # G(q) + K (q - q0)
    for pose, tau in zip(q, holding, strict=True):
        _refuse_overflow(arm, pose, tau)
    nv = arm.nv
    forces = np.concatenate([potential_hessian(arm, q), np.broadcast_to(np.diag(arm.damping), (q.shape[0], nv, nv))],
                            axis=2)  # [dG/dq + K, D]
    out = np.zeros((q.shape[0], 2 * nv, 2 * nv))
    out[:, :nv, nv:] = np.eye(nv)
    out[:, nv:, :] = -np.linalg.solve(arm.mass_matrix(q), forces)
    return out
