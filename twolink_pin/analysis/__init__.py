"""Analysis of any arm the library loads: statics and equilibria, linearisation and
modes, RK4 time-step advice, torque profiles along prescribed motions, spring design.

One module per concept: :mod:`.statics`, :mod:`.equilibria`, :mod:`.linearisation`,
:mod:`.modes`, :mod:`.time_step`, :mod:`.motions`, :mod:`.torques`,
:mod:`.spring_design`; :mod:`.plots` (matplotlib, imported lazily) and
:mod:`.report` (the ``twolink reproduce`` section) build on them.
"""

from ..model.linearisation import LinearModel, linearise
from ..model.statics import HoldingTorque, holding_torque, potential_hessian, static_residual
from ..simulation.time_step import (
    TimeStepAdvice,
    check_time_step,
    rk4_stability_radius,
    time_step_advice,
)
from .equilibria import Equilibrium, classify, find_equilibria
from .modes import ModalAnalysis, Mode, modal_analysis
from .motions import Motion, from_trajectory, pose_grid, poses, quintic, sinusoid
from .spring_design import SpringDesign, design_springs
from .torques import TorqueComparison, TorqueProfile, compare_torques, torque_profile

__all__ = [
    "Equilibrium",
    "HoldingTorque",
    "LinearModel",
    "ModalAnalysis",
    "Mode",
    "Motion",
    "SpringDesign",
    "TimeStepAdvice",
    "TorqueComparison",
    "TorqueProfile",
    "check_time_step",
    "classify",
    "compare_torques",
    "design_springs",
    "find_equilibria",
    "from_trajectory",
    "holding_torque",
    "linearise",
    "modal_analysis",
    "pose_grid",
    "poses",
    "potential_hessian",
    "quintic",
    "rk4_stability_radius",
    "sinusoid",
    "static_residual",
    "time_step_advice",
    "torque_profile",
]
