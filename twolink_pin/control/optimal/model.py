r"""The arm with its springs and dampers as a Crocoddyl differential action model.

State :math:`x = (q, \dot q)` (Crocoddyl's ``StateVector``: plain angles, ``nq = nv``),
control :math:`u = \tau` the motor torque [N m]:

.. math::

    \ddot q = \mathrm{ABA}\bigl(q, \dot q, u - K (q - q_0) - D \dot q\bigr)

and the cost of a running node (weights ``w_u`` [1/(N m)^2], ``w_x``; terminal nodes
have no control term)

.. math::

    \ell(x, u) = \tfrac12 w_u\,u^T u + \tfrac12 (x - x_{goal})^T W_x (x - x_{goal}).

Derivatives: Pinocchio's ``computeABADerivatives`` at the total joint torque, plus the
chain rule of the passive torques through :math:`M^{-1}`:
:math:`\partial\ddot q/\partial q = \mathrm{ABA}_q - M^{-1} K`,
:math:`\partial\ddot q/\partial\dot q = \mathrm{ABA}_v - M^{-1} D`,
:math:`\partial\ddot q/\partial u = M^{-1}`; the cost's are exact (it is quadratic).
Importing this module imports Crocoddyl (:class:`~twolink_pin.errors.DependencyError`
when it is missing).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ...checks import FloatArray
from ...model.arm import Arm
from ...model.passive import damping_torque, spring_torque
from ._crocoddyl import require_crocoddyl

crocoddyl: Any = require_crocoddyl()  # untyped: its classes are Any to mypy


class SpringArmActionModel(crocoddyl.DifferentialActionModelAbstract):
    """ABA with joint springs and dampers, and a quadratic effort-and-goal cost.

    Args:
        arm: The arm (its springs and damping are in the dynamics).
        x_goal: Goal state ``(2 nv,)`` [rad, rad/s].
        control_weight: ``w_u`` [1/(N m)^2]; 0 for a terminal node.
        state_weights: Diagonal of ``W_x``, ``(2 nv,)``.
        torque_limit: Per-joint limits [N m] (set as the model's control bounds, which
            BoxFDDP honours), or ``None``.
    """

    def __init__(self, arm: Arm, x_goal: ArrayLike, control_weight: float, state_weights: ArrayLike,
                 torque_limit: FloatArray | None = None) -> None:
        nv = arm.nv
        crocoddyl.DifferentialActionModelAbstract.__init__(self, crocoddyl.StateVector(2 * nv), nv, 1)
        self.arm = arm
        self.pin_model = arm.model
        self.x_goal = np.array(x_goal, dtype=float)
        self.control_weight = float(control_weight)
        self.state_weights = np.array(state_weights, dtype=float)
        self.stiffness = arm.stiffness.copy()
        self.rest_angles = arm.rest_angles.copy()
        self.damping = arm.damping.copy()
        if torque_limit is not None:
            self.u_lb = -np.asarray(torque_limit, dtype=float)
            self.u_ub = np.asarray(torque_limit, dtype=float)

    def createData(self) -> Any:  # noqa: N802 - Crocoddyl's name
        """A new :class:`SpringArmActionData` for this model."""
        return SpringArmActionData(self)

    def _torque(self, x: FloatArray, u: FloatArray) -> FloatArray:
        nv = self.arm.nv
        return u + spring_torque(self.stiffness, self.rest_angles, x[:nv]) + damping_torque(self.damping, x[nv:])

    def calc(self, data: Any, x: FloatArray, u: FloatArray | None = None) -> None:
        """Acceleration ``data.xout`` [rad/s^2] and cost ``data.cost`` at ``(x, u)`` (``u=None``: terminal, u = 0)."""
        nv = self.arm.nv
        x = np.asarray(x)
        uu = np.zeros(nv) if u is None else np.asarray(u)
        data.xout[:] = pin.aba(self.pin_model, data.pinocchio, x[:nv], x[nv:], self._torque(x, uu))
        dx = x - self.x_goal
        data.cost = 0.5 * float(np.dot(self.state_weights * dx, dx)) + 0.5 * self.control_weight * float(uu @ uu)

    def calcDiff(self, data: Any, x: FloatArray, u: FloatArray | None = None) -> None:  # noqa: N802 - Crocoddyl's name
        """Dynamics Jacobians ``Fx (nv, 2 nv)``, ``Fu (nv, nv)`` and the cost's gradient and Hessian."""
        nv = self.arm.nv
        x = np.asarray(x)
        uu = np.zeros(nv) if u is None else np.asarray(u)
        ddq_dq, ddq_dv, minv = pin.computeABADerivatives(self.pin_model, data.pinocchio, x[:nv], x[nv:],
                                                         self._torque(x, uu))
        minv = np.triu(minv) + np.triu(minv, 1).T
        data.Fx[:, :nv] = ddq_dq - minv * self.stiffness[np.newaxis, :]
        data.Fx[:, nv:] = ddq_dv - minv * self.damping[np.newaxis, :]
        data.Fu[:, :] = minv
        data.Lx[:] = self.state_weights * (x - self.x_goal)
        data.Lxx[:, :] = np.diag(self.state_weights)
        data.Lu[:] = self.control_weight * uu
        data.Luu[:, :] = self.control_weight * np.eye(nv)
        data.Lxu[:, :] = 0.0


class SpringArmActionData(crocoddyl.DifferentialActionDataAbstract):
    """Crocoddyl's data of :class:`SpringArmActionModel`, with its own Pinocchio data."""

    def __init__(self, model: SpringArmActionModel) -> None:
        crocoddyl.DifferentialActionDataAbstract.__init__(self, model)
        self.pinocchio = model.pin_model.createData()
