r"""What every controller shares: the call ``tau = controller(t, q, v)``, its batched
form, and torque saturation.

A controller computes its control law, then clips each joint's torque to
:math:`[-\tau^{max}_i, \tau^{max}_i]` when it has a torque limit:

.. math::

    \tau = \mathrm{clip}\bigl(\tau_{law}(t, q, \dot q), -\tau^{max}, \tau^{max}\bigr)

``controller(t, q, v)`` is the :data:`~twolink_pin.simulation.motion.TorqueFunction` that
:func:`twolink_pin.simulate` takes; ``controller.batch(t, q, v)`` does the same for
``(B, nv)`` arrays (for :func:`~twolink_pin.control.batch.simulate_closed_loop_batch`).
Controllers hold no state between calls, so calls in any order (an adaptive
integrator's rejected steps included) give the same torques; saturation is reported
from the samples of a run (:func:`~twolink_pin.control.metrics.control_report`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import ArrayLike

from ..checks import FloatArray
from ..errors import SimulationError
from ..model.arm import Arm
from .gains import torque_limits


class Controller(ABC):
    """Base class: subclasses implement :meth:`law_batch` (and may override :meth:`law`).

    Attributes:
        arm: The arm the law was designed for.
        torque_limit: Per-joint limits [N m], ``(nv,)``, or ``None`` (no saturation).
        name: Short name for tables (``"pd"``, ``"computed-torque"``, ``"lqr"``).
    """

    name = "controller"

    def __init__(self, arm: Arm, torque_limit: ArrayLike | None = None) -> None:
        self.arm = arm
        self.torque_limit = torque_limits(torque_limit, arm.joint_names)

    # ------------------------------------------------------------------ the law
    @abstractmethod
    def law_batch(self, t: float, q: FloatArray, v: FloatArray) -> FloatArray:
        """The unsaturated torque [N m], ``(B, nv)``, for states ``q, v`` ``(B, nv)`` at time ``t`` [s]."""

    @abstractmethod
    def target(self, t: float) -> FloatArray:
        """The pose [rad], ``(nv,)``, the controller drives the arm to at time ``t`` [s] (its tracking reference)."""

    def law(self, t: float, q: FloatArray, v: FloatArray) -> FloatArray:
        """The unsaturated torque [N m], ``(nv,)``, at one state."""
        return self.law_batch(t, q[np.newaxis, :], v[np.newaxis, :])[0]

    # ------------------------------------------------------------------ the torque applied
    def saturate(self, tau: FloatArray) -> FloatArray:
        """``tau`` [N m] clipped to the torque limit (unchanged without one); any shape ``(..., nv)``."""
        if self.torque_limit is None:
            return tau
        return np.clip(tau, -self.torque_limit, self.torque_limit)

    def __call__(self, t: float, q: FloatArray, v: FloatArray) -> FloatArray:
        """The torque applied [N m], ``(nv,)``: the law, saturated.

        Raises:
            SimulationError: the law gave a non-finite torque (it names the time and state).
        """
        tau = np.asarray(self.law(t, np.asarray(q, dtype=float), np.asarray(v, dtype=float)), dtype=float)
        if not np.all(np.isfinite(tau)):
            raise SimulationError(
                f"controller {self.name} returned a non-finite torque {tau.tolist()} at t = {t:.6g} s "
                f"(q = {np.asarray(q).tolist()}, v = {np.asarray(v).tolist()})",
                time=float(t), quantity="tau",
            )
        return self.saturate(tau)

    def batch(self, t: float, q: FloatArray, v: FloatArray) -> FloatArray:
        """The torques applied [N m], ``(B, nv)``, to ``B`` states ``(B, nv)``: the law, saturated.

        Rows whose law is not finite stay non-finite (the batch integrator marks them).
        """
        return self.saturate(np.asarray(self.law_batch(t, q, v), dtype=float))

    def describe(self) -> str:
        """One line: the controller and its settings."""
        limit = "" if self.torque_limit is None else f", torque limit {self.torque_limit.tolist()} N m"
        return f"{self.name}{limit}"
