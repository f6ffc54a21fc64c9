"""The front end of the batch integrator: :func:`simulate_batch`."""

from __future__ import annotations

import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ...checks import initial_states, integer, positive
from ...errors import StateError
from ...model.arm import Arm
from ...model.energy import Energy
from ...work import check_work
from ..time_step import check_time_step
from .adaptive import ADAPTIVE_METHODS, AdaptiveSettings, simulate_adaptive
from .backends import (
    CLOSED_FORM_MIN_ROWS_PER_THREAD,
    ClosedFormBackend,
    CompiledBackend,
    PinocchioBackend,
    make_backend,
)
from .chunking import chunk_rows, chunks
from .integrators import INTEGRATORS, Integrator, Rates
from .limits import check_output_memory, check_threads
from .observers import StepObserver
from .result import BatchTrajectory

#: ``observe(t, q, v, batch_slice)``: see :func:`simulate_batch`.
Observer = Callable[[float, np.ndarray, np.ndarray, slice], object]

#: Relative mismatch allowed between ``t_final`` and a whole number of steps ``dt``.
STEP_ROUNDING = 1e-9
#: Default most motion-steps (one step of one motion, B x t_final / dt) a fixed-step batch
#: may ask for: about a minute on the compiled kernels of two cores (``max_steps=`` raises it).
MAX_MOTION_STEPS = 1e10

#: The backends that integrate chunk by chunk in Python (the compiled one runs whole motions).
_Backend = ClosedFormBackend | PinocchioBackend

#: Motions per compiled kernel call by default: the progress bar moves once per call.
COMPILED_ROWS = 65536


class _TimeGrid(NamedTuple):
    """The fixed steps of a batch and the steps it samples."""

    steps: int  #: N steps from 0 to t_final
    stride: int  #: steps between samples
    t_final: float  #: end time [s]
    h: float  #: step actually taken, t_final / N [s]
    samples: int  #: S sample times from 0 to t_final inclusive


def _torques(arm: Arm, tau: ArrayLike | None, b_total: int) -> np.ndarray | None:
    """Check the input torque ``tau`` [N m]: ``None``, or finite values broadcasting to ``(B, nv)``."""
    if tau is None:
        return None
    try:
        arr = np.asarray(tau, dtype=float)
        arr = np.ascontiguousarray(np.broadcast_to(arr, (b_total, arm.nv)))
    except (TypeError, ValueError) as err:
        raise StateError(f"tau must be None or torques [N m] of shape (nv,) or (B, nv) = ({b_total}, {arm.nv}) "
                         f"(joints {', '.join(arm.joint_names)}), got {np.shape(tau) if np.ndim(tau) else tau!r}",
                         name="tau", expected=f"shape ({b_total}, {arm.nv})", value=np.shape(tau)) from err
    bad = ~np.all(np.isfinite(arr), axis=1)
    if np.any(bad):
        row = int(np.flatnonzero(bad)[0])
        raise StateError(f"tau has non-finite entries in {int(bad.sum())} row(s), first row {row}: "
                         f"{arr[row].tolist()}", name="tau", expected="finite values", value=row)
    return arr


def _time_grid(t_final: float, dt: float, samples: int, motions: int = 1,
               max_steps: float = MAX_MOTION_STEPS) -> _TimeGrid:
    """Check ``t_final`` [s], ``dt`` [s] and ``samples``: N = t_final / dt whole steps, S - 1
    dividing N, and ``motions x N`` motion-steps within ``max_steps`` (checked before N is rounded)."""
    t_final, dt = positive(t_final, "t_final", "s"), positive(dt, "dt", "s")
    integer(samples, "samples", minimum=2)
    with np.errstate(over="ignore"):
        exact = t_final / dt
    check_work(f"a fixed-step batch of {motions} motion(s) over {t_final:g} s", name="dt", value=dt,
               estimate=motions * exact, unit="motion-steps", limit=max_steps, option="max_steps")
    steps = round(exact)
    if steps < 1 or abs(steps * dt - t_final) > STEP_ROUNDING * t_final:
        near = max(1, steps)
        raise StateError(
            f"t_final = {t_final!r} s is not a whole number of steps dt = {dt!r} s ({t_final / dt:.9g} steps); "
            f"choose dt = t_final / N, e.g. {t_final / near!r} s", name="dt", value=dt,
        )
    if steps % (samples - 1):
        raise StateError(
            f"samples = {samples} needs the {steps} steps to split into {samples - 1} equal intervals; "
            f"choose samples - 1 dividing {steps} (e.g. {_nearest_divisor(steps, samples - 1) + 1}) or another dt",
            name="samples", value=samples,
        )
    return _TimeGrid(int(steps), int(steps // (samples - 1)), t_final, t_final / steps, int(samples))


def _nearest_divisor(n: int, target: int) -> int:
    divisors = [d for d in range(1, min(n, 4 * target + 4) + 1) if n % d == 0]
    return min(divisors, key=lambda d: (abs(d - target), d))


def _progress(enabled: bool | None, total: int, label: str):  # noqa: ANN202 - a tqdm bar or None
    delay = 0.0
    if enabled is None:  # automatic: a terminal only, and only for runs longer than half a second
        enabled = bool(getattr(sys.stderr, "isatty", lambda: False)())
        delay = 0.5
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="motion-step", unit_scale=True, desc=label, file=sys.stderr, delay=delay,
                leave=False)


#: Error per period of the fastest linearised mode above which ``simulate_batch``
#: warns that its RK4 step is too coarse (1 %: about ten steps per period).
TIME_STEP_ACCURACY = 1e-2


def simulate_batch(
    arm: Arm,
    q0: ArrayLike,
    v0: ArrayLike,
    t_final: float,
    *,
    dt: float | None = None,
    method: str = "rk4",
    samples: int = 2,
    threads: int | None = None,
    backend: str = "auto",
    observe: Observer | None = None,
    chunk_size: int | None = None,
    progress: bool | None = None,
    tau: ArrayLike | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    max_nfev: int = 10_000_000,
    max_steps: float = MAX_MOTION_STEPS,
) -> BatchTrajectory:
    r"""Integrate ``B`` motions of the arm (springs, damping and an input torque included) with a fixed step.

    .. math::

        \dot q = v, \quad \dot v = M(q)^{-1} \bigl(\tau - C(q, v) v - G(q) - K (q - q_0) - D v\bigr),
        \quad \dot W_d = v^T D v, \quad \dot W_\tau = \tau^T v

    Args:
        arm: The arm.
        q0: Initial angles [rad], shape ``(B, nv)`` (a ``(nv,)`` row is one motion; a
            single row broadcasts against the other argument's B).
        v0: Initial velocities [rad/s], shape ``(B, nv)``.
        t_final: End time [s], > 0; a whole number ``N`` of steps ``dt`` within a
            relative 1e-9 (otherwise :class:`StateError`).  The step actually taken is
            ``t_final / N``.
        dt: Step [s] of a fixed-step method (required for them; not given for ``"dop853"``).
        method: A fixed-step method of :data:`~twolink_pin.simulation.batch.INTEGRATORS`:
            ``"rk4"`` (order 4, default), ``"midpoint"`` (order 2), ``"euler"``
            (order 1), ``"semi-implicit-euler"`` (symplectic, order 1); or ``"dop853"``:
            SciPy's DOP853 for every motion with its own steps (the steps
            :func:`~twolink_pin.simulation.motion.simulate` takes, :mod:`~twolink_pin.simulation.batch.adaptive`),
            each stage one batched evaluation; ``rtol``/``atol`` set its accuracy, the
            samples come from its dense output, ``observe`` is not supported; backends:
            compiled (two-link arm without ``tau``: each motion whole in a parallel kernel),
            closed form, or Pinocchio (any arm).
        samples: Number S >= 2 of evenly spaced sample times from 0 to t_final
            inclusive; ``S - 1`` must divide ``N`` so each sample falls on a step.
        threads: Compiled: the threads of the kernel, parallel over motions (default:
            the cores this process may use; 1 runs it on the calling thread).
            Pinocchio: the OpenMP threads of ``abaInParallel`` in every
            evaluation (default: the cores this process may use).  Closed form (default
            1): without an observer, the batch is split into at least ``threads`` chunks
            integrated on as many Python threads (NumPy releases the GIL inside its
            loops, not between them); with an observer, or below
            :data:`~twolink_pin.simulation.batch.backends.CLOSED_FORM_MIN_ROWS_PER_THREAD` (8192)
            motions a thread, one thread.
        backend: ``"compiled"`` (the planar two-link chain only: numba kernels that
            integrate each motion whole, no Python per step; ``observe`` must be
            ``None`` or a :class:`~twolink_pin.simulation.batch.observers.StepObserver` of the whole
            batch, which the kernel runs in its loop), ``"closed-form"`` (the planar
            two-link chain only: its compiled derivative called per stage, for any
            observer), ``"pinocchio"`` (any arm,
            ``pin.abaInParallel``) or ``"auto"``: compiled when ``arm.is_planar_two_link``
            and the observer allows it, else the closed form for that arm, else
            Pinocchio.  The three agree to rounding.  The first compiled call on a
            machine compiles the kernels (about 10 s) and caches them on disk; a new
            process then loads them in about 0.6 s.
        observe: Called after every integration step as
            ``observe(t, q, v, batch_slice)``: ``t`` (float) the time [s] reached,
            ``k * t_final / N`` for step ``k = 1 .. N`` (not called at t = 0); ``q``,
            ``v`` read-only ``(b, nv)`` arrays of the state of the motions of the current
            chunk at ``t``, valid only during the call (copy what you keep);
            ``batch_slice`` the ``slice`` of rows of the whole batch (of ``q0``) that the
            chunk holds, so row ``i`` of ``q`` is motion ``batch_slice.start + i``.  Chunks
            run one after the other, each from t = 0 to t_final, in order of their rows;
            the calls come from the calling thread (an observer turns the closed form's
            chunk threads off).  Its return value is ignored.
        chunk_size: Motions integrated together (default: as many as fit in about
            2 MiB of working arrays, 4096 for two joints: see
            :func:`~twolink_pin.simulation.batch.chunking.chunk_rows`).
            Results do not depend on it.
        progress: Show a tqdm progress bar on stderr: ``None`` (default) when stderr is a
            terminal, ``True`` always, ``False`` never.
        tau: Input joint torque [N m] held constant over each motion: ``(nv,)`` for
            every motion or ``(B, nv)``; ``None`` (default) for free motion.
        rtol: ``"dop853"``: relative tolerance (default 1e-10, as :func:`simulate`).
        atol: ``"dop853"``: absolute tolerance (default 1e-12).
        max_nfev: ``"dop853"``: evaluations after which a motion stops (its ``finite``
            False, ``status`` says why).
        max_steps: Fixed-step methods: the most motion-steps ``B x t_final / dt`` the
            batch may ask for (default :data:`MAX_MOTION_STEPS`), refused before it starts.

    Returns:
        A :class:`BatchTrajectory` with ``t (S,)``, ``q (S, B, nv)``, ``v (S, B, nv)``,
        ``energy`` (``(S, B)`` arrays), ``dissipated (S, B)``, ``work (S, B)`` and
        ``finite (B,)``.  A
        motion that blows up does not stop the others: its ``finite`` entry is False.

    Warns:
        PhysicsWarning: with ``method="rk4"``, when ``dt`` exceeds the largest stable
            RK4 step of the arm's fastest mode, or errs by more than 1 % per period of
            it, linearised about (up to 8 of) the initial poses
            (:func:`twolink_pin.analysis.check_time_step`).

    Raises:
        StateError: bad shapes, non-finite initial states or torques, times, method,
            backend, threads, chunk size, ``backend="closed-form"`` or ``"compiled"``
            for an arm that is not the two-link arm, or ``"compiled"`` with an
            observer it cannot run in its loop.
    """
    q_all, v_all = initial_states(q0, v0, arm.joint_names)
    if method in ADAPTIVE_METHODS:
        return _adaptive(arm, q_all, v_all, t_final, dt=dt, samples=samples, threads=threads, backend=backend,
                         observe=observe, tau=tau, rtol=rtol, atol=atol, max_nfev=max_nfev)
    if dt is None:
        raise StateError(f"method {method!r} is a fixed-step method: give dt [s] (or method='dop853' with rtol/atol)",
                         name="dt", value=dt)
    if rtol is not None or atol is not None:
        raise StateError(f"rtol/atol are for method 'dop853'; method {method!r} takes a fixed step dt",
                         name="rtol" if rtol is not None else "atol", value=rtol if rtol is not None else atol)
    check_threads(threads)
    if isinstance(samples, (int, np.integer)) and not isinstance(samples, bool):
        check_output_memory(int(samples), q_all.shape[0], arm.nv)
    grid = _time_grid(t_final, dt, samples, q_all.shape[0], max_steps)
    integrator = _integrator(method, arm, grid.h, q_all)
    _check_observer(observe)
    b_total = q_all.shape[0]
    torque = _torques(arm, tau, b_total)
    engine = make_backend(arm, backend, threads, method=method, observe=observe, batch_size=b_total)
    if isinstance(engine, CompiledBackend):
        return _simulate_compiled(arm, engine, q_all, v_all, torque, grid, method, integrator.order,
                                  observe, chunk_size, progress)
    rows = _rows_per_chunk(chunk_size, arm.nv, b_total)
    workers, rows = _chunk_threads(engine, observe, b_total, rows)
    out = _Samples.empty(grid, b_total, arm.nv)
    bar = _progress(progress, b_total * grid.steps, f"{engine.name} {method}")

    def run_chunk(sl: slice) -> None:
        chunk_tau = None if torque is None else torque[sl]
        _integrate_chunk(sl, q_all[sl], v_all[sl], engine=engine, integrator=integrator,
                         rates=_rates(engine, arm.damping, chunk_tau), torque=chunk_tau is not None, grid=grid,
                         observe=observe, out=out, bar=bar)

    try:
        _run_chunks(run_chunk, b_total, rows, workers)
    finally:
        if bar is not None:
            bar.close()
    return BatchTrajectory(
        t=out.t, q=out.q, v=out.v, energy=Energy(*out.energy), dissipated=out.dissipated, work=out.work,
        finite=out.finite,
        joint_names=arm.joint_names, method=method, order=integrator.order, dt=grid.h, steps=grid.steps,
        backend=engine.name, threads=max(1, workers) if engine.chunk_threads > 1 else engine.threads,
        chunk_size=rows, source=arm.source,
    )


def _adaptive(arm: Arm, q_all: np.ndarray, v_all: np.ndarray, t_final: float, *, dt: float | None, samples: int,
              threads: int | None, backend: str, observe: Observer | None, tau: ArrayLike | None,
              rtol: float | None, atol: float | None, max_nfev: int) -> BatchTrajectory:
    """:func:`simulate_batch` with an adaptive method: checks, then :func:`~.adaptive.simulate_adaptive`."""
    check_threads(threads)
    if dt is not None:
        raise StateError("method 'dop853' chooses its own steps: give rtol/atol, not dt", name="dt", value=dt)
    if observe is not None:
        raise StateError("method 'dop853' takes no observer (each motion has its own steps); use a fixed-step "
                         "method to observe every step", name="observe", value=observe)
    t_final = positive(t_final, "t_final", "s")
    integer(samples, "samples", minimum=2)
    rtol = positive(1e-10 if rtol is None else rtol, "rtol")
    atol = positive(1e-12 if atol is None else atol, "atol")
    rtol = max(float(rtol), 100 * float(np.finfo(float).eps))  # SciPy's floor
    check_output_memory(samples, q_all.shape[0], arm.nv)
    torque = _torques(arm, tau, q_all.shape[0])
    settings = AdaptiveSettings(t_final, float(rtol), float(atol), max_nfev=integer(max_nfev, "max_nfev", minimum=1))
    return simulate_adaptive(arm, q_all, v_all, torque, int(samples), settings, backend=backend, threads=threads)


def _simulate_compiled(
    arm: Arm,
    engine: CompiledBackend,
    q_all: np.ndarray,
    v_all: np.ndarray,
    torque: np.ndarray | None,
    grid: _TimeGrid,
    method: str,
    order: int,
    observe: Observer | None,
    chunk_size: int | None,
    progress: bool | None,
) -> BatchTrajectory:
    """The batch on the compiled kernels: every motion whole in the kernel, ``observe``
    (``None`` or a :class:`StepObserver` of the batch) in its loop."""
    from ..compiled.batch import integrate, pack_observer, unpack_observer

    b_total = q_all.shape[0]
    rows = _rows_per_chunk(COMPILED_ROWS if chunk_size is None else chunk_size, arm.nv, b_total)
    observer = observe if isinstance(observe, StepObserver) else None
    state = None if observer is None else pack_observer(*observer.state())
    bar = _progress(progress, b_total * grid.steps, f"{engine.name} {method}")
    try:
        out = integrate(engine.packed, q_all, v_all, method=method, steps=grid.steps, stride=grid.stride,
                        t_final=grid.t_final, tau=torque, observer=state, flips=observer is not None and observer.flips,
                        peaks=observer is not None and observer.peaks, threads=engine.threads, rows=rows,
                        done=None if bar is None else (lambda n: bar.update(n * grid.steps)))
    finally:
        if bar is not None:
            bar.close()
    if observer is not None and state is not None:
        unpack_observer(state, *observer.state())
    energy = Energy(*out.energy)
    return BatchTrajectory(
        t=np.linspace(0.0, grid.t_final, grid.samples), q=out.q, v=out.v, energy=energy, dissipated=out.dissipated,
        work=out.work, finite=out.finite, joint_names=arm.joint_names, method=method, order=order, dt=grid.h,
        steps=grid.steps, backend=engine.name, threads=engine.threads if b_total > 1 else 1, chunk_size=rows,
        source=arm.source,
    )


def _integrator(method: str, arm: Arm, h: float, q_all: np.ndarray) -> Integrator:
    """The integrator called ``method``; for RK4, warn when the step ``h`` [s] is too coarse.

    The warning (:class:`PhysicsWarning`) concerns the fastest mode linearised about the
    initial poses ``q_all`` [rad]; the RK4 stability region is the one this advice knows.
    """
    if method not in INTEGRATORS:
        raise StateError(f"unknown method {method!r}; expected one of {', '.join(INTEGRATORS)}",
                         name="method", value=method)
    if method == "rk4":
        check_time_step(arm, h, q_all, accuracy=TIME_STEP_ACCURACY)
    return INTEGRATORS[method]


def _check_observer(observe: Observer | None) -> None:
    """Refuse an ``observe`` that is neither ``None`` nor callable."""
    if observe is not None and not callable(observe):
        raise StateError(f"observe must be callable as observe(t, q, v, batch_slice), got {observe!r}",
                         name="observe", value=observe)


def _rows_per_chunk(chunk_size: int | None, nv: int, b_total: int) -> int:
    """Motions a chunk holds: ``chunk_size`` (an integer >= 1) or the default for ``nv``, at most ``b_total``."""
    rows = chunk_rows(nv) if chunk_size is None else chunk_size
    if isinstance(rows, bool) or not isinstance(rows, (int, np.integer)) or rows < 1:
        raise StateError(f"chunk_size must be an integer >= 1, got {chunk_size!r}", name="chunk_size",
                         value=chunk_size)
    return int(min(rows, b_total))


def _chunk_threads(engine: _Backend, observe: Observer | None, b_total: int, rows: int) -> tuple[int, int]:
    """``(workers, rows)``: the Python threads that integrate chunks, and the rows of a chunk.

    Only the closed form without an observer runs chunks on threads, each of at least
    :data:`CLOSED_FORM_MIN_ROWS_PER_THREAD` motions; the chunks shrink so that every
    thread gets one.
    """
    workers = 1
    if observe is None and engine.chunk_threads > 1:  # closed form: chunks on threads
        workers = min(engine.chunk_threads, b_total // CLOSED_FORM_MIN_ROWS_PER_THREAD)
        if workers > 1:
            rows = min(rows, -(-b_total // workers))
            workers = min(workers, -(-b_total // rows))
    return workers, rows


def _rates(engine: _Backend, damping: np.ndarray, tau: np.ndarray | None = None) -> Rates:
    """The right-hand side ``rates(q, v) -> (a, power)`` under the input torques ``tau`` ``(b, nv)`` [N m].

    ``a`` [rad/s^2] is the backend's acceleration; ``power`` [W] the power ``v^T D v``
    that the damping ``D`` [N m s/rad] dissipates, ``None`` for an undamped arm; with a
    torque, ``(b, 2)``: that power and the power ``tau^T v`` the torque puts in.
    """
    accel = engine.acceleration
    damped = [(j, float(dj)) for j, dj in enumerate(damping) if dj != 0.0]
    if tau is not None:

        def driven(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
            power = np.zeros((q.shape[0], 2))
            if damped:
                power[:, 0] = _damping_power(damped, v)
            work = tau[:, 0] * v[:, 0]
            for j in range(1, tau.shape[1]):
                work += tau[:, j] * v[:, j]
            power[:, 1] = work
            return accel(q, v, tau), power

        return driven
    if not damped:

        def undamped(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
            return accel(q, v), None

        return undamped

    def rates(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        return accel(q, v), _damping_power(damped, v)

    return rates


def _damping_power(damped: list[tuple[int, float]], v: np.ndarray) -> np.ndarray:
    """``v^T D v`` [W] over the damped joints ``(j, d_j)``, joint by joint: row by row
    (independent of the chunk) and ~8x faster than a reduction along the short last axis."""
    j0, d0 = damped[0]
    power = d0 * (v[:, j0] * v[:, j0])
    for j, dj in damped[1:]:
        power += dj * (v[:, j] * v[:, j])
    return power


@dataclass(frozen=True)
class _Samples:
    """The sampled output of a batch, filled chunk by chunk (S samples, B motions, nv joints).

    Attributes:
        t: Sample times ``(S,)`` [s].
        q: Angles ``(S, B, nv)`` [rad].
        v: Velocities ``(S, B, nv)`` [rad/s].
        energy: Kinetic, gravity, spring and total energy, four ``(S, B)`` arrays [J].
        dissipated: Energy taken out by damping since t = 0, ``(S, B)`` [J].
        work: Work done by the input torque since t = 0, ``(S, B)`` [J].
        finite: ``(B,)``, False for a motion whose state became non-finite.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    energy: list[np.ndarray]
    dissipated: np.ndarray
    work: np.ndarray
    finite: np.ndarray

    @classmethod
    def empty(cls, grid: _TimeGrid, b_total: int, nv: int) -> _Samples:
        """Arrays for ``grid.samples`` samples of ``b_total`` motions, all finite, nothing dissipated."""
        n_samples = grid.samples
        return cls(
            t=np.linspace(0.0, grid.t_final, n_samples),
            q=np.empty((n_samples, b_total, nv)),
            v=np.empty((n_samples, b_total, nv)),
            energy=[np.empty((n_samples, b_total)) for _ in range(4)],
            dissipated=np.zeros((n_samples, b_total)),
            work=np.zeros((n_samples, b_total)),
            finite=np.ones(b_total, dtype=bool),
        )

    def record(self, j: int, sl: slice, q: np.ndarray, v: np.ndarray, w: np.ndarray | None, engine: _Backend) -> None:
        """Store sample ``j`` of the motions ``sl``: state, ledger ``w`` [J] (dissipated,
        or with a torque ``(b, 2)`` dissipated and work) and energies."""
        self.q[j, sl] = q
        self.v[j, sl] = v
        if w is not None and w.ndim == 2:
            self.dissipated[j, sl] = w[:, 0]
            self.work[j, sl] = w[:, 1]
        elif w is not None:
            self.dissipated[j, sl] = w
        self.finite[sl] &= np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(v), axis=1)
        with np.errstate(all="ignore"):
            e = engine.energy(q, v)
        for out, value in zip(self.energy, e):
            out[j, sl] = value


def _integrate_chunk(
    sl: slice,
    q0: np.ndarray,
    v0: np.ndarray,
    *,
    engine: _Backend,
    integrator: Integrator,
    rates: Rates,
    torque: bool,
    grid: _TimeGrid,
    observe: Observer | None,
    out: _Samples,
    bar: Any,
) -> None:
    """Integrate the motions ``sl`` of the batch from ``(q0, v0)`` over ``grid`` into ``out``.

    ``torque``: whether ``rates`` carries an input torque (a ledger of two columns).

    ``observe`` sees every step (see :func:`_notify`); ``bar`` (a tqdm bar or ``None``)
    advances by motion-steps.
    """
    every = max(1, grid.steps // 200)
    with np.errstate(all="ignore"):  # a motion that blows up is reported in `finite`
        q = np.array(q0, dtype=float, order="C")
        v = np.array(v0, dtype=float, order="C")
        w = np.zeros((q.shape[0], 2)) if torque else np.zeros(q.shape[0]) if engine.has_damping else None
        out.record(0, sl, q, v, w, engine)
        for k in range(1, grid.steps + 1):
            q, v, w = integrator.step(rates, q, v, w, grid.h)
            if observe is not None:
                _notify(observe, grid.t_final * k / grid.steps, q, v, sl)
            if k % grid.stride == 0:
                out.record(k // grid.stride, sl, q, v, w, engine)
            if bar is not None and k % every == 0:
                bar.update(every * q.shape[0])
        if bar is not None:
            bar.update((grid.steps % every) * q.shape[0])


def _notify(observe: Observer, t: float, q: np.ndarray, v: np.ndarray, sl: slice) -> None:
    """Call ``observe(t, q, v, sl)`` with read-only views of the chunk's state at ``t`` [s]."""
    qv, vv = q.view(), v.view()
    qv.flags.writeable = False
    vv.flags.writeable = False
    observe(t, qv, vv, sl)


def _run_chunks(run_chunk: Callable[[slice], None], b_total: int, rows: int, workers: int) -> None:
    """Call ``run_chunk`` on each chunk of ``rows`` motions, on ``workers`` threads when more than one."""
    if workers > 1:
        with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="twolink-batch") as pool:
            for future in [pool.submit(run_chunk, sl) for sl in chunks(b_total, rows)]:
                future.result()
    else:
        for sl in chunks(b_total, rows):
            run_chunk(sl)
