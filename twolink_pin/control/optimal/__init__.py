"""Optimal motions of spring-attached arms with Crocoddyl (the ``optimal`` extra).

:func:`solve_optimal` solves a minimum-effort :class:`Task` (a rest-to-rest
:func:`move`, a :func:`swing_up`) with FDDP (BoxFDDP under a torque limit) on
:class:`~.model.SpringArmActionModel`, the arm's dynamics with its springs and dampers;
:func:`replay` plays them on the arm through :func:`twolink_pin.simulate`, closing the
loop with the solver's own Riccati gains (or open loop), one hold interval at a time;
:func:`compare_springs` and :func:`co_design` answer which springs make the job cheapest.

Crocoddyl is imported only when a problem is built: this package imports without it,
and a solve then raises :class:`~twolink_pin.errors.DependencyError` with the install
command.
"""

from ._crocoddyl import INSTALL, require_crocoddyl
from .solve import GOAL_TOLERANCE, STATUSES, GoalError, OptimalMotion, motor_energy, replay, rollout, solve_optimal
from .study import (
    SPRING_CHOICES,
    SPRING_NAMES,
    CoDesign,
    Comparison,
    Round,
    Row,
    co_design,
    compare_springs,
    comparison_figure,
    designed_springs,
    spring_set,
)
from .tasks import Task, move, parse_task, swing_up

__all__ = [
    "GOAL_TOLERANCE",
    "INSTALL",
    "SPRING_CHOICES",
    "SPRING_NAMES",
    "STATUSES",
    "CoDesign",
    "Comparison",
    "GoalError",
    "OptimalMotion",
    "Round",
    "Row",
    "Task",
    "co_design",
    "compare_springs",
    "comparison_figure",
    "designed_springs",
    "motor_energy",
    "move",
    "parse_task",
    "replay",
    "require_crocoddyl",
    "rollout",
    "solve_optimal",
    "spring_set",
    "swing_up",
]
