r"""Minimum-effort motions of a spring-attached arm, solved by Crocoddyl's FDDP.

The optimal control problem over ``N`` knots of step :math:`h = T / N`:

.. math::

    \min_{u_0 \ldots u_{N-1}} \; \sum_{k=0}^{N-1} \tfrac12 w_u\,u_k^T u_k\,h
        + \tfrac12 w_T\,\lVert x_N - x_{goal} \rVert^2
    \quad \text{s.t.} \quad x_{k+1} = \Phi_h(x_k, u_k), \quad |u_k| \le \tau^{max}

with :math:`\Phi_h` one classical RK4 step of the arm's dynamics, springs and dampers
included (:class:`~.model.SpringArmActionModel` in Crocoddyl's
``IntegratedActionModelRK`` of order four), the torque held constant over each step
(zero-order hold).  FDDP solves it; BoxFDDP when there is a torque limit.  The goal is a
stiff terminal penalty (``w_T``), so the result reports how far the end is from it.

The effort reported is :math:`\int_0^T \lVert\tau\rVert^2 dt = h \sum_k \lVert u_k\rVert^2`
[N^2 m^2 s]; the motor energy (positive and absolute work [J]) comes from the replay by
:func:`twolink_pin.simulate` (:func:`replay`).

The solution carries the solver's Riccati gains ``K_k`` (``solver.K``): :func:`replay`
plays ``u = u_k - K_k (x - x_k)`` at each knot, held over the step.  ``status`` is
``"solved"`` when FDDP converged *and* the end is within :data:`GOAL_TOLERANCE`, else
``"missed the goal"`` or ``"not converged"`` with the reason (docs/control.md).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..._signals import held_signals
from ...analysis.motions import Motion
from ...analysis.torques import positive_part_integral
from ...checks import FloatArray, finite_array, integer, json_compatible, positive
from ...errors import StateError
from ...model.arm import Arm
from ...model.energy import Energy
from ...simulation.motion import simulate
from ...simulation.trajectory import Trajectory
from ...work import check_work
from ..gains import check_holdable, torque_limits
from .tasks import Task

#: Defaults: knots per second, terminal weight, FDDP iterations.
KNOTS_PER_SECOND = 50
TERMINAL_WEIGHT = 1e6
MAX_ITERATIONS = 200
#: The most knots one problem may have (each holds Crocoddyl's data of a node: ~1 KB for two joints).
MAX_KNOTS = 100_000
#: The work bound of one solve and its replay, in knot-iterations: ``knots x (max_iterations +
#: REPLAY_ITERATIONS)`` at most this (``max_knot_iterations=``, ``--max-knot-iterations`` raise it):
#: 869 knots at 200 iterations; 10 000 knots at one iteration (refused) took 58 s and 1.9 GB.
MAX_KNOT_ITERATIONS = 200_000
#: The replay (open loop, DOP853 at 1e-10, a torque step at every knot) costs about this many
#: FDDP iterations per knot (measured: 0.1 s a knot against 3 ms a knot-iteration).
REPLAY_ITERATIONS = 30
#: [bytes] a knot holds through a solve and its replay (measured: 1.9 GB at 10 000 knots).
KNOT_BYTES = 200_000
#: Default goal tolerance (angles [rad], velocities [rad/s]): the largest joint error a
#: result may end with and be "solved".
GOAL_TOLERANCE = (2e-3, 1e-2)
#: The shortest knot step [s] a problem may have: a move in less needs torques beyond
#: ~|dq| / h^2 = 1e24 N m, and RK4 steps that move the angles by less than their rounding.
MIN_STEP = 1e-12
STATUSES = ("solved", "missed the goal", "not converged")


def goal_tolerance_of(tolerance: ArrayLike | None) -> tuple[float, float]:
    """``(angles [rad], velocities [rad/s])`` from one number (both), a pair, or ``None`` (the default)."""
    if tolerance is None:
        return GOAL_TOLERANCE
    values = np.atleast_1d(np.asarray(tolerance, dtype=float))
    if values.size == 1:
        values = np.repeat(values, 2)
    if values.shape != (2,) or not np.all(np.isfinite(values)) or np.any(values <= 0):
        raise StateError(f"goal tolerance must be one or two numbers > 0 (rad, rad/s), got {np.ravel(tolerance)}",
                         name="goal_tolerance", value=np.ravel(tolerance).tolist())
    return float(values[0]), float(values[1])


@dataclass(frozen=True)
class GoalError:
    """How far a final state ``(q, v)`` is from the task's goal: the largest joint errors.

    Attributes:
        angle: ``max_i |q_i - q_goal_i|`` [rad].
        velocity: ``max_i |v_i - v_goal_i|`` [rad/s].
    """

    angle: float
    velocity: float

    @classmethod
    def of(cls, x: FloatArray, x_goal: FloatArray) -> GoalError:
        """The errors of the final state ``x`` ``(2 nv,)``."""
        nv = x_goal.shape[0] // 2
        dx = np.abs(np.asarray(x, dtype=float) - x_goal)
        return cls(float(np.max(dx[:nv])), float(np.max(dx[nv:])))

    def within(self, tolerance: tuple[float, float]) -> bool:
        """Both errors within ``(rad, rad/s)`` (False for NaN)."""
        return bool(self.angle <= tolerance[0] and self.velocity <= tolerance[1])

    def __str__(self) -> str:
        return f"{self.angle:.2g} rad, {self.velocity:.2g} rad/s"


@dataclass(frozen=True)
class OptimalMotion:
    """A solved motion: ``N + 1`` knots of state, ``N`` torques held over each step.

    Attributes:
        task: The :class:`Task`.
        t: Knot times [s], ``(N + 1,)``.
        x: States ``(q, v)`` at the knots [rad, rad/s], ``(N + 1, 2 nv)``.
        u: Motor torque [N m] over each step, ``(N, nv)``.
        stiffness: The arm's spring stiffness [N m/rad] in the model, ``(nv,)``.
        rest_angles: Its spring rest angles [rad], ``(nv,)``.
        iterations: FDDP iterations.
        converged: Whether the solver met its stopping criterion.
        solve_seconds: Wall time of the solve [s].
        cost: The solver's final cost.
        torque_limit: Limits [N m] or ``None``.
        gains: The solver's feedback gains ``K_k`` ``(N, nv, 2 nv)`` [N m/rad, N m s/rad]:
            ``u = u_k - K_k (x - x_k)``.
        tolerance: The goal tolerance ``(rad, rad/s)`` the status is judged by.
        rollout_end: The final state of the solver's RK4 rolled out from the start under
            ``u`` ``(2 nv,)``: what the torques do in the solver's model (an unconverged
            FDDP's knots may have gaps, and their last state say nothing of the torques).
    """

    task: Task
    t: FloatArray
    x: FloatArray
    u: FloatArray
    stiffness: FloatArray
    rest_angles: FloatArray
    iterations: int
    converged: bool
    solve_seconds: float
    cost: float
    torque_limit: FloatArray | None = None
    gains: FloatArray | None = None
    tolerance: tuple[float, float] = GOAL_TOLERANCE
    rollout_end: FloatArray | None = None
    extra: dict = field(default_factory=dict)

    @property
    def dt(self) -> float:
        """The step [s]."""
        return float(self.t[1] - self.t[0])

    @property
    def effort(self) -> float:
        """``int |tau|^2 dt`` [N^2 m^2 s]."""
        return float(self.dt * np.sum(self.u**2))

    @property
    def rms_torque(self) -> float:
        """``sqrt(effort / T)`` [N m]: the RMS of the torque vector's norm."""
        return float(np.sqrt(self.effort / self.task.duration))

    @property
    def peak_torque(self) -> float:
        """``max |tau_i|`` over joints and steps [N m]."""
        return float(np.max(np.abs(self.u)))

    @property
    def goal_error(self) -> float:
        """``|x_N - x_goal|`` [rad, rad/s alike]."""
        return float(np.linalg.norm(self.x[-1] - self.task.x_goal))

    @property
    def end_error(self) -> GoalError:
        """The end of the solution's torques rolled out by the solver's RK4 (:attr:`rollout_end`,
        else the final knot) against the goal, per kind (rad, rad/s)."""
        return GoalError.of(self.x[-1] if self.rollout_end is None else self.rollout_end, self.task.x_goal)

    @property
    def status(self) -> str:
        """One of :data:`STATUSES`: ``"solved"`` only when converged with the end within :attr:`tolerance`."""
        if not self.end_error.within(self.tolerance):
            return "missed the goal"
        return "solved" if self.converged else "not converged"

    @property
    def reason(self) -> str:
        """Why the status is what it is, in words."""
        tol = f"tolerance {self.tolerance[0]:g} rad, {self.tolerance[1]:g} rad/s"
        end = f"its torques end {self.end_error} from the goal in the solver's model ({tol})"
        if self.converged:
            return f"converged in {self.iterations} iterations; {end}"
        return f"FDDP did not meet its stopping criterion in {self.iterations} iterations; {end}"

    def feedback(self, k: int, x: FloatArray) -> FloatArray:
        """The torque [N m] of knot ``k`` at the measured state ``x``: ``u_k - K_k (x - x_k)``,
        clipped to the torque limit (``u_k`` alone when the result has no gains)."""
        u = self.u[k]
        if self.gains is not None:
            u = u - self.gains[k] @ (np.asarray(x, dtype=float) - self.x[k])
        return u if self.torque_limit is None else np.clip(u, -self.torque_limit, self.torque_limit)

    def torque(self, t: float, q: FloatArray | None = None, v: FloatArray | None = None) -> FloatArray:
        """The zero-order-hold torque [N m] at time ``t`` [s]: ``u_k`` on ``[t_k, t_k+1)`` (a ``simulate`` torque)."""
        k = int(np.searchsorted(self.t, t, side="right")) - 1
        return self.u[min(max(k, 0), self.u.shape[0] - 1)].copy()

    def motion(self) -> Motion:
        """The knots ``0 .. N-1`` as a :class:`Motion` (accelerations from the dynamics at ``u_k``),
        weighted equally: its mean square torque is exactly ``effort / T`` (what spring design minimises)."""
        extra = self.extra.get("accelerations")
        if extra is None:
            raise StateError("this motion carries no knot accelerations", name="motion")
        nv = self.task.nv
        n = self.u.shape[0]
        return Motion(t=self.t[:-1], q=self.x[:-1, :nv], v=self.x[:-1, nv:], a=np.asarray(extra),
                      weights=np.full(n, 1.0 / n), kind="trajectory",
                      description=f"optimal {self.task.description}, {n} knots")

    def summary(self) -> dict:
        """The numbers of the comparison table, JSON-ready."""
        return json_compatible({
            "task": self.task.description, "knots": self.u.shape[0], "dt": self.dt, "effort": self.effort,
            "rms_torque": self.rms_torque, "peak_torque": self.peak_torque, "goal_error": self.goal_error,
            "iterations": self.iterations, "converged": self.converged, "status": self.status,
            "reason": self.reason, "goal_tolerance": self.tolerance, "solve_seconds": self.solve_seconds,
            "end_angle_error": self.end_error.angle, "end_velocity_error": self.end_error.velocity,
            "stiffness": self.stiffness, "rest_angles": self.rest_angles, "cost": self.cost,
            "torque_limit": self.torque_limit,
        })


def _problem(arm: Arm, task: Task, knots: int, control_weight: float, terminal_weight: float,
             limit: FloatArray | None) -> Any:
    from .model import SpringArmActionModel, crocoddyl

    h = task.duration / knots
    nx = 2 * arm.nv
    running = SpringArmActionModel(arm, task.x_goal, control_weight, np.zeros(nx), limit)
    terminal = SpringArmActionModel(arm, task.x_goal, 0.0, np.full(nx, terminal_weight), None)
    step = crocoddyl.IntegratedActionModelRK(running, crocoddyl.RKType.four, h)
    end = crocoddyl.IntegratedActionModelRK(terminal, crocoddyl.RKType.four, 0.0)
    return crocoddyl.ShootingProblem(task.x_start.copy(), [step] * knots, end)


def check_solve_work(task: Task, knots: int | None, max_iterations: int,
                     max_knot_iterations: float = MAX_KNOT_ITERATIONS) -> tuple[int, int]:
    """``(knots, max_iterations)`` of a solve of ``task``, once its work bound holds:
    ``knots x (max_iterations + REPLAY_ITERATIONS)`` within ``max_knot_iterations`` and
    ``knots x KNOT_BYTES`` within the memory available (checked before any problem is built).

    Raises:
        StateError: bad knots or iterations, or work over the bound (naming the option that raises it).
    """
    n = integer(knots if knots is not None else max(2, round(KNOTS_PER_SECOND * task.duration)), "knots", minimum=2)
    if n > MAX_KNOTS:
        raise StateError(f"knots = {n} is more than the {MAX_KNOTS} one problem may have (a {task.duration:g} s task "
                         f"at {KNOTS_PER_SECOND} knots/s by default: pass knots=)", name="knots", value=n)
    iterations = integer(max_iterations, "max_iterations", minimum=1)
    check_work(f"optimal {task.description}, {n} knots x ({iterations} iterations + {REPLAY_ITERATIONS} for the "
               "replay)", name="knots", value=n, estimate=n * (iterations + REPLAY_ITERATIONS),
               unit="knot-iterations", limit=max_knot_iterations, option="max_knot_iterations "
               "(--max-knot-iterations)", nbytes=n * KNOT_BYTES)
    return n, iterations


def solve_optimal(arm: Arm, task: Task, *, knots: int | None = None, torque_limit: ArrayLike | None = None,
                  max_iterations: int = MAX_ITERATIONS, terminal_weight: float = TERMINAL_WEIGHT,
                  initial_torques: ArrayLike | None = None,
                  goal_tolerance: ArrayLike | None = None,
                  max_knot_iterations: float = MAX_KNOT_ITERATIONS) -> OptimalMotion:
    """The minimum-effort motion of ``arm`` (its springs and damping in the model) for ``task``.

    Args:
        arm: The arm.
        task: A :class:`Task` with ``nv`` angles.
        knots: Number of RK4 steps ``N`` (default 50 per second of the task), at most :data:`MAX_KNOTS`.
        torque_limit: Per-joint limit [N m] (BoxFDDP), or ``None`` (FDDP).
        max_iterations: FDDP's iteration cap.
        terminal_weight: ``w_T`` of the goal penalty.
        initial_torques: Warm start ``(N, nv)`` [N m] (default: zero torque).
        goal_tolerance: ``(rad, rad/s)`` or one number for both (default :data:`GOAL_TOLERANCE`):
            how near the goal the end must be for the status ``"solved"``.
        max_knot_iterations: The work bound ``N x (max_iterations + REPLAY_ITERATIONS)``,
            checked with the memory of ``N`` knots before the problem is built.

    Raises:
        DependencyError: Crocoddyl is not installed.
        StateError: the task's joints are not the arm's; bad knots, warm start or
            tolerance; a knot step below :data:`MIN_STEP`.
        ParameterError: a torque limit that cannot hold the goal pose.
    """
    from .model import crocoddyl

    if task.nv != arm.nv:
        raise StateError(f"the task has {task.nv} joint(s), the arm {arm.source} {arm.nv}", name="task",
                         value=task.description)
    n, iterations = check_solve_work(task, knots, max_iterations, max_knot_iterations)
    if task.duration / n < MIN_STEP:
        raise StateError(f"a {task.duration:g} s task over {n} knots has steps of {task.duration / n:.3g} s, shorter "
                         f"than the {MIN_STEP:g} s a problem may have (no motor moves an arm that fast)",
                         name="duration", value=task.duration)
    tolerance = goal_tolerance_of(goal_tolerance)
    limit = torque_limits(torque_limit, arm.joint_names)
    q_goal = task.x_goal[: arm.nv]
    check_holdable(limit, arm.gravity_torque(q_goal) - arm.spring_torque(q_goal), arm.joint_names,
                   f"the goal pose {np.round(q_goal, 4).tolist()} rad")
    terminal_weight = positive(terminal_weight, "terminal_weight")
    problem = _problem(arm, task, n, 1.0, terminal_weight, limit)
    solver = crocoddyl.SolverFDDP(problem) if limit is None else crocoddyl.SolverBoxFDDP(problem)
    if initial_torques is None:
        us0 = [np.zeros(arm.nv) for _ in range(n)]
    else:
        us0 = list(finite_array(initial_torques, "initial_torques", (n, arm.nv)))
    with held_signals():  # Ctrl-C or SIGTERM raised in Crocoddyl's calls of the Python model would abort
        xs0 = list(problem.rollout(us0))
        start = time.perf_counter()
        converged = bool(solver.solve(xs0, us0, iterations, True))
        seconds = time.perf_counter() - start
    x, u = np.array(solver.xs), np.array(solver.us)
    gains = np.array(solver.K).reshape(n, arm.nv, 2 * arm.nv)  # Crocoddyl: u = u_k - K_k diff(x_k, x)
    accelerations = np.array([arm.forward_dynamics(x[k, : arm.nv], x[k, arm.nv :], u[k]) for k in range(n)])
    return OptimalMotion(task=task, t=np.linspace(0.0, task.duration, n + 1), x=x, u=u,
                         stiffness=arm.stiffness.copy(), rest_angles=arm.rest_angles.copy(),
                         iterations=int(solver.iter), converged=converged, solve_seconds=seconds,
                         cost=float(solver.cost), torque_limit=limit, gains=gains, tolerance=tolerance,
                         rollout_end=np.array(problem.rollout(list(u)))[-1],  # copied whole: its items are views
                         extra={"accelerations": accelerations})


def rollout(arm: Arm, result: OptimalMotion, substeps: int = 1) -> FloatArray:
    """The knots' states ``(N + 1, 2 nv)`` re-integrated by Crocoddyl's RK4 under the same
    torques, each step split into ``substeps`` (``substeps=2`` halves the step: the
    difference from the solution estimates the RK4 error, Richardson's way)."""
    n = result.u.shape[0] * integer(substeps, "substeps", minimum=1)
    task = Task(result.task.name, result.task.x_start, result.task.x_goal, result.task.duration,
                result.task.description)
    problem = _problem(arm, task, n, 1.0, 1.0, None)
    xs = np.array(problem.rollout(list(np.repeat(result.u, substeps, axis=0))))
    return xs[::substeps]


def replay(arm: Arm, result: OptimalMotion, *, feedback: bool = True, samples_per_step: int = 4,
           rtol: float = 1e-10, atol: float = 1e-12) -> Trajectory:
    """The solved motion played on ``arm`` by :func:`twolink_pin.simulate` from the task's start.

    Each step ``[t_k, t_k+1]`` is integrated on its own (the integrator restarted at every
    knot, where the held torque jumps) under the torque fixed at the knot: with ``feedback``
    (default) :meth:`OptimalMotion.feedback` of the state reached there, the solver's
    Riccati gains closing the loop; without, ``u_k`` open loop.  Open loop, the final state
    agrees with the solution's to the RK4 error of the solver's step (the adaptive
    integrator is far more accurate).  Its ``tau``, ``input_work`` and energies make the run
    a normal trajectory (``twolink view`` replays it).
    """
    nv = arm.nv
    n = result.u.shape[0]
    k = integer(samples_per_step, "samples_per_step", minimum=1)
    h = result.dt
    local = np.linspace(0.0, h, k + 1)
    q, v = result.task.x_start[:nv].copy(), result.task.x_start[nv:].copy()
    pieces: list[Trajectory] = []
    for i in range(n):
        tau = result.feedback(i, np.concatenate([q, v])) if feedback else result.u[i].copy()
        piece = simulate(arm, q, v, h, t_eval=local, torque=_held(tau), rtol=rtol, atol=atol)
        pieces.append(piece)
        if not piece.success:
            break
        q, v = piece.q[-1].copy(), piece.v[-1].copy()
    return _stitched(pieces, result.t[: len(pieces)], feedback)


def _held(tau: FloatArray) -> Callable[[float, FloatArray, FloatArray], FloatArray]:
    """The constant torque ``tau`` [N m] as a ``simulate`` torque."""
    return lambda t, q, v: tau


def _stitched(pieces: Sequence[Trajectory], starts: FloatArray, feedback: bool) -> Trajectory:
    """One trajectory from runs of one step each, started at ``starts`` [s]: each piece's
    samples but its last (the next piece's first, under the next torque), the ledger summed."""
    last = len(pieces) - 1
    keep = [p.t.size - (0 if i == last else 1) for i, p in enumerate(pieces)]
    offsets = np.cumsum([0.0] + [p.dissipated[-1] for p in pieces[:-1]]), \
        np.cumsum([0.0] + [p.input_work[-1] for p in pieces[:-1]])

    def join(name: str) -> FloatArray:
        return np.concatenate([getattr(p, name)[:m] for p, m in zip(pieces, keep)])

    energy = Energy(*(np.concatenate([e[:m] for e, m in zip(parts, keep)])
                      for parts in zip(*(p.energy for p in pieces))))
    end = pieces[-1]
    how = "closed loop (the solver's feedback gains at each knot)" if feedback else "open loop"
    message = (f"{len(pieces)} steps played {how}, each integrated on its own" if end.success else
               f"step {last} (t = {starts[-1]:.6g} s): {end.message}")
    return Trajectory(
        t=np.concatenate([s + p.t[:m] for s, p, m in zip(starts, pieces, keep)]), q=join("q"), v=join("v"),
        a=join("a"), tau=join("tau"), energy=energy,
        dissipated=np.concatenate([o + p.dissipated[:m] for o, p, m in zip(offsets[0], pieces, keep)]),
        input_work=np.concatenate([o + p.input_work[:m] for o, p, m in zip(offsets[1], pieces, keep)]),
        success=end.success, message=message, nfev=sum(p.nfev for p in pieces), metadata=end.metadata)


def motor_energy(trajectory: Trajectory) -> tuple[float, float]:
    """``(positive work, absolute work)`` [J] summed over joints, from the run's sampled power ``tau v``."""
    power = trajectory.tau * trajectory.v
    pos = positive_part_integral(power, trajectory.t)
    return float(np.sum(pos)), float(np.sum(pos + positive_part_integral(-power, trajectory.t)))
