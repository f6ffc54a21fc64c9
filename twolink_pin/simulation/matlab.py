r"""MATLAB's ``ode45``, step for step: the solver the paper ran, re-implemented.

Written from Shampine & Reichelt, "The MATLAB ODE Suite", SIAM J. Sci. Comput. 18(1),
1997, and the documented behaviour of ``ode45`` and ``odeset``.  SciPy's ``RK45`` uses
the same Dormand-Prince 5(4) pair but another initial step, error norm (RMS), step-size
controller and interpolant, so its steps are not MATLAB's; the steps of this one are.
A chaotic motion amplifies every difference in the steps taken, so only the same steps
give the same numbers after 10 s.

What makes it ``ode45`` (each point is tested):

* Dormand-Prince 5(4), first same as last (FSAL), local extrapolation (the step is
  advanced with the 5th-order solution), the error estimated from all seven stages.
* Defaults: ``RelTol = 1e-3``, ``AbsTol = 1e-6``, ``MaxStep = 0.1 |tfinal - t0|``,
  ``Refine = 4``; ``threshold = AbsTol / RelTol`` (per component for a vector AbsTol);
  a ``RelTol`` below ``100 eps`` is raised to it with a warning, as MATLAB does.
* Initial step: ``absh = min(hmax, |tspan[1] - tspan[0]|)``;
  ``rh = ||f0 ./ max(|y0|, threshold)||_inf / (0.8 RelTol^(1/5))``; if ``absh rh > 1``
  then ``absh = 1 / rh``; at least ``hmin = 16 eps(t)``.
* Error of a step: ``err = absh ||(f E) ./ max(max(|y|, |ynew|), threshold)||_inf``
  (the max norm), accepted when ``err <= RelTol``; with ``norm_control`` the 2-norm of
  ``f E`` over ``max(max(||y||, ||ynew||), threshold)``.
* A step within 10 % of the end is stretched to land on ``tfinal`` exactly.
* After a failure: on the first failure of a step
  ``absh = max(hmin, absh max(0.1, 0.8 (RelTol/err)^(1/5)))``, on later failures of the
  same step ``absh = max(hmin, absh / 2)``; a failed stretched step is no longer the
  last; a step accepted after failures keeps the failed-step ``absh`` for the next.
  A failure at ``absh <= hmin`` ends the integration (MATLAB's "unable to meet
  integration tolerances" warning; here ``stats.message`` and ``success = False``); so does a ``fun`` that raises
  :class:`~twolink_pin.errors.StopIntegration` (a terminal event).
* After a success without failure: ``temp = 1.25 (err/RelTol)^(1/5)``;
  ``absh /= temp`` if ``temp > 0.2``, else ``absh *= 5``.
* Output: with a two-element ``tspan``, every step's end point and ``refine - 1``
  interior points of each step from ode45's own 4th-order continuous extension
  (``ntrp45``), so ``1 + refine * nsteps`` rows; with a longer ``tspan``, exactly those
  times (interpolated, or the step end when it falls on one).
* Stats: ``nsteps`` successful steps, ``nfailed`` failed attempts, ``nfevals``
  function evaluations (``1 + 6 (nsteps + nfailed)``).

Not reproduced: event location (``Events``), ``NonNegative``, complex-valued
problems, ``OutputFcn``/``OutputSel``, ``Mass``, the ``sol = ode45(...)`` structure
form and ``deval``, single precision.  Two deliberate departures: a ``fun`` that
returns a non-finite value raises :class:`~twolink_pin.errors.SolverError` (MATLAB
would carry NaN on, since ``NaN > RelTol`` is false), and ``quadrature`` (below)
is an addition of this library.

The stages, the solution and the error estimate are computed in the order of
operations of MATLAB's ode45.m since R2017 (elementwise, summed left to right, the
step size purified before the solution), so each is the same IEEE arithmetic as
MATLAB's.  The continuous extension is a matrix product (``f (h BI) s``), which MATLAB
and NumPy may round differently in the last bit.  A last-bit difference is not always
harmless: the error estimate is a difference of nearly equal terms, so it moves the
next step size by about 1e-11 relative, and a chaotic motion amplifies what follows
(on the paper's arm, by about exp(1.5 x 10) = 3e6 over 10 s); at a step accepted by
a hair's breadth it can even change which steps are taken.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..checks import FloatArray, finite_array, positive
from ..errors import SolverError, StopIntegration, TwoLinkError, TwoLinkWarning

OdeFunction = Callable[[float, FloatArray], ArrayLike]

POW = 1.0 / 5.0
#: Nodes c_2..c_7 of the Dormand-Prince 5(4) pair.
A = np.array([1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
#: Column k holds the weights of stage k + 2 on stages 1..7 (column 6: the 5th-order
#: solution, which is also the 7th stage's argument: FSAL).
B = np.array([
    [1 / 5, 3 / 40, 44 / 45, 19372 / 6561, 9017 / 3168, 35 / 384],
    [0.0, 9 / 40, -56 / 15, -25360 / 2187, -355 / 33, 0.0],
    [0.0, 0.0, 32 / 9, 64448 / 6561, 46732 / 5247, 500 / 1113],
    [0.0, 0.0, 0.0, -212 / 729, 49 / 176, 125 / 192],
    [0.0, 0.0, 0.0, 0.0, -5103 / 18656, -2187 / 6784],
    [0.0, 0.0, 0.0, 0.0, 0.0, 11 / 84],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
])
#: 5th-order minus 4th-order weights: the error estimate is ``h f E``.
E = np.array([71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40])
#: Stage k + 2's weights on stages 1..k + 1 (the rows of ``B.T``, zeros dropped).
STAGE_WEIGHTS: tuple[tuple[float, ...], ...] = tuple(tuple(float(x) for x in B[: k + 1, k]) for k in range(5))
#: (stage index, weight) of the 5th-order solution and of the error estimate: the
#: nonzero entries in ode45.m's order (stage 2's weight is zero in both).
SOLUTION_WEIGHTS: tuple[tuple[int, float], ...] = tuple((j, float(B[j, 5])) for j in range(6) if B[j, 5] != 0.0)
ERROR_WEIGHTS: tuple[tuple[int, float], ...] = tuple((j, float(E[j])) for j in range(7) if E[j] != 0.0)
#: The continuous extension: ``y(t + s h) = y + h f BI [s, s^2, s^3, s^4]``.
BI = np.array([
    [1.0, -183 / 64, 37 / 12, -145 / 128],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 1500 / 371, -1000 / 159, 1000 / 371],
    [0.0, -125 / 32, 125 / 12, -375 / 64],
    [0.0, 9477 / 3392, -729 / 106, 25515 / 6784],
    [0.0, -11 / 7, 11 / 3, -55 / 28],
    [0.0, 3 / 2, -4.0, 5 / 2],
])


@dataclass(frozen=True)
class ODE45Stats:
    """MATLAB's ``'Stats'`` output, plus how the run ended.

    Attributes:
        nsteps: Successful steps.
        nfailed: Failed attempts.
        nfevals: Calls of ``fun`` (the initial slope included).
        success: False when the step size fell to ``hmin`` with the error still too large.
        message: Why the integration stopped.
    """

    nsteps: int
    nfailed: int
    nfevals: int
    success: bool = True
    message: str = "reached tfinal"

    def __str__(self) -> str:  # the lines MATLAB prints with odeset('Stats', 'on')
        return (f"{self.nsteps} successful steps\n{self.nfailed} failed attempts\n"
                f"{self.nfevals} function evaluations")


@dataclass(frozen=True)
class ODE45Result:
    """What :func:`ode45` returns: MATLAB's ``[t, y]`` and its stats.

    Attributes:
        t: Output times, shape ``(n,)`` [units of tspan].
        y: Solution at ``t``, shape ``(n, neq)``, one row per time as in MATLAB.
        stats: :class:`ODE45Stats`.
        t_steps: The step end points ``t0, t1, ...`` (``nsteps + 1`` values).
        h_steps: The size of each successful step (``nsteps`` values).
    """

    t: FloatArray
    y: FloatArray
    stats: ODE45Stats
    t_steps: FloatArray
    h_steps: FloatArray


def ntrp45(t_interp: ArrayLike, t: float, y: FloatArray, h: float, f: FloatArray) -> FloatArray:
    """ode45's continuous extension on the step from ``t`` of size ``h``.

    Args:
        t_interp: Times within the step, shape ``(m,)``.
        t: Start of the step.
        y: Solution at ``t``, shape ``(neq,)``.
        h: Step size (signed).
        f: The step's seven stage slopes, shape ``(neq, 7)``.

    Returns:
        The solution at ``t_interp``, shape ``(neq, m)``.
    """
    s = (np.atleast_1d(np.asarray(t_interp, dtype=float)) - t) / h
    powers = np.cumprod(np.vstack([s, s, s, s]), axis=0)
    return y[:, None] + f @ (h * BI) @ powers


def _positive(name: str, value: float) -> float:
    return positive(value, name, error=SolverError)


def _evaluate(fun: OdeFunction, t: float, y: FloatArray, neq: int) -> FloatArray:
    try:
        out = fun(t, y)
        if type(out) is not np.ndarray or out.dtype != np.float64:
            out = np.asarray(out, dtype=float)
    except TwoLinkError:
        raise
    except (TypeError, ValueError) as err:
        raise SolverError(f"ode45: fun(t, y) at t = {t!r} did not return {neq} numbers ({err})",
                          name="fun", time=t) from err
    if out.shape != (neq,):
        if out.size == neq and out.ndim <= 2:
            out = out.reshape(neq)  # a column vector, as MATLAB code returns
        else:
            raise SolverError(f"ode45: fun(t, y) must return shape ({neq},) like y0, got {out.shape} at t = {t!r}",
                              name="fun", time=t, value=out.shape)
    # One sum instead of an elementwise test: NaN and inf propagate through it (a sum that
    # overflows with every term finite is checked elementwise before it is refused).
    if not math.isfinite(out.sum()) and not np.all(np.isfinite(out)):
        bad = np.flatnonzero(~np.isfinite(out)).tolist()
        raise SolverError(f"ode45: fun(t, y) returned a non-finite value in component(s) {bad} at t = {t!r}",
                          name="fun", time=t, value=out)
    return out


def ode45(
    fun: OdeFunction,
    tspan: ArrayLike,
    y0: ArrayLike,
    *,
    rtol: float = 1e-3,
    atol: float | ArrayLike = 1e-6,
    refine: int = 4,
    max_step: float | None = None,
    initial_step: float | None = None,
    norm_control: bool = False,
    quadrature: int = 0,
) -> ODE45Result:
    """Integrate ``y' = fun(t, y)`` over ``tspan`` as MATLAB's ``ode45`` does.

    Args:
        fun: The right-hand side ``fun(t, y) -> dy/dt``, shape ``(neq,)``.
        tspan: ``[t0, tfinal]`` (output at every step, refined), or more times, strictly
            monotonic (output at exactly those times).  Integration may run backwards.
        y0: Initial state, shape ``(neq,)``.
        rtol: ``RelTol``.
        atol: ``AbsTol``, a scalar or one value per component.
        refine: ``Refine``: output points per step with a two-element ``tspan`` (>= 1).
        max_step: ``MaxStep``; default ``0.1 |tfinal - t0|``.
        initial_step: ``InitialStep``; default: chosen from the initial slope.
        norm_control: ``NormControl``: control the 2-norm of the error, not each component.
        quadrature: Not MATLAB's: the last ``quadrature`` components are integrated with
            the same steps but take no part in the step-size control (initial step, error
            norm), so the steps are MATLAB's for the first ``neq - quadrature`` ones.
            For running totals (work, dissipated energy) carried beside a state.

    Returns:
        :class:`ODE45Result` (``t``, ``y``, ``stats``).

    Raises:
        SolverError: bad tspan, y0, tolerances or options, or a ``fun`` that raises a
            ValueError/TypeError, returns the wrong shape or a non-finite value.
    """
    o, y = odearguments(tspan, y0, rtol, atol, refine, max_step, initial_step, norm_control, quadrature)
    t = o.t0
    f0 = _evaluate(fun, t, y, o.neq)
    nfevals, nsteps, nfailed = 1, 0, 0
    normy = float(np.linalg.norm(y[: o.nctl])) if o.norm_control else 0.0
    absh = _initial_step(o, t, y, f0, normy)
    slopes: list[FloatArray] = [f0] * 7  # the seven stage slopes f1..f7 (FSAL: f7 becomes f1)
    out = _Output(o, y)
    success, message = True, "reached tfinal"

    try:
        done = False
        while not done:
            hmin = 16.0 * np.spacing(abs(t))
            absh = min(o.hmax, max(hmin, absh))
            h = o.tdir * absh
            if 1.1 * absh >= abs(o.tfinal - t):  # stretch the step to land on tfinal
                h = o.tfinal - t
                absh = abs(h)
                done = True

            nofailed = True
            while True:
                tnew, h, ynew = _attempt(fun, t, y, h, slopes, o.tfinal if done else None, o.neq)
                nfevals += 6
                err, normynew = _error(o, absh, y, ynew, slopes, normy)
                if err <= o.rtol:
                    break
                nfailed += 1
                if absh <= hmin:
                    success, done = False, True
                    message = (f"unable to meet integration tolerances without reducing the step size below "
                               f"the smallest value allowed ({hmin:e}) at time t = {t:e}")
                    break
                if nofailed:  # first failure: from the error; later ones: halve
                    nofailed = False
                    absh = max(hmin, absh * max(0.1, 0.8 * (o.rtol / err) ** POW))
                else:
                    absh = max(hmin, 0.5 * absh)
                h = o.tdir * absh
                done = False
            if not success:
                break
            nsteps += 1
            out.add_step(t, y, tnew, ynew, h, slopes)
            if done:
                break
            if nofailed:  # no failures: a new step size from this step's error
                temp = 1.25 * (err / o.rtol) ** POW
                absh = absh / temp if temp > 0.2 else 5.0 * absh
            t, y, normy = tnew, ynew, normynew
            slopes[0] = slopes[6]
    except StopIntegration as stop:
        success, message = False, str(stop) or "stopped by fun"
    stats = ODE45Stats(nsteps=nsteps, nfailed=nfailed, nfevals=nfevals, success=success, message=message)
    return out.result(stats)


@dataclass(frozen=True)
class Settings:
    """ode45's checked arguments and the quantities derived from them (see :func:`odearguments`)."""

    tspan: FloatArray
    t0: float
    tfinal: float
    tdir: float
    neq: int
    nctl: int  # the first nctl components control the step
    rtol: float
    threshold: float | FloatArray
    refine: int
    hmax: float
    htry: float | None
    htspan: float
    norm_control: bool


def odearguments(tspan: ArrayLike, y0: ArrayLike, rtol: float, atol: float | ArrayLike, refine: int,
                 max_step: float | None, initial_step: float | None, norm_control: bool,
                 quadrature: int) -> tuple[Settings, FloatArray]:
    """Check ode45's arguments and derive its settings (MATLAB's ``odearguments`` step):
    returns the :class:`Settings` and ``y0`` as a float array.

    Raises:
        SolverError: an argument is refused (see :func:`ode45`).
    """
    try:
        times = np.asarray(tspan, dtype=float).ravel()
        y = np.array(y0, dtype=float).ravel()
    except (TypeError, ValueError) as err:
        raise SolverError(f"ode45: tspan and y0 must be arrays of numbers ({err})", name="tspan") from err
    if times.size < 2:
        raise SolverError(f"ode45: tspan must have at least two times [t0, tfinal], got {times.size}",
                          name="tspan", value=times)
    finite_array(times, "tspan", error=SolverError)
    t0, tfinal = float(times[0]), float(times[-1])
    if t0 == tfinal:
        raise SolverError("ode45: the first and last times of tspan must differ", name="tspan", value=times)
    tdir = 1.0 if tfinal > t0 else -1.0
    if np.any(tdir * np.diff(times) <= 0):
        raise SolverError("ode45: tspan must be strictly increasing or strictly decreasing", name="tspan",
                          value=times)
    neq = y.size
    if neq == 0:
        raise SolverError("ode45: y0 is empty", name="y0")
    finite_array(y, "y0", error=SolverError)
    if isinstance(quadrature, bool) or not isinstance(quadrature, (int, np.integer)) or not 0 <= quadrature < neq:
        raise SolverError(f"ode45: quadrature must be an integer in [0, {neq - 1}], got {quadrature!r}",
                          name="quadrature", value=quadrature)
    nctl = neq - int(quadrature)
    reltol = _positive("rtol", rtol)
    eps = np.finfo(float).eps
    if reltol < 100 * eps:
        reltol = 100 * eps
        warnings.warn(f"ode45: RelTol has been increased to {reltol:g}", TwoLinkWarning, stacklevel=3)
    try:
        atol_arr = np.asarray(atol, dtype=float).ravel()
    except (TypeError, ValueError) as err:
        raise SolverError(f"ode45: atol must be a positive number or one per component, got {atol!r}",
                          name="atol", value=atol) from err
    if atol_arr.size not in (1, nctl) or not np.all(np.isfinite(atol_arr)) or np.any(atol_arr <= 0):
        raise SolverError(f"ode45: atol must be positive and finite, a scalar or {nctl} values, got {atol!r}",
                          name="atol", value=atol)
    if norm_control and atol_arr.size != 1:
        raise SolverError("ode45: norm_control needs a scalar atol", name="atol", value=atol)
    if isinstance(refine, bool) or not isinstance(refine, (int, np.integer)) or refine < 1:
        raise SolverError(f"ode45: refine must be an integer >= 1, got {refine!r}", name="refine", value=refine)
    span = abs(tfinal - t0)
    settings = Settings(
        tspan=times, t0=t0, tfinal=tfinal, tdir=tdir, neq=neq, nctl=nctl, rtol=reltol,
        threshold=atol_arr / reltol if atol_arr.size > 1 else float(atol_arr[0]) / reltol,
        refine=int(refine),
        hmax=min(span, 0.1 * span if max_step is None else abs(_positive("max_step", max_step))),
        htry=None if initial_step is None else abs(_positive("initial_step", initial_step)),
        htspan=abs(float(times[1]) - t0),
        norm_control=bool(norm_control),
    )
    return settings, y


def _initial_step(o: Settings, t: float, y: FloatArray, f0: FloatArray, normy: float) -> float:
    """|h| of the first step: from the initial slope, or the given InitialStep."""
    hmin = 16.0 * np.spacing(abs(t))
    if o.htry is not None:
        return min(o.hmax, max(hmin, o.htry))
    absh = min(o.hmax, o.htspan)
    c = slice(0, o.nctl)
    if o.norm_control:
        rh = (np.linalg.norm(f0[c]) / max(normy, o.threshold)) / (0.8 * o.rtol**POW)
    else:
        rh = np.max(np.abs(f0[c]) / np.maximum(np.abs(y[c]), o.threshold)) / (0.8 * o.rtol**POW)
    if absh * rh > 1.0:
        absh = 1.0 / rh
    return float(max(absh, hmin))


def _attempt(fun: OdeFunction, t: float, y: FloatArray, h: float, slopes: list[FloatArray],
             tfinal: float | None, neq: int) -> tuple[float, float, FloatArray]:
    """One Dormand-Prince attempt from ``(t, y)`` with step ``h``: fills ``slopes[1:]`` and
    returns ``(tnew, purified h, ynew)``; ``tfinal`` is given when the step ends there."""
    # The stages in MATLAB's own order of operations (ode45.m since R2017):
    # y_k = y + h .* (b_k1 .* f1 + b_k2 .* f2 + ...), summed left to right.
    for k, (node, weights) in enumerate(zip(A[:5], STAGE_WEIGHTS)):
        acc = weights[0] * slopes[0]
        for j in range(1, len(weights)):
            acc = acc + weights[j] * slopes[j]
        slopes[k + 1] = _evaluate(fun, t + h * node, y + h * acc, neq)
    tnew = t + h if tfinal is None else tfinal
    h = tnew - t  # purify h (before ynew, as ode45.m does)
    acc = SOLUTION_WEIGHTS[0][1] * slopes[0]
    for j, weight in SOLUTION_WEIGHTS[1:]:
        acc = acc + weight * slopes[j]
    ynew = y + h * acc
    slopes[6] = _evaluate(fun, tnew, ynew, neq)
    return tnew, h, ynew


def _error(o: Settings, absh: float, y: FloatArray, ynew: FloatArray, slopes: list[FloatArray],
           normy: float) -> tuple[float, float]:
    """The step's weighted error (compared with RelTol) and ``||ynew||`` (NormControl)."""
    fE = ERROR_WEIGHTS[0][1] * slopes[0]
    for j, weight in ERROR_WEIGHTS[1:]:
        fE = fE + weight * slopes[j]
    c = slice(0, o.nctl)
    fE = fE[c]
    if o.norm_control:
        normynew = float(np.linalg.norm(ynew[c]))
        return absh * float(np.linalg.norm(fE) / max(max(normy, normynew), o.threshold)), normynew
    scale = np.maximum(np.maximum(np.abs(y[c]), np.abs(ynew[c])), o.threshold)
    return absh * float(np.max(np.abs(fE) / scale)), 0.0


class _Output:
    """The rows ode45 returns: refined steps for a two-element tspan, else tspan's times."""

    def __init__(self, o: Settings, y0: FloatArray):
        self.o = o
        self.t: list[FloatArray] = [np.array([o.t0])]
        self.y: list[FloatArray] = [y0[:, None].copy()]
        self.t_steps: list[float] = [o.t0]
        self.h_steps: list[float] = []
        self.s_refine = np.arange(1, o.refine) / o.refine
        self.next = 1

    def add_step(self, t: float, y: FloatArray, tnew: float, ynew: FloatArray, h: float,
                 slopes: list[FloatArray]) -> None:
        o = self.o
        self.t_steps.append(tnew)
        self.h_steps.append(h)
        if o.tspan.size == 2:
            if o.refine > 1:
                tref = t + (tnew - t) * self.s_refine
                self.t.append(np.append(tref, tnew))
                self.y.append(np.hstack([ntrp45(tref, t, y, h, np.column_stack(slopes)), ynew[:, None]]))
            else:
                self.t.append(np.array([tnew]))
                self.y.append(ynew[:, None].copy())
            return
        times, cols = [], []
        while self.next < o.tspan.size:
            tn = float(o.tspan[self.next])
            if o.tdir * (tnew - tn) < 0:
                break
            times.append(tn)
            cols.append(ynew.copy() if tn == tnew else ntrp45([tn], t, y, h, np.column_stack(slopes))[:, 0])
            self.next += 1
        if times:
            self.t.append(np.array(times))
            self.y.append(np.column_stack(cols))

    def result(self, stats: ODE45Stats) -> ODE45Result:
        return ODE45Result(t=np.concatenate(self.t), y=np.hstack(self.y).T, stats=stats,
                           t_steps=np.array(self.t_steps), h_steps=np.array(self.h_steps))


__all__ = ["A", "B", "BI", "E", "ODE45Result", "ODE45Stats", "Settings", "ntrp45", "ode45", "odearguments"]
