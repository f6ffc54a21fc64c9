r"""Joint PD control with gravity and spring compensation.

.. math::

    \tau = K_p (q_{ref} - q) - K_d \dot q + \underbrace{G(q)}_{\text{gravity}}
           + \underbrace{K (q - q_0)}_{\text{springs}}

The compensation is the model's own holding torque at the measured pose, so with both
terms the pose :math:`q_{ref}` is an equilibrium whatever the gains, and near it the
error obeys :math:`M(q_{ref})\,\ddot e + K_d \dot e + K_p e = 0` (:meth:`JointPD.error_dynamics`).

Leave the spring term out (``compensate="gravity"``) and the spring pulls the arm off
the reference until the PD term balances it: the equilibrium solves
:math:`K_p (q_{ref} - q) = K (q - q_0)`, a sag
:math:`q_{ref} - q = (K_p + K)^{-1} K (q_{ref} - q_0)`, about :math:`K/K_p` of the
spring's wind-up for stiff gains (:meth:`JointPD.predicted_sag`).  Gains: ``kp``
[N m/rad], ``kd`` [N m s/rad].
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..checks import FloatArray, joint_vector
from ..errors import ParameterError
from ..model.arm import Arm
from ..model.passive import spring_torque
from .base import Controller
from .gains import check_holdable, gain_matrix

#: What :class:`JointPD` may add to the PD term.
COMPENSATIONS = ("gravity+springs", "gravity", "none")


class JointPD(Controller):
    """``tau = kp (q_ref - q) - kd v + [G(q)] + [K (q - q0)]``, saturated.

    Args:
        arm: The arm (its model gives G and K).
        q_ref: Pose to hold [rad], ``(nv,)``.
        kp: Stiffness gain [N m/rad] (number, per joint, or matrix), positive definite.
        kd: Damping gain [N m s/rad], positive semidefinite.
        compensate: ``"gravity+springs"`` (default), ``"gravity"`` (no spring term: the
            arm sags) or ``"none"``.
        torque_limit: Per-joint limit [N m] (number or ``(nv,)``), or ``None``.

    Raises:
        ParameterError: bad gains, an unknown compensation, or a torque limit below the
            torque that holds ``q_ref`` (compensation included).
        StateError: ``q_ref`` of the wrong shape or not finite.
    """

    name = "pd"

    def __init__(self, arm: Arm, q_ref: ArrayLike, kp: ArrayLike, kd: ArrayLike, *,
                 compensate: str = "gravity+springs", torque_limit: ArrayLike | None = None) -> None:
        super().__init__(arm, torque_limit)
        if compensate not in COMPENSATIONS:
            raise ParameterError(f"compensate must be one of {', '.join(COMPENSATIONS)}, got {compensate!r}",
                                 name="compensate", value=compensate)
        self.q_ref = joint_vector(q_ref, "q_ref", arm.joint_names)
        self.kp = gain_matrix(kp, "kp", arm.joint_names, definite=True, unit="N m/rad")
        self.kd = gain_matrix(kd, "kd", arm.joint_names, definite=False, unit="N m s/rad")
        self.compensate = compensate
        self._gravity = compensate != "none"
        self._springs = compensate == "gravity+springs"
        self._model = arm.model
        self._data = arm.model.createData()
        self._k = arm.stiffness.copy()
        self._rest = arm.rest_angles.copy()
        check_holdable(self.torque_limit, self.law(0.0, self.q_ref, np.zeros(arm.nv)), arm.joint_names,
                       f"q_ref = {self.q_ref.tolist()} rad")

    def target(self, t: float) -> FloatArray:
        """``q_ref`` [rad], at every time."""
        return self.q_ref

    def law_batch(self, t: float, q: FloatArray, v: FloatArray) -> FloatArray:
        """The unsaturated PD torque [N m] of ``B`` states ``(B, nv)``."""
        tau = (self.q_ref - q) @ self.kp.T - v @ self.kd.T
        if self._gravity:
            for i in range(q.shape[0]):
                tau[i] += pin.computeGeneralizedGravity(self._model, self._data, q[i])
        if self._springs:
            tau -= spring_torque(self._k, self._rest, q)
        return tau

    def predicted_equilibrium(self) -> FloatArray:
        r"""The pose [rad] where the closed loop comes to rest, ``(nv,)``.

        With full compensation it is ``q_ref``; with gravity only it solves
        :math:`K_p (q_{ref} - q) = K (q - q_0)` (exact: the spring is linear in the joint
        angle and gravity is cancelled at every pose).  Without any compensation the
        rest pose solves a nonlinear equation this method does not: it raises.

        Raises:
            ParameterError: with ``compensate="none"``.
        """
        if self.compensate == "gravity+springs":
            return self.q_ref.copy()
        if self.compensate == "gravity":
            k = np.diag(self._k)
            return np.linalg.solve(self.kp + k, self.kp @ self.q_ref + k @ self._rest)
        raise ParameterError("without compensation the rest pose depends on gravity: no closed form",
                             name="compensate", value=self.compensate)

    def predicted_sag(self) -> FloatArray:
        """``q_ref - q_rest`` [rad], ``(nv,)``: how far the arm settles from the reference
        (zero with full compensation; ``(kp + K)^-1 K (q_ref - q0)`` without the spring term)."""
        return self.q_ref - self.predicted_equilibrium()

    def error_dynamics(self) -> FloatArray:
        r"""State matrix [1/s^2, 1/s] of the error ``(e, e')`` near the rest pose, ``(2 nv, 2 nv)``:
        :math:`\ddot e = -M^{-1} (K_p + K_{left}) e - M^{-1} K_d \dot e`, where :math:`K_{left}`
        is the spring stiffness the compensation leaves in (0 with full compensation)."""
        q_rest = self.predicted_equilibrium()
        minv = np.linalg.inv(self.arm.mass_matrix(q_rest))
        stiffness = self.kp + (np.diag(self._k) if self.compensate == "gravity" else 0.0)
        nv = self.arm.nv
        a = np.zeros((2 * nv, 2 * nv))
        a[:nv, nv:] = np.eye(nv)
        a[nv:, :nv] = -minv @ stiffness
        a[nv:, nv:] = -minv @ (self.kd + np.diag(self.arm.damping))
        return a

    def describe(self) -> str:
        """One line: gains, reference, compensation and limit."""
        return (f"joint PD to q_ref = {np.round(self.q_ref, 4).tolist()} rad, "
                f"kp = {np.diag(self.kp).tolist()} N m/rad, "
                f"kd = {np.diag(self.kd).tolist()} N m s/rad, compensating {self.compensate}"
                + ("" if self.torque_limit is None else f", torque limit {self.torque_limit.tolist()} N m"))
