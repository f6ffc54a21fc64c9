r"""Computed torque: inverse dynamics along a reference motion plus PD on the error.

.. math::

    \tau = M(q)\bigl(\ddot q_{ref} + K_d (\dot q_{ref} - \dot q) + K_p (q_{ref} - q)\bigr)
           + C(q, \dot q)\dot q + G(q) + K (q - q_0) + D \dot q

(the arm's own inverse dynamics, springs and damping included, at the commanded
acceleration).  On the model it cancels the dynamics exactly, so without saturation the
error :math:`e = q_{ref} - q` obeys the linear, decoupled

.. math::

    \ddot e + K_d \dot e + K_p e = 0

whatever the springs: each joint decays at the rate of its own second-order system
(:meth:`ComputedTorque.error_eigenvalues`).  Here ``kp`` [1/s^2] and ``kd`` [1/s]
multiply accelerations; ``kp = w^2, kd = 2 w`` is critically damped at ``w`` [rad/s].
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..analysis.motions import Motion
from ..checks import FloatArray
from ..model.arm import Arm
from ..model.passive import damping_torque, spring_torque
from .base import Controller
from .gains import check_holdable, gain_matrix
from .reference import Reference


class ComputedTorque(Controller):
    """Inverse-dynamics feed-forward along ``motion`` plus PD on the error, saturated.

    Args:
        arm: The arm (its model gives M, C, G, K, D).
        motion: The reference (a timed :class:`Motion`, e.g. :func:`~twolink_pin.analysis.quintic`).
        kp: Position gain [1/s^2], positive definite.
        kd: Velocity gain [1/s], positive semidefinite.
        torque_limit: Per-joint limit [N m], or ``None``.

    Raises:
        ParameterError: bad gains, or a limit below the torque holding the motion's end pose.
        StateError: the motion's joints are not the arm's, or it is not timed.
    """

    name = "computed-torque"

    def __init__(self, arm: Arm, motion: Motion, kp: ArrayLike, kd: ArrayLike, *,
                 torque_limit: ArrayLike | None = None) -> None:
        super().__init__(arm, torque_limit)
        motion.check_arm(arm)
        self.reference = Reference(motion)
        self.kp = gain_matrix(kp, "kp", arm.joint_names, definite=True, unit="1/s^2")
        self.kd = gain_matrix(kd, "kd", arm.joint_names, definite=False, unit="1/s")
        self._model = arm.model
        self._data = arm.model.createData()
        self._k, self._rest, self._d = arm.stiffness.copy(), arm.rest_angles.copy(), arm.damping.copy()
        q_end = motion.q[-1]
        check_holdable(self.torque_limit, self.law(self.reference.t_end + 1.0, q_end, np.zeros(arm.nv)),
                       arm.joint_names, f"the motion's end pose {np.round(q_end, 4).tolist()} rad")

    def target(self, t: float) -> FloatArray:
        """``q_ref(t)`` [rad] of the reference motion (its end pose after it ends)."""
        return self.reference(t)[0]

    def commanded_acceleration(self, t: float, q: FloatArray, v: FloatArray) -> FloatArray:
        """``a_ref + kd (v_ref - v) + kp (q_ref - q)`` [rad/s^2] for states ``(B, nv)``."""
        q_ref, v_ref, a_ref = self.reference(t)
        return a_ref + (v_ref - v) @ self.kd.T + (q_ref - q) @ self.kp.T

    def law_batch(self, t: float, q: FloatArray, v: FloatArray) -> FloatArray:
        """The unsaturated torque [N m] of ``B`` states ``(B, nv)``."""
        a = self.commanded_acceleration(t, q, v)
        tau = np.empty_like(q)
        for i in range(q.shape[0]):
            tau[i] = pin.rnea(self._model, self._data, q[i], v[i], a[i])
        return tau - spring_torque(self._k, self._rest, q) - damping_torque(self._d, v)

    def error_eigenvalues(self) -> np.ndarray:
        """Eigenvalues [1/s] of ``e'' + kd e' + kp e = 0``, ``(2 nv,)`` complex: the error's decay rates."""
        nv = self.arm.nv
        a = np.zeros((2 * nv, 2 * nv))
        a[:nv, nv:] = np.eye(nv)
        a[nv:, :nv] = -self.kp
        a[nv:, nv:] = -self.kd
        return np.linalg.eigvals(a)

    def describe(self) -> str:
        """One line: the reference, gains and limit."""
        return (f"computed torque along {self.reference.motion.description}, kp = {np.diag(self.kp).tolist()} 1/s^2, "
                f"kd = {np.diag(self.kd).tolist()} 1/s"
                + ("" if self.torque_limit is None else f", torque limit {self.torque_limit.tolist()} N m"))
