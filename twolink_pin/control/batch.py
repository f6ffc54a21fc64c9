r"""Many closed-loop motions at once, and the region of attraction of a controller.

:func:`simulate_closed_loop_batch` integrates ``B`` motions under a controller's
batched law with the classical fixed-step RK4 (the controller is evaluated at each
stage's time and state; :func:`twolink_pin.simulate_batch` takes constant torques only),
on the batch backends' accelerations: the compiled closed form for the planar two-link
arm, Pinocchio's ``abaInParallel`` for any other.

:func:`region_of_attraction` starts a batch from states :math:`\bar x + r\,d` on
spheres of growing radius ``r`` (directions ``d`` uniform on the unit sphere of the
state space, angles [rad] and velocities [rad/s] taken alike), runs the closed loop, and
calls a start *caught* when it ends within ``tolerance`` times its starting distance
``r`` of :math:`\bar x` (give ``t_final`` several of the closed loop's time constants).  The
estimate is the largest radius up to which every start was caught: a sampled inner
estimate, not a proof.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..checks import FloatArray, finite_array, initial_states, integer, positive
from ..errors import StateError
from ..model.arm import Arm
from ..simulation.batch.backends import ClosedFormBackend, PinocchioBackend
from ..simulation.batch.integrators import nystrom_step
from ..simulation.tableaus import FIXED_STEP
from .base import Controller

#: The most motion-steps (motions x RK4 steps) one closed-loop batch may take: about a
#: minute of the NumPy closed form.
MAX_WORK = 200_000_000
RK4 = FIXED_STEP["rk4"]


@dataclass(frozen=True)
class ClosedLoopBatch:
    """``B`` closed-loop motions sampled at ``S`` times.

    Attributes:
        t: Sample times [s], ``(S,)``.
        q: Angles [rad], ``(S, B, nv)``.
        v: Velocities [rad/s], ``(S, B, nv)``.
        tau: Torque applied at the samples [N m], ``(S, B, nv)``.
        finite: Whether each motion stayed finite, ``(B,)``.
        dt: The RK4 step [s].
    """

    t: FloatArray
    q: FloatArray
    v: FloatArray
    tau: FloatArray
    finite: np.ndarray
    dt: float


def _accelerations(arm: Arm) -> ClosedFormBackend | PinocchioBackend:
    return ClosedFormBackend(arm) if arm.is_planar_two_link else PinocchioBackend(arm, threads=1)


def simulate_closed_loop_batch(arm: Arm, controller: Controller, q0: ArrayLike, v0: ArrayLike, t_final: float, *,
                               dt: float, samples: int = 2) -> ClosedLoopBatch:
    """Integrate ``B`` motions from ``(q0, v0)`` (each ``(B, nv)``) under ``controller`` with RK4 of step ``dt``.

    ``t_final`` [s] is rounded to a whole number of steps; ``samples`` (>= 2) are spread
    evenly from 0 to the end, each on a step.  A motion that becomes non-finite is frozen
    and marked in ``finite``; the others go on.

    Raises:
        StateError: bad shapes, times or sample count.
    """
    q, v = initial_states(q0, v0, arm.joint_names)
    t_final = positive(t_final, "t_final", "s")
    dt = positive(dt, "dt", "s")
    samples = integer(samples, "samples", minimum=2)
    steps = max(samples - 1, int(np.ceil(t_final / dt / (samples - 1))) * (samples - 1))
    if steps * q.shape[0] > MAX_WORK:
        raise StateError(f"{q.shape[0]} motions x {steps} RK4 steps of {dt:g} s over {t_final:g} s is more than the "
                         f"{MAX_WORK:.3g} motion-steps one batch may take", name="t_final", value=t_final)
    h = t_final / steps
    every = steps // (samples - 1)
    backend = _accelerations(arm)
    finite = np.ones(q.shape[0], dtype=bool)

    def rates(q: FloatArray, v: FloatArray, t: float) -> tuple[FloatArray, None]:
        return backend.acceleration(q, v, controller.batch(t, q, v)), None

    out_q, out_v, out_tau = [q.copy()], [v.copy()], [controller.batch(0.0, q, v)]
    with np.errstate(all="ignore"):
        for k in range(steps):
            q_new, v_new, _ = nystrom_step(RK4, rates, q, v, None, h, t=k * h)
            ok = np.all(np.isfinite(q_new), axis=1) & np.all(np.isfinite(v_new), axis=1) & finite
            finite &= ok
            q = np.where(ok[:, None], q_new, q)
            v = np.where(ok[:, None], v_new, v)
            if (k + 1) % every == 0:
                out_q.append(q.copy())
                out_v.append(v.copy())
                out_tau.append(controller.batch((k + 1) * h, q, v))
    return ClosedLoopBatch(t=np.linspace(0.0, t_final, samples), q=np.array(out_q), v=np.array(out_v),
                           tau=np.array(out_tau), finite=finite, dt=h)


@dataclass(frozen=True)
class RegionOfAttraction:
    """Sampled region of attraction of a controller about ``x_ref``.

    Attributes:
        radii: Radii tried [state units: rad and rad/s alike], ``(R,)``, increasing.
        caught: Fraction of the starts at each radius that ended within tolerance, ``(R,)``.
        radius: Largest radius up to which every start was caught (0 when none was).
        starts: Starts per radius.
        t_final: Time each start was given [s].
        tolerance: Final distance from ``x_ref``, as a fraction of the start's, that counts as caught.
    """

    radii: FloatArray
    caught: FloatArray
    radius: float
    starts: int
    t_final: float
    tolerance: float

    def table(self) -> str:
        """The radii and caught fractions as a small Markdown table."""
        rows = "\n".join(f"| {r:.4g} | {c:.0%} |" for r, c in zip(self.radii, self.caught))
        return f"| radius | caught |\n| ---: | ---: |\n{rows}"


def region_of_attraction(arm: Arm, controller: Controller, x_ref: ArrayLike, *, radii: ArrayLike,
                         starts: int = 64, t_final: float = 5.0, dt: float = 0.005, tolerance: float = 0.01,
                         seed: int = 0) -> RegionOfAttraction:
    """Estimate the region of attraction of ``controller`` about the state ``x_ref`` ``(2 nv,)``.

    Args:
        arm: The arm.
        controller: Any :class:`Controller` (its saturation included).
        x_ref: The state [rad, rad/s] it should bring the arm to, ``(2 nv,)``.
        radii: Radii of the spheres of starts, increasing, > 0.
        starts: Starts per radius (seeded, uniform on the sphere).
        t_final: Time given to each start [s].
        dt: RK4 step [s].
        tolerance: A start at distance ``r`` is caught when it ends within ``tolerance * r``.
        seed: Seed of the directions.

    Raises:
        StateError: bad ``x_ref``, radii, counts or times.
    """
    nv = arm.nv
    x_bar = finite_array(x_ref, "x_ref", (2 * nv,))
    r = np.atleast_1d(np.asarray(radii, dtype=float))
    if r.ndim != 1 or r.size == 0 or not np.all(np.isfinite(r)) or np.any(r <= 0) or np.any(np.diff(r) <= 0):
        raise StateError(f"radii must be positive and increasing, got {r.tolist()}", name="radii", value=r.tolist())
    n = integer(starts, "starts", minimum=1)
    tolerance = positive(tolerance, "tolerance")
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 2 * nv))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    x0 = (x_bar + r[:, None, None] * d[None, :, :]).reshape(-1, 2 * nv)
    run = simulate_closed_loop_batch(arm, controller, x0[:, :nv], x0[:, nv:], t_final, dt=dt)
    end = np.concatenate([run.q[-1], run.v[-1]], axis=1)
    start_distance = np.repeat(r, n)
    ok = run.finite & (np.linalg.norm(end - x_bar, axis=1) <= tolerance * start_distance)
    caught = ok.reshape(r.size, n).mean(axis=1)
    full = np.flatnonzero(caught < 1.0)
    radius = float(r[-1]) if full.size == 0 else (float(r[full[0] - 1]) if full[0] > 0 else 0.0)
    return RegionOfAttraction(radii=r, caught=caught, radius=radius, starts=n, t_final=float(t_final),
                              tolerance=tolerance)
