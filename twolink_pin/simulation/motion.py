"""Integrating one motion with SciPy, with an energy ledger carried along."""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import scipy.integrate
from numpy.typing import ArrayLike

from ..checks import finite_array, integer, joint_vector, positive, resolvable
from ..errors import SimulationError, SolverError, StateError, StopIntegration
from ..model.arm import Arm
from ..model.energy import Energy
from ..model.passive import damping_torque, passive_torque, spring_energy, spring_torque
from ..work import check_work
from .matlab import ode45
from .trajectory import Trajectory, TrajectoryMetadata

TorqueFunction = Callable[[float, np.ndarray, np.ndarray], ArrayLike]

METHODS: dict[str, type[scipy.integrate.OdeSolver]] = {
    "RK23": scipy.integrate.RK23,
    "RK45": scipy.integrate.RK45,
    "DOP853": scipy.integrate.DOP853,
    "Radau": scipy.integrate.Radau,
    "BDF": scipy.integrate.BDF,
    "LSODA": scipy.integrate.LSODA,
}
#: Methods that are not SciPy's: MATLAB's ode45, step for step (:mod:`twolink_pin.simulation.matlab`).
MATLAB_ODE45 = "matlab-ode45"
#: Every method name :func:`simulate` accepts.
METHOD_NAMES: tuple[str, ...] = (*METHODS, MATLAB_ODE45)
#: Default (rtol, atol): this library's accurate ones for SciPy, MATLAB's for ode45.
DEFAULT_TOLERANCES: dict[str, tuple[float, float]] = {MATLAB_ODE45: (1e-3, 1e-6)}
ACCURATE_TOLERANCES = (1e-10, 1e-12)
#: The most samples one run may return (each holds ~6 nv + 8 floats: 10^7 is ~1 GB for 2 joints).
MAX_SAMPLES = 10_000_000
#: Default work limit: right-hand-side evaluations before a run stops with ``success=False``.
DEFAULT_MAX_NFEV = 10_000_000


class _WorkLimit(StopIntegration):
    """The run used up its work limit (evaluations or seconds)."""


class _NonFiniteError(Exception):
    """The right-hand side met a non-finite quantity (caught here, raised on as SimulationError)."""

    def __init__(self, time: float, quantity: str, value: np.ndarray):
        super().__init__(time, quantity)
        self.time = time
        self.quantity = quantity
        self.value = value


def _diagnose(t: float, x: np.ndarray, out: np.ndarray) -> None:
    """Raise :class:`_NonFiniteError` naming the first non-finite quantity (if any really is)."""
    nv = (x.size - 2) // 2
    for name, values in (("q", x[:nv]), ("v", x[nv : 2 * nv]), ("a", out[nv : 2 * nv]), ("ledger", out[2 * nv :])):
        if not np.all(np.isfinite(values)):
            raise _NonFiniteError(t, name, np.array(values))


def _sample_times(t_final: float, samples: int | None, t_eval: ArrayLike | None) -> np.ndarray:
    if samples is not None and t_eval is not None:
        raise StateError("give samples or t_eval, not both", name="samples")
    if t_eval is not None:
        if np.size(t_eval) > MAX_SAMPLES:
            raise StateError(f"t_eval has {np.size(t_eval)} times, more than the {MAX_SAMPLES} samples a run may "
                             "return", name="t_eval", value=np.size(t_eval))
        times = finite_array(t_eval, "t_eval")
        if times.ndim != 1 or times.size == 0:
            raise StateError(f"t_eval must be a non-empty 1-D array, got shape {times.shape}", name="t_eval")
        if np.any(np.diff(times) <= 0) or times[0] < 0 or times[-1] > t_final:
            raise StateError(f"t_eval must be strictly increasing and within [0, {t_final}] s", name="t_eval")
        return times
    if samples is None:
        needed = math.ceil(t_final / 0.01) + 1
        if needed > MAX_SAMPLES:
            raise StateError(f"t_final = {t_final:g} s at the default 100 samples/s needs {needed:.3g} samples, more "
                             f"than the {MAX_SAMPLES} a run may return: pass samples= or t_eval=",
                             name="samples", value=needed)
        samples = max(2, needed)
    n = integer(samples, "samples", minimum=2)
    if n > MAX_SAMPLES:
        raise StateError(f"samples = {n} is more than the {MAX_SAMPLES} a run may return", name="samples", value=n)
    times = np.linspace(0.0, t_final, n)
    if t_final / (n - 1) < np.finfo(float).tiny or not np.all(np.diff(times) > 0.0):
        # a sample interval below the smallest normal float (2.2e-308 s) is subnormal: it
        # has lost bits, and the times are no longer distinct or evenly spaced
        raise StateError(f"t_final = {t_final!r} s cannot hold {n} distinct sample times: t_final / {n - 1} is below "
                         f"the smallest normal float ({np.finfo(float).tiny:.3g} s), where times lose their bits "
                         "(fewer samples or a longer t_final)", name="t_final", value=t_final)
    return times


def simulate(
    arm: Arm,
    q0: ArrayLike,
    v0: ArrayLike,
    t_final: float,
    *,
    samples: int | None = None,
    t_eval: ArrayLike | None = None,
    torque: TorqueFunction | None = None,
    method: str | type[scipy.integrate.OdeSolver] = "DOP853",
    rtol: float | None = None,
    atol: float | None = None,
    max_nfev: int = DEFAULT_MAX_NFEV,
    max_seconds: float | None = None,
    backend: str = "auto",
    **options: Any,
) -> Trajectory:
    """Integrate the arm's motion from (q0, v0) over [0, t_final] s.

    The state is ``x = [q, v, dissipated, input_work]`` of size ``2 nv + 2``:

    .. math::

        \\dot q = v, \\quad \\dot v = \\mathrm{ABA}(q, v, \\tau - K (q - q_0) - D v),
        \\quad \\dot W_d = v^T D v, \\quad \\dot W_\\tau = \\tau^T v

    so that ``E(t) + W_d(t) - W_tau(t) = E(0)`` holds to the integrator's accuracy.

    Args:
        arm: The arm.
        q0: Initial angles [rad], shape ``(nv,)``.
        v0: Initial velocities [rad/s], shape ``(nv,)``.
        t_final: End time [s], > 0.
        samples: Number of evenly spaced samples from 0 to t_final inclusive (the
            paper's run has 921). Default: one every 10 ms; with ``"matlab-ode45"``,
            ode45's own output points (every step, refined).
        t_eval: Explicit sample times [s] (instead of ``samples``).
        torque: Input torque ``torque(t, q, v) -> tau`` [N m], shape ``(nv,)``.
        method: A SciPy ``solve_ivp`` method name (``"DOP853"``, ``"RK45"``, ``"RK23"``,
            ``"Radau"``, ``"BDF"``, ``"LSODA"``), an ``OdeSolver`` subclass, or
            ``"matlab-ode45"``: MATLAB's ode45 step for step (:func:`twolink_pin.simulation.matlab.ode45`)
            on the state ``[q, v]``; the ledger rides along without steering the steps.
            With ``samples``/``t_eval`` it is ode45 given ``tspan`` = those times (which,
            as in MATLAB, sets the initial step from the first interval); with neither,
            ``tspan = [0, t_final]`` and ``len(run.t) = 1 + refine * nsteps``, as MATLAB
            returns.
        rtol: Relative tolerance (default 1e-10; MATLAB's 1e-3 for ``"matlab-ode45"``).
        atol: Absolute tolerance (default 1e-12; MATLAB's 1e-6 for ``"matlab-ode45"``).
        max_nfev: Work limit: right-hand-side evaluations after which the run stops
            with ``success=False``, a message and the samples reached so far.
        max_seconds: Wall-time limit [s] with the same effect (default: none).
        backend: ``"scipy"`` (the solver's Python loop on Pinocchio's ABA),
            ``"compiled"`` (a numba kernel on the closed form, for the planar two-link chain
            (``arm.is_planar_two_link``, wherever the arm came from)
            without ``torque`` or ``max_seconds``: SciPy's DOP853 step for step,
            :mod:`twolink_pin.simulation.compiled.dop853`, options ``max_step``/``first_step``; or
            MATLAB's ode45 step for step for an undamped arm, :mod:`twolink_pin.simulation.compiled.ode45`,
            options ``max_step``/``initial_step``/``refine``, ode45's own output points or
            ``samples=2``; results equal the Python path's to rounding) or ``"auto"``
            (default): compiled where it applies, else the Python loop.
        **options: Passed to the SciPy solver (e.g. ``max_step``, ``first_step``), or to
            ode45 (``max_step``, ``initial_step``, ``refine``, ``norm_control``).

    Returns:
        A :class:`Trajectory` with ``success``, ``message`` and ``nfev`` like SciPy's
        result. When the solver gives up, ``success`` is False and the samples stop at
        the last time reached.

    Raises:
        StateError: bad initial state, times or options.
        SimulationError: the state, acceleration or torque became non-finite; it names
            the time and the quantity and carries the trajectory up to that point in
            ``partial``.
    """
    q0 = joint_vector(q0, "q0", arm.joint_names)
    v0 = joint_vector(v0, "v0", arm.joint_names)
    t_final = positive(t_final, "t_final", "s")
    solver_class, method_name, rtol, atol = _resolve_method(method, rtol, atol)
    resolution = max(rtol, atol)
    resolvable(q0, "q0", arm.joint_names, resolution)
    resolvable(v0, "v0", arm.joint_names, resolution)
    if method_name == MATLAB_ODE45 and samples is None and t_eval is None:
        times = None  # ode45's own output points
    else:
        times = _sample_times(t_final, samples, t_eval)
    max_nfev = integer(max_nfev, "max_nfev", minimum=1)
    max_seconds = None if max_seconds is None else positive(max_seconds, "max_seconds", "s")
    x0 = np.concatenate([q0, v0, [0.0, 0.0]])
    metadata = _metadata(arm, method_name, rtol, atol, torque)
    options = dict(options)
    _check_step_options(options, t_final, method_name)
    if times is not None and np.any(times > 0):  # (ode45's own output points: every step is a sample)
        _check_first_sample_reachable(arm, torque, x0, t_final, float(times[times > 0][0]), method_name, max_nfev)
    run = None
    if _compiled_applies(backend, arm, method_name, torque, max_seconds, options, times, t_final):
        if method_name == MATLAB_ODE45:
            run = _simulate_compiled_ode45(arm, x0, t_final, times, metadata, options, max_nfev)
        else:
            assert times is not None
            run = _simulate_compiled(arm, x0, t_final, times, metadata, options, max_nfev)
    if run is None:
        rhs = _limited(_right_hand_side(arm, torque), max_nfev, max_seconds)
        if solver_class is None:
            run = _simulate_ode45(arm, rhs, x0, t_final, times, torque, metadata, options)
        else:
            assert times is not None
            run = _simulate_scipy(arm, solver_class, rhs, x0, t_final, times, torque, metadata, options)
    return _ledger_checked(run, rtol)


#: Explicit Runge-Kutta steps are stable only for ``h |lambda| <= STABLE_STEP`` at the
#: fastest mode ``lambda`` of the motion; 10 is beyond the real and the imaginary extent
#: of every stability region of SciPy's explicit methods and MATLAB's ode45 (at most
#: about 6), so ``t |lambda| / STABLE_STEP`` steps is a lower estimate of the steps to time t.
STABLE_STEP = 10.0
#: Right-hand-side evaluations per step of each explicit method (implicit ones are not bounded so).
STAGES = {"RK23": 3, "RK45": 6, "DOP853": 12, MATLAB_ODE45: 6}
#: The energy ledger shows a broken run when its relative error (:meth:`Trajectory.energy_drift`)
#: exceeds this many times the relative tolerance, and :data:`LEDGER_FLOOR`.
LEDGER_FACTOR = 1e6
LEDGER_FLOOR = 1e-2


def _fastest_mode(arm: Arm, torque: TorqueFunction | None, x0: np.ndarray) -> float:
    """``max |lambda|`` [1/s] of the Jacobian of ``(q, v) -> (v, a)`` at the start, by central
    differences: inf when the differences overflow, 0 (no estimate: the run itself reports
    it) when the dynamics at a nearby state are not finite."""
    rhs = _right_hand_side(arm, torque)
    n = x0.size - 2
    jac = np.empty((n, n))
    for j in range(n):
        h = 1e-6 * max(1.0, abs(x0[j]))
        up, down = x0.copy(), x0.copy()
        up[j] += h
        down[j] -= h
        try:
            with np.errstate(all="ignore"):
                jac[:, j] = (rhs(0.0, up)[:n] - rhs(0.0, down)[:n]) / (2 * h)
        except _NonFiniteError:
            return 0.0
    if not np.all(np.isfinite(jac)):
        return math.inf
    return float(np.max(np.abs(np.linalg.eigvals(jac))))


def _check_first_sample_reachable(arm: Arm, torque: TorqueFunction | None, x0: np.ndarray, t_final: float,
                                  t_first: float, method_name: str, max_nfev: int) -> None:
    """Refuse, before integrating, a run whose explicit steps could not reach its first
    sample within ``max_nfev`` evaluations: ``STAGES x t_first x |lambda| / STABLE_STEP``
    with ``lambda`` the fastest mode at the start (a gain of 1e300 or a span of 1e300 s)."""
    stages = STAGES.get(method_name)
    if stages is None:
        return
    rho = _fastest_mode(arm, torque, x0)
    estimate = stages * t_first * rho / STABLE_STEP
    check_work(f"simulate: the fastest mode at the start, {rho:.3g} 1/s (of the arm, its springs and the torque), "
               f"holds {method_name}'s steps to at most {STABLE_STEP:g}/{rho:.3g} s; to the first sample at "
               f"{t_first:g} s", name="t_final", value=t_final, estimate=estimate, unit="evaluations",
               limit=max_nfev, option="max_nfev")


def _ledger_checked(run: Trajectory, rtol: float) -> Trajectory:
    """``run``, with ``success`` False and a message when its energy ledger shows it broke:
    a relative ledger error (:meth:`Trajectory.energy_drift`) over ``LEDGER_FACTOR x rtol``
    and over ``LEDGER_FLOOR`` -- energy made or lost that the tolerance cannot explain."""
    if not run.success or len(run) < 2:
        return run
    drift = run.energy_drift()
    bound = max(LEDGER_FLOOR, LEDGER_FACTOR * rtol)
    if drift <= bound:
        return run
    balance = run.energy_balance()
    return dataclasses.replace(run, success=False, message=(
        f"the energy ledger broke: E + dissipated - input work moved by {float(np.max(np.abs(balance))):.3g} J "
        f"(relative {drift:.3g}, over {bound:.3g} = max({LEDGER_FLOOR:g}, {LEDGER_FACTOR:g} x rtol)); "
        "the motion is not resolved (a state too large for its bits, or a step too coarse)"))


#: What ``backend=`` of :func:`simulate` accepts.
BACKENDS = ("auto", "compiled", "scipy")
_COMPILED_OPTIONS = frozenset({"max_step", "first_step"})


_COMPILED_ODE45_OPTIONS = frozenset({"max_step", "initial_step", "refine"})


def _compiled_applies(backend: str, arm: Arm, method_name: str, torque: TorqueFunction | None,
                      max_seconds: float | None, options: dict[str, Any], times: np.ndarray | None,
                      t_final: float) -> bool:
    """Whether :func:`simulate` runs on a compiled solver (DOP853, or MATLAB's ode45 for
    an undamped arm); ``backend="compiled"`` where it cannot is refused, naming why."""
    if backend not in BACKENDS:
        raise StateError(f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)}", name="backend",
                         value=backend)
    if backend == "scipy":
        return False
    ode45 = method_name == MATLAB_ODE45
    allowed = _COMPILED_ODE45_OPTIONS if ode45 else _COMPILED_OPTIONS
    reasons = [why for why, bad in (
        (f"{arm.source} takes {arm.fast_path}", not arm.is_planar_two_link),
        (f"method {method_name!r} is not 'DOP853' or 'matlab-ode45'", method_name not in ("DOP853", MATLAB_ODE45)),
        ("an input torque is given", torque is not None),
        ("max_seconds is given", max_seconds is not None),
        (f"options {sorted(set(options) - allowed)} are not {'/'.join(sorted(allowed))}", bool(set(options) - allowed)),
        ("matlab-ode45 on a damped arm (the compiled ode45 carries no energy ledger)",
         ode45 and bool(np.any(arm.damping != 0.0))),
        ("matlab-ode45 with sample times other than [0, t_final]",
         ode45 and times is not None and not (times.size == 2 and times[0] == 0.0 and times[1] == t_final)),
    ) if bad]
    if reasons and backend == "compiled":
        raise StateError(f"backend 'compiled' cannot run this: {'; '.join(reasons)} (use backend='scipy' or 'auto')",
                         name="backend", value=backend)
    return not reasons


def _simulate_compiled_ode45(arm: Arm, x0: np.ndarray, t_final: float, times: np.ndarray | None,
                             metadata: TrajectoryMetadata, options: dict[str, Any],
                             max_nfev: int) -> Trajectory | None:
    """``matlab-ode45`` on the compiled ode45 (:mod:`twolink_pin.simulation.compiled.ode45`) for an
    undamped arm without torque, whose energy ledger is exactly zero; ``None`` when the
    run needs more than ``max_nfev`` evaluations (the Python solver then stops it where
    the limit falls)."""
    from .compiled.ode45 import ode45_two_link
    from .compiled.two_link import packed_arm

    packed = packed_arm(arm)
    try:
        result = ode45_two_link(packed, np.array([0.0, t_final]), x0[:4], rtol=metadata.rtol, atol=metadata.atol,
                                **options)
    except SolverError as err:
        if err.name == "fun":
            raise SimulationError(f"matlab-ode45: {err}", time=err.time) from err
        raise StateError(str(err), name=err.name, value=err.value) from err
    stats = result.stats
    if stats.nfevals > max_nfev:
        return None
    t, y = result.t, result.y
    if times is not None and stats.success:  # samples = 2: the ends of MATLAB's refined output
        t, y = t[[0, -1]], y[[0, -1]]
    x = np.zeros((t.size, 6))
    x[:, :4] = y
    message = stats.message if not stats.success else (
        f"{stats.nsteps} successful steps, {stats.nfailed} failed attempts, {stats.nfevals} function evaluations")
    return _assemble(arm, t, x, None, stats.success, message, stats.nfevals, metadata)


def _simulate_compiled(arm: Arm, x0: np.ndarray, t_final: float, times: np.ndarray, metadata: TrajectoryMetadata,
                       options: dict[str, Any], max_nfev: int) -> Trajectory:
    """:func:`simulate` on the compiled DOP853 (:mod:`twolink_pin.simulation.compiled.dop853`)."""
    import warnings

    from .compiled.dop853 import DOP_NON_FINITE, DOP_TOO_SMALL_STEP, DOP_WORK_LIMIT, dop853_two_link
    from .compiled.two_link import packed_arm

    max_step = float(options.get("max_step", np.inf))
    first_step = options.get("first_step")
    rtol = metadata.rtol
    floor = 100 * np.finfo(float).eps
    if rtol < floor:  # SciPy's floor, with SciPy's warning
        warnings.warn(f"At least one element of `rtol` is too small. Setting `rtol = np.maximum(rtol, {floor})`.",
                      UserWarning, stacklevel=3)
        rtol = floor
    packed = packed_arm(arm)
    run = dop853_two_link(packed, x0, t_final, times, rtol=rtol, atol=metadata.atol, max_step=max_step,
                          first_step=first_step, max_nfev=max_nfev)
    taken = run.samples.shape[0]

    def build(success: bool, message: str) -> Trajectory:
        return _assemble(arm, times[:taken], run.samples, None, success, message, run.nfev, metadata)

    if run.status == DOP_NON_FINITE:
        try:
            _diagnose(run.t_status, run.x_status, run.f_status)
            raise _NonFiniteError(run.t_status, "a", run.f_status[2:4])
        except _NonFiniteError as bad:
            partial = build(False, f"non-finite {bad.quantity} at t = {bad.time:.9g} s") if taken else None
            raise _stopped(bad, partial) from None
    if run.status == DOP_WORK_LIMIT:
        return build(False, f"stopped at t = {run.t_status:.9g} s: the work limit of {max_nfev} evaluations "
                            "(max_nfev) was reached")
    if run.status == DOP_TOO_SMALL_STEP:
        return build(False, "Required step size is less than spacing between numbers.")
    return build(True, "The solver successfully reached the end of the integration interval.")


def _check_step_options(options: dict[str, Any], t_final: float, method_name: str) -> None:
    """``max_step`` [s] a number > 0 (inf allowed) and ``first_step`` [s] in (0, t_final], where given
    (SciPy lets a NaN ``max_step`` through, and says a bad one with a bare ValueError)."""
    for name in ("max_step", "first_step"):
        if name not in options or options[name] is None:
            continue
        value = options[name]
        number = not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating))
        top = math.inf if name == "max_step" else t_final
        if not number or not 0.0 < float(value) <= top:
            raise StateError(f"bad solver option for {method_name}: {name} must be a number of seconds in "
                             f"(0, {top:g}], got {value!r}", name=name, value=value)
        options[name] = float(value)


def _limited(rhs: Callable[[float, np.ndarray], np.ndarray], max_nfev: int,
             max_seconds: float | None) -> Callable[[float, np.ndarray], np.ndarray]:
    """``rhs`` that raises :class:`_WorkLimit` after ``max_nfev`` calls or ``max_seconds``."""
    calls = 0
    deadline = None if max_seconds is None else time.monotonic() + max_seconds

    def limited(t: float, x: np.ndarray) -> np.ndarray:
        nonlocal calls
        calls += 1
        if calls > max_nfev:
            raise _WorkLimit(f"stopped at t = {t:.9g} s: the work limit of {max_nfev} evaluations (max_nfev) "
                             "was reached")
        if deadline is not None and calls % 256 == 0 and time.monotonic() > deadline:
            raise _WorkLimit(f"stopped at t = {t:.9g} s: the time limit of {max_seconds:g} s (max_seconds) "
                             "was reached")
        return rhs(t, x)

    return limited


def _resolve_method(
    method: str | type[scipy.integrate.OdeSolver], rtol: float | None, atol: float | None
) -> tuple[type[scipy.integrate.OdeSolver] | None, str, float, float]:
    """(SciPy solver class or None for ode45, method name, rtol, atol with defaults)."""
    default_rtol, default_atol = DEFAULT_TOLERANCES.get(method if isinstance(method, str) else "",
                                                        ACCURATE_TOLERANCES)
    rtol = default_rtol if rtol is None else rtol
    atol = default_atol if atol is None else atol
    rtol, atol = positive(rtol, "rtol"), positive(atol, "atol")
    if method == MATLAB_ODE45:
        return None, MATLAB_ODE45, float(rtol), float(atol)
    if isinstance(method, str):
        if method not in METHODS:
            raise StateError(
                f"unknown method {method!r}; expected one of {', '.join(METHOD_NAMES)} or an OdeSolver subclass",
                name="method", value=method,
            )
        return METHODS[method], method, float(rtol), float(atol)
    if isinstance(method, type) and issubclass(method, scipy.integrate.OdeSolver):
        return method, method.__name__, float(rtol), float(atol)
    raise StateError(f"method must be a name or an OdeSolver subclass, got {method!r}", name="method")


def _right_hand_side(arm: Arm, torque: TorqueFunction | None) -> Callable[[float, np.ndarray], np.ndarray]:
    """``f(t, x)`` of the state ``[q, v, dissipated, input_work]`` (see :func:`simulate`)."""
    nv = arm.nv
    model = arm.model
    data = model.createData()
    k, q_rest, d = arm.stiffness, arm.rest_angles, arm.damping
    zeros = np.zeros(nv)

    def input_torque(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        if torque is None:
            return zeros
        try:
            tau = np.asarray(torque(t, q.copy(), v.copy()), dtype=float)
        except (TypeError, ValueError) as err:
            raise StateError(f"torque(t, q, v) at t = {t:.6g} s did not return numbers: {err}", name="torque") from err
        if tau.shape != (nv,):
            raise StateError(
                f"torque(t, q, v) must return shape ({nv},), got {tau.shape} at t = {t:.6g} s",
                name="torque", expected=f"shape ({nv},)", value=tau.shape,
            )
        if not np.all(np.isfinite(tau)):
            raise _NonFiniteError(t, "tau", tau)
        return tau

    has_damping = bool(np.any(d != 0.0))

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        q, v = x[:nv], x[nv : 2 * nv]
        tau = input_torque(t, q, v)
        passive = passive_torque(k, q_rest, d, q, v) if has_damping else spring_torque(k, q_rest, q)
        a = pin.aba(model, data, q, v, tau + passive if torque is not None else passive)
        out = np.empty_like(x)
        out[:nv] = v
        out[nv : 2 * nv] = a
        out[2 * nv] = float(np.dot(d * v, v)) if has_damping else 0.0
        out[2 * nv + 1] = float(np.dot(tau, v)) if torque is not None else 0.0
        # One sum instead of elementwise checks: NaN and inf propagate through it. A
        # non-finite q or v (from an overflowing stage) shows up in a as well.
        if not math.isfinite(a.sum()):
            _diagnose(t, x, out)
        return out

    return rhs


def _metadata(
    arm: Arm, method_name: str, rtol: float, atol: float, torque: TorqueFunction | None
) -> TrajectoryMetadata:
    return TrajectoryMetadata.of_arm(arm, method_name, rtol=rtol, atol=atol, has_torque=torque is not None)


def _stopped(bad: _NonFiniteError, partial: Trajectory | None) -> SimulationError:
    return SimulationError(
        f"the simulation stopped at t = {bad.time:.9g} s: {bad.quantity} became non-finite "
        f"({np.array2string(np.asarray(bad.value), precision=4)})",
        time=bad.time, quantity=bad.quantity, partial=partial,
    )


def _simulate_scipy(
    arm: Arm,
    solver_class: type[scipy.integrate.OdeSolver],
    rhs: Callable[[float, np.ndarray], np.ndarray],
    x0: np.ndarray,
    t_final: float,
    times: np.ndarray,
    torque: TorqueFunction | None,
    metadata: TrajectoryMetadata,
    options: dict[str, Any],
) -> Trajectory:
    """:func:`simulate` with a SciPy solver, stepped by hand and sampled from its dense output."""
    width = x0.size
    sampled: list[np.ndarray] = []
    sample_times: list[float] = []
    next_index = 0
    if times[0] == 0.0:
        sampled.append(x0.copy())
        sample_times.append(0.0)
        next_index = 1
    solver = None
    nfev = 0

    def build(success: bool, message: str) -> Trajectory:
        return _assemble(arm, np.array(sample_times), np.array(sampled).reshape(-1, width),
                         torque, success, message, nfev, metadata)

    try:
        try:
            solver = solver_class(rhs, 0.0, x0, t_final, rtol=metadata.rtol, atol=metadata.atol, **options)
        except (TypeError, ValueError) as err:  # an unknown option, max_step <= 0, first_step > span, ...
            raise StateError(f"bad solver option for {metadata.method}: {err}", name="options",
                             value=sorted(options)) from err
        message = "The solver successfully reached the end of the integration interval."
        while solver.status == "running":
            step_message = solver.step()
            nfev = solver.nfev
            if solver.status == "failed":
                message = str(step_message)
                break
            t_new = solver.t
            end = next_index
            while end < len(times) and times[end] <= t_new:
                end += 1
            if end > next_index:
                dense = solver.dense_output()
                for ti in times[next_index:end]:
                    sampled.append(dense(ti) if ti != t_new else solver.y.copy())
                    sample_times.append(float(ti))
                next_index = end
        nfev = solver.nfev
    except _NonFiniteError as bad:
        nfev = 0 if solver is None else solver.nfev
        partial = build(False, f"non-finite {bad.quantity} at t = {bad.time:.9g} s") if sampled else None
        raise _stopped(bad, partial) from None
    except _WorkLimit as limit:
        nfev = 0 if solver is None else solver.nfev
        return build(False, str(limit))
    success = solver.status == "finished"
    nv = arm.nv
    states = np.array(sampled).reshape(-1, width)
    bad_rows = np.flatnonzero(~np.all(np.isfinite(states), axis=1))
    if bad_rows.size:  # dense output can overflow even when every step was finite
        first = int(bad_rows[0])
        quantity = "q" if not np.all(np.isfinite(states[first, :nv])) else "v"
        sampled, sample_times = sampled[:first], sample_times[:first]
        raise SimulationError(
            f"the simulation stopped at t = {times[first]:.9g} s: the interpolated {quantity} became non-finite",
            time=float(times[first]), quantity=quantity,
            partial=build(False, f"non-finite {quantity} at t = {times[first]:.9g} s") if sampled else None,
        )
    return build(success, message)


def _simulate_ode45(
    arm: Arm,
    rhs: Callable[[float, np.ndarray], np.ndarray],
    x0: np.ndarray,
    t_final: float,
    times: np.ndarray | None,
    torque: TorqueFunction | None,
    metadata: TrajectoryMetadata,
    options: dict[str, Any],
) -> Trajectory:
    """:func:`simulate` with MATLAB's ode45 on ``[q, v]``, the two ledger entries as quadratures."""
    allowed = {"max_step", "initial_step", "refine", "norm_control"}
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise StateError(f"bad option(s) for matlab-ode45: {', '.join(unknown)}; expected {', '.join(sorted(allowed))}",
                         name="options", value=unknown)
    if times is None:
        tspan, keep = np.array([0.0, t_final]), None
    elif times.size == 2 and times[0] == 0.0:  # MATLAB would refine a 2-element tspan
        tspan, keep = times, np.array([0, -1])
    elif times[0] == 0.0:
        tspan, keep = times, None
    else:  # ode45 starts at tspan[0]: start at 0 and drop that row
        tspan, keep = np.concatenate([[0.0], times]), np.arange(1, times.size + 1)
    try:
        result = ode45(rhs, tspan, x0, quadrature=2, rtol=metadata.rtol, atol=metadata.atol, **options)
    except _NonFiniteError as bad:
        raise _stopped(bad, None) from None
    except SolverError as err:
        if err.name == "fun":
            raise SimulationError(f"matlab-ode45: {err}", time=err.time) from err
        raise StateError(str(err), name=err.name, value=err.value) from err
    t, x = result.t, result.y
    if keep is not None and result.stats.success:
        t, x = t[keep], x[keep]
    stats = result.stats
    message = stats.message if not stats.success else (
        f"{stats.nsteps} successful steps, {stats.nfailed} failed attempts, {stats.nfevals} function evaluations")
    return _assemble(arm, t, x, torque, stats.success, message, stats.nfevals, metadata)


def _assemble(
    arm: Arm,
    t: np.ndarray,
    x: np.ndarray,
    torque: TorqueFunction | None,
    success: bool,
    message: str,
    nfev: int,
    metadata: TrajectoryMetadata,
) -> Trajectory:
    nv = arm.nv
    q, v = x[:, :nv], x[:, nv : 2 * nv]
    tau = np.zeros_like(q)
    a = np.zeros_like(q)
    kinetic, gravity = np.zeros(len(t)), np.zeros(len(t))
    if torque is not None:
        for i in range(len(t)):
            tau[i] = np.asarray(torque(float(t[i]), q[i].copy(), v[i].copy()), dtype=float)
            if not np.all(np.isfinite(tau[i])):
                raise SimulationError(
                    f"torque(t, q, v) returned a non-finite tau at the sample t = {t[i]:.9g} s: {tau[i].tolist()}",
                    time=float(t[i]), quantity="tau",
                )
    # The same quantities as Arm.forward_dynamics and Arm.energy (tests hold them equal),
    # called on Pinocchio directly: the states are already checked finite, and the per-call
    # argument checks would cost more than the integration on finely sampled runs.
    model, data = arm.model, arm.model.createData()
    k, q_rest, d = arm.stiffness, arm.rest_angles, arm.damping
    for i in range(len(t)):
        a[i] = pin.aba(model, data, q[i], v[i], tau[i] + spring_torque(k, q_rest, q[i]) + damping_torque(d, v[i]))
        kinetic[i] = pin.computeKineticEnergy(model, data, q[i], v[i])
        gravity[i] = pin.computePotentialEnergy(model, data, q[i])
    spring = np.sum(spring_energy(k, q_rest, q), axis=1)
    energy = Energy(kinetic, gravity, spring, kinetic + gravity + spring)
    return Trajectory(
        t=t, q=q, v=v, a=a, tau=tau, energy=energy,
        dissipated=x[:, 2 * nv], input_work=x[:, 2 * nv + 1],
        success=success, message=message, nfev=int(nfev), metadata=metadata,
    )
