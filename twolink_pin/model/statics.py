r"""Statics: the torque that holds a pose, and the stiffness of the potential there.

With the arm at rest (:math:`\dot q = \ddot q = 0`) the equation of motion reduces to

.. math::

    \tau_{hold}(q) = G(q) + K (q - q_0)

and the potential :math:`V(q) + \tfrac12 (q - q_0)^T K (q - q_0)` has the Hessian

.. math::

    H(q) = \frac{\partial G}{\partial q}(q) + K

(``dG/dq`` from Pinocchio's ``computeGeneralizedGravityDerivatives``).  A pose where
the holding torque is zero is an equilibrium of the free arm; it is stable when ``H``
is positive definite.  Torques [N m], stiffness [N m/rad].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..checks import FloatArray, joint_vector, poses
from .arm import Arm
from .passive import spring_torque


@dataclass(frozen=True)
class HoldingTorque:
    """Motor torque [N m] that holds the arm still at ``q``, shape ``(nv,)`` each.

    Attributes:
        q: The pose [rad].
        without_springs: ``G(q)``: what the motors carry alone.
        with_springs: ``G(q) + K (q - q0)``: what they carry with the arm's springs.
    """

    q: FloatArray
    without_springs: FloatArray
    with_springs: FloatArray

    @property
    def spring_share(self) -> FloatArray:
        """Torque the springs take off the motors, ``-K (q - q0)`` [N m]."""
        return self.without_springs - self.with_springs


def holding_torque(arm: Arm, q: ArrayLike) -> HoldingTorque:
    """The static torque to hold pose ``q`` [rad] (shape ``(nv,)``), without and with springs."""
    q = joint_vector(q, "q", arm.joint_names)
    gravity = arm.gravity_torque(q)
    return HoldingTorque(q=q, without_springs=gravity, with_springs=gravity - arm.spring_torque(q))


def static_residual(arm: Arm, q: ArrayLike, tau: ArrayLike | None = None) -> FloatArray:
    """``G(q) + K (q - q0) - tau`` [N m]: zero at an equilibrium under ``tau``; ``(nv,)``
    for a pose, ``(P, nv)`` for poses ``(P, nv)``."""
    q, stacked = poses(q, "q", arm.joint_names)
    out = arm.gravity_torque(q) - spring_torque(arm.stiffness, arm.rest_angles, q)
    if tau is not None:
        out = out - joint_vector(tau, "tau", arm.joint_names)
    return out if stacked else out[0]


def gravity_stiffness(arm: Arm, q: ArrayLike) -> FloatArray:
    """``dG/dq`` [N m/rad] at ``q``, symmetric (the Hessian of the gravity potential):
    ``(nv, nv)`` for a pose ``(nv,)``, ``(P, nv, nv)`` for poses ``(P, nv)``."""
    q, stacked = poses(q, "q", arm.joint_names)
    data = arm.model.createData()
    dg = np.array([pin.computeGeneralizedGravityDerivatives(arm.model, data, pose) for pose in q])
    dg = 0.5 * (dg + np.swapaxes(dg, -1, -2))
    return dg if stacked else dg[0]


def potential_hessian(arm: Arm, q: ArrayLike) -> FloatArray:
    """Hessian of gravity plus spring potential, ``dG/dq + K`` [N m/rad]: ``(nv, nv)``, or
    ``(P, nv, nv)`` for poses ``(P, nv)``."""
    return gravity_stiffness(arm, q) + np.diag(arm.stiffness)


def potential_energy(arm: Arm, q: ArrayLike) -> float:
    """Gravity plus spring potential energy [J] at ``q``."""
    e = arm.energy(q, np.zeros(arm.nv))
    return float(e.gravity + e.spring)
