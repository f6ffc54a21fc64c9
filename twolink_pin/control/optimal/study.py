r"""Which springs make the optimal motion cheapest: a comparison, and spring-motion co-design.

:func:`compare_springs` solves one task on the arm with each spring set asked for
(:data:`SPRING_CHOICES` by default) and tabulates the effort, peak torque, motor energy,
solver iterations and time:

- ``"none"``: no springs;
- any name of the caller's ``named`` spring sets (``twolink optimal`` and ``twolink
  reproduce`` pass the paper's preloaded springs as ``"paper"``);
- ``"designed"``: what :func:`~twolink_pin.analysis.design_springs` recommends for the
  task's quintic rest-to-rest reference (a designer's choice before any optimisation);
- ``"arm"``: the arm's own springs, as loaded (not compared by default);
- ``"co-designed"``: the result of :func:`co_design`.

:func:`co_design` alternates the two optimisations this library has: the motion for
the springs (FDDP, springs fixed) and the springs for the motion (``design_springs``,
motion fixed: a least-squares problem, exact).  Both lower the same objective
:math:`\int \lVert\tau\rVert^2 dt` (the spring design weights the knots equally, as the
effort does), so the effort falls round by round until a round saves less than
``tolerance``; each round's springs and effort are kept.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..._figures import new_figure
from ...analysis.motions import quintic
from ...analysis.plots import save_figure
from ...analysis.spring_design import design_springs
from ...checks import FloatArray, integer, json_compatible, positive
from ...errors import ParameterError
from ...model.arm import Arm
from ...model.parameters import Spring
from ...model.passive import spring_torque
from ...simulation.trajectory import Trajectory
from .solve import MAX_KNOT_ITERATIONS, GoalError, OptimalMotion, check_solve_work, motor_energy, replay, solve_optimal
from .tasks import Task

SPRING_CHOICES = ("none", "designed")
#: Every name :func:`spring_set` knows without ``named`` sets: the choices compared by default, and
#: ``"arm"`` (the arm's own springs).
SPRING_NAMES = (*SPRING_CHOICES, "arm")
#: Spring sets given by name, e.g. ``{"paper": PAPER_SPRINGS}``.
NamedSprings = Mapping[str, Sequence[Spring]]


def designed_springs(arm: Arm, task: Task, samples: int = 201) -> tuple[Spring, ...]:
    """``design_springs`` for the task's quintic rest-to-rest reference (the arm's own springs ignored)."""
    nv = arm.nv
    motion = quintic(task.x_start[:nv], task.x_goal[:nv], task.duration, samples=samples)
    return design_springs(arm.replace(springs=[Spring(0.0, 0.0)] * nv), motion).springs


def spring_set(arm: Arm, task: Task, choice: str, named: NamedSprings | None = None) -> tuple[Spring, ...]:
    """The springs of ``choice`` for ``task``: one of :data:`SPRING_NAMES` or of ``named``.

    Raises:
        ParameterError: an unknown choice, or a named set for another number of joints.
    """
    nv = arm.nv
    if named is not None and choice in named:
        springs = tuple(named[choice])
        if len(springs) != nv:
            raise ParameterError(f"the {choice!r} springs are for {len(springs)} joints; {arm.source} has {nv}",
                                 name="springs", value=choice)
        return springs
    if choice == "none":
        return (Spring(0.0, 0.0),) * nv
    if choice == "designed":
        return designed_springs(arm, task)
    if choice == "arm":
        return tuple(arm.springs)
    known = ", ".join([*SPRING_NAMES, *(named or {})])
    raise ParameterError(f"springs must be one of {known}, got {choice!r}", name="springs", value=choice)


@dataclass(frozen=True)
class Row:
    """One line of the comparison: a spring set, its optimal motion and its cost.

    Attributes:
        label: The spring set's name.
        springs: The springs.
        result: The :class:`OptimalMotion`.
        positive_work: Motor energy ``sum_i int max(tau_i v_i, 0) dt`` of the feedback replay [J].
        absolute_work: ``sum_i int |tau_i v_i| dt`` [J].
        replay_error: ``|x(T)|`` of the open-loop replay minus the solution's final state.
        open_loop: The open-loop replay's final state against the goal.
        closed_loop: The feedback replay's (the solver's gains closing the loop) against the goal.
        run: The feedback replay.
    """

    label: str
    springs: tuple[Spring, ...]
    result: OptimalMotion
    positive_work: float
    absolute_work: float
    replay_error: float
    open_loop: GoalError
    closed_loop: GoalError
    run: Trajectory

    @property
    def status(self) -> str:
        """The result's status; ``"missed the goal"`` also when its feedback replay ends outside the tolerance."""
        if self.result.status == "solved" and not self.closed_loop.within(self.result.tolerance):
            return "missed the goal"
        return self.result.status

    @property
    def reason(self) -> str:
        """The status in words: the solver's, then the replay's end."""
        return (f"{self.result.reason}; replayed on the arm with the solver's feedback it ends {self.closed_loop} "
                f"from the goal (open loop {self.open_loop})")

    def to_dict(self) -> dict:
        """JSON-ready numbers."""
        return json_compatible({"label": self.label, **self.result.summary(), "status": self.status,
                                "reason": self.reason, "positive_work": self.positive_work,
                                "absolute_work": self.absolute_work, "replay_error": self.replay_error,
                                "open_loop_angle_error": self.open_loop.angle,
                                "open_loop_velocity_error": self.open_loop.velocity,
                                "feedback_angle_error": self.closed_loop.angle,
                                "feedback_velocity_error": self.closed_loop.velocity})


def _end(run: Trajectory) -> FloatArray:
    return np.concatenate([run.q[-1], run.v[-1]])


def played(label: str, springs: Sequence[Spring], sprung: Arm, result: OptimalMotion) -> Row:
    """The :class:`Row` of ``result`` on ``sprung`` (the arm with ``springs``): replayed with feedback and open loop."""
    closed = replay(sprung, result)
    opened = replay(sprung, result, feedback=False)
    pos, absolute = motor_energy(closed)
    goal = result.task.x_goal
    return Row(label, tuple(springs), result, pos, absolute, float(np.linalg.norm(_end(opened) - result.x[-1])),
               GoalError.of(_end(opened), goal), GoalError.of(_end(closed), goal), closed)


def evaluate(arm: Arm, task: Task, label: str, springs: Sequence[Spring], **solve_options: Any) -> Row:
    """Solve ``task`` on ``arm`` with ``springs``, replay it, and make the :class:`Row`."""
    sprung = arm.replace(springs=list(springs))
    return played(label, springs, sprung, solve_optimal(sprung, task, **solve_options))


@dataclass(frozen=True)
class Round:
    """One round of co-design: the springs used and the effort of the motion optimised for them."""

    index: int
    springs: tuple[Spring, ...]
    effort: float
    iterations: int


@dataclass(frozen=True)
class CoDesign:
    """The rounds of :func:`co_design` and the best springs found.

    Attributes:
        rounds: Every round, round 0 the arm without springs.
        best: The round of least effort.
        row: The comparison :class:`Row` of the best springs.
        stopped: Why the loop ended.
    """

    rounds: tuple[Round, ...]
    best: Round
    row: Row
    stopped: str

    def table(self) -> str:
        """The rounds as Markdown: springs (k [N m/rad], q0 [rad]) and effort."""
        lines = ["| round | k [N m/rad] @ q0 [rad], per joint | effort [N^2 m^2 s] | iterations |",
                 "| ---: | --- | ---: | ---: |"]
        for r in self.rounds:
            springs = "; ".join(f"{s.stiffness:.3g} @ {s.rest_angle:.3g}" for s in r.springs)
            lines.append(f"| {r.index} | {springs} | {r.effort:.4g} | {r.iterations} |")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """JSON-ready rounds."""
        return json_compatible({
            "rounds": [{"round": r.index, "stiffness": [s.stiffness for s in r.springs],
                        "rest_angles": [s.rest_angle for s in r.springs], "effort": r.effort,
                        "iterations": r.iterations} for r in self.rounds],
            "best_round": self.best.index, "stopped": self.stopped})


def co_design(arm: Arm, task: Task, *, max_rounds: int = 20, tolerance: float = 1e-3,
              progress: Callable[[str], None] | None = None, **solve_options: Any) -> CoDesign:
    """Alternate motion and spring optimisation from no springs until the effort stops falling.

    Round 0 solves the motion without springs; round ``i`` designs springs for round
    ``i - 1``'s motion (its knots, weighted as the effort weighs them) and re-solves the
    motion with them, warm-started from the previous torques shifted by the change of
    spring torque.  The loop ends when a round saves less than ``tolerance`` (relative)
    or after ``max_rounds``.
    """
    tell = progress or (lambda message: None)
    nv = arm.nv
    rounds_cap = integer(max_rounds, "max_rounds", minimum=1)
    tolerance = positive(tolerance, "tolerance")
    springs: tuple[Spring, ...] = (Spring(0.0, 0.0),) * nv
    current = solve_optimal(arm.replace(springs=list(springs)), task, **solve_options)
    rounds = [Round(0, springs, current.effort, current.iterations)]
    best_result, stopped = current, f"reached {rounds_cap} rounds"
    tell(f"co-design round 0: no springs, effort {current.effort:.4g}")
    for i in range(1, rounds_cap + 1):
        base = arm.replace(springs=[Spring(0.0, 0.0)] * nv)
        new_springs = design_springs(base, current.motion(), rest_angle_bounds=(-2 * np.pi, 2 * np.pi)).springs
        q = current.x[:-1, :nv]
        k_old, q0_old = current.stiffness, current.rest_angles
        k_new = np.array([s.stiffness for s in new_springs])
        q0_new = np.array([s.rest_angle for s in new_springs])
        # the same motion under the new springs
        warm = current.u - spring_torque(k_new, q0_new, q) + spring_torque(k_old, q0_old, q)
        options = {**solve_options, "initial_torques": warm}
        candidate = solve_optimal(arm.replace(springs=list(new_springs)), task, **options)
        rounds.append(Round(i, tuple(new_springs), candidate.effort, candidate.iterations))
        tell(f"co-design round {i}: effort {candidate.effort:.4g}")
        if candidate.effort < best_result.effort:
            best_result = candidate
        if candidate.effort > current.effort * (1.0 - tolerance):
            stopped = f"round {i} saved less than {tolerance:g} of the effort"
            break
        current = candidate
    best = min(rounds, key=lambda r: r.effort)
    row = played("co-designed", best.springs, arm.replace(springs=list(best.springs)), best_result)
    return CoDesign(tuple(rounds), best, row, stopped)


@dataclass(frozen=True)
class Comparison:
    """One task solved with several spring sets.

    Attributes:
        task: The task.
        rows: One :class:`Row` per spring set, in order.
        co_design: The :class:`CoDesign`, when it was run.
        seconds: Wall time of the whole comparison [s].
    """

    task: Task
    rows: tuple[Row, ...]
    co_design: CoDesign | None
    seconds: float

    def row(self, label: str) -> Row:
        """The row of ``label``."""
        for r in self.rows:
            if r.label == label:
                return r
        raise ParameterError(f"no row {label!r}; rows are {', '.join(r.label for r in self.rows)}", name="label",
                             value=label)

    def saving(self, label: str, reference: str = "none") -> float:
        """``1 - effort(label) / effort(reference)``: the fraction of the effort the springs save."""
        return 1.0 - self.row(label).result.effort / self.row(reference).result.effort

    def table(self) -> str:
        """The comparison as a Markdown table (end errors: the largest joint's, angle [rad] / velocity [rad/s])."""
        lines = ["| springs | k [N m/rad] @ q0 [rad], per joint | effort [N^2 m^2 s] | RMS torque [N m] | "
                 "peak torque [N m] | motor energy (+work) [J] | abs. work [J] | end error [rad / rad/s]: solver | "
                 "open-loop replay | feedback replay | iterations | status | solve time [s] |",
                 "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |"]
        for r in self.rows:
            m = r.result
            springs = "; ".join(f"{s.stiffness:.3g} @ {s.rest_angle:.3g}" for s in r.springs)
            ends = " | ".join(f"{e.angle:.1e} / {e.velocity:.1e}" for e in (m.end_error, r.open_loop, r.closed_loop))
            lines.append(f"| {r.label} | {springs} | {m.effort:.4g} | {m.rms_torque:.4g} | {m.peak_torque:.4g} | "
                         f"{r.positive_work:.4g} | {r.absolute_work:.4g} | {ends} | {m.iterations} | {r.status} | "
                         f"{m.solve_seconds:.3f} |")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """JSON-ready table, co-design rounds and savings."""
        return json_compatible({
            "task": self.task.description, "rows": [r.to_dict() for r in self.rows],
            "co_design": None if self.co_design is None else self.co_design.to_dict(),
            "saving_vs_none": {r.label: self.saving(r.label) for r in self.rows},
            "seconds": self.seconds})


def compare_springs(arm: Arm, task: Task, *, choices: Sequence[str] = SPRING_CHOICES,
                    named: NamedSprings | None = None, codesign: bool = True,
                    torque_limit: ArrayLike | None = None, knots: int | None = None, max_iterations: int = 200,
                    goal_tolerance: ArrayLike | None = None,
                    progress: Callable[[str], None] | None = None,
                    max_knot_iterations: float = MAX_KNOT_ITERATIONS) -> Comparison:
    """Solve ``task`` with each spring set of ``choices`` (and co-design), on ``arm``'s inertia and damping.

    ``choices`` are names of :func:`spring_set`: ``"none"``, ``"designed"``, ``"arm"`` or a
    key of ``named`` (spring sets given by the caller); ``goal_tolerance``: see :func:`solve_optimal`;
    each solve within ``max_knot_iterations`` (checked once before the first).
    """
    check_solve_work(task, knots, max_iterations, max_knot_iterations)  # before the first solve is told
    tell = progress or (lambda message: None)
    start = time.perf_counter()
    options: dict[str, Any] = {"torque_limit": torque_limit, "knots": knots, "max_iterations": max_iterations,
                               "goal_tolerance": goal_tolerance, "max_knot_iterations": max_knot_iterations}
    rows = []
    for choice in choices:
        tell(f"{task.name}: solving with springs '{choice}'")
        rows.append(evaluate(arm, task, choice, spring_set(arm, task, choice, named), **options))
    design = None
    if codesign:
        design = co_design(arm, task, progress=tell, **options)
        rows.append(design.row)
    return Comparison(task, tuple(rows), design, time.perf_counter() - start)


def comparison_figure(comparisons: Sequence[Comparison], path: str) -> str:
    """One figure: the motor torques of every spring set over time, one column per task; returns ``path``."""
    n = len(comparisons)
    nv = comparisons[0].task.nv
    fig = new_figure(figsize=(max(6.0, 5.0 * n), 2.6 * nv))
    axes = fig.subplots(nv, n, squeeze=False, sharex="col")
    for c, comp in enumerate(comparisons):
        for r in comp.rows:
            m = r.result
            for j in range(nv):
                axes[j, c].step(m.t[:-1], m.u[:, j], where="post", label=f"{r.label} ({m.effort:.3g})")
        axes[0, c].set_title(comp.task.description, fontsize=9)
        for j in range(nv):
            axes[j, c].set_ylabel(f"tau{j + 1} [N m]")
            axes[j, c].grid(alpha=0.3)
        axes[-1, c].set_xlabel("t [s]")
        axes[0, c].legend(fontsize=7, title="springs (effort [N^2 m^2 s])", title_fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)  # through a temporary file and a rename
    return path
