"""Closed-loop control of spring-attached arms, and (with the ``optimal`` extra) optimal motions.

Controllers are callables ``tau = controller(t, q, v)`` that :func:`twolink_pin.simulate`
takes as ``torque=``, with a batched form ``controller.batch(t, q, v)`` for
:func:`simulate_closed_loop_batch`; each has an optional per-joint torque limit.
One module per concept: :mod:`.pd` (joint PD with gravity and spring compensation),
:mod:`.computed_torque`, :mod:`.lqr`, :mod:`.base` (saturation), :mod:`.gains` (checks),
:mod:`.reference` (a motion as a function of time), :mod:`.metrics` (tracking error,
torque, motor energy, saturation), :mod:`.batch` (many closed-loop runs, region of
attraction) and :mod:`.optimal` (Crocoddyl, imported only when used).
"""

from .base import Controller
from .batch import ClosedLoopBatch, RegionOfAttraction, region_of_attraction, simulate_closed_loop_batch
from .computed_torque import ComputedTorque
from .gains import gain_matrix, torque_limits
from .lqr import LQR
from .metrics import ControlReport, Saturation, control_report, run_controller
from .pd import COMPENSATIONS, JointPD
from .reference import Reference

__all__ = [
    "COMPENSATIONS",
    "LQR",
    "ClosedLoopBatch",
    "ComputedTorque",
    "ControlReport",
    "Controller",
    "JointPD",
    "Reference",
    "RegionOfAttraction",
    "Saturation",
    "control_report",
    "gain_matrix",
    "region_of_attraction",
    "run_controller",
    "simulate_closed_loop_batch",
    "torque_limits",
]
