r"""A batch of motions with SciPy's DOP853, each motion with its own steps, every stage
one batched evaluation (Pinocchio's ``abaInParallel`` for any arm).

Each motion runs SciPy's :class:`scipy.integrate.DOP853` on the state of
:func:`twolink_pin.simulation.motion.simulate`, ``x = [q, v, dissipated, work]``: the same
initial step, step-size control (its own step, its own rejections), error norm and
dense output, so motion ``i`` takes the steps ``simulate`` takes from the same start
(tested).  The motions advance together: in each round every running motion attempts
one step, and each of the 12 stages of DOP853 is one call of the backend on the rows
still running; a motion that reaches ``t_final``, fails or blows up leaves the batch.
Samples come from each step's 7th-order dense output (3 more evaluations on the rows
with a sample in the step), or the step's end where a sample time falls on it.

The tableau is SciPy's own (:data:`twolink_pin.simulation.tableaus.DOP853`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from ...errors import StateError
from ...model.arm import Arm
from ...model.energy import Energy
from ..tableaus import DOP853, DOP853_STAGES
from .result import BatchTrajectory

_STAGES = DOP853_STAGES  # 12
_A, _B, _E3, _E5, _A_EXTRA, _C_EXTRA, _D = DOP853.a, DOP853.b, DOP853.e3, DOP853.e5, DOP853.a_extra, \
    DOP853.c_extra, DOP853.dense
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0  # SciPy's
_EXPONENT = -1.0 / 8.0  # -1 / (error estimator order 7 + 1)

#: Per-motion outcome codes of :func:`integrate_dop853`.
RUNNING, FINISHED, TOO_SMALL_STEP, NON_FINITE, WORK_LIMIT = 0, 1, 2, 3, 4


class _Accelerating(Protocol):
    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray | None = None) -> np.ndarray: ...


@dataclass(frozen=True)
class AdaptiveRun:
    """What :func:`integrate_dop853` returns (B motions, S sample times, state width n).

    Attributes:
        x: ``(S, B, n)`` sampled states ``[q, v, dissipated, work]``; NaN after a motion stopped.
        status: ``(B,)`` outcome codes (:data:`FINISHED`, :data:`TOO_SMALL_STEP`,
            :data:`NON_FINITE`, :data:`WORK_LIMIT`).
        t_stop: ``(B,)`` time [s] each motion reached.
        nfev: ``(B,)`` evaluations of each motion, as SciPy counts them.
        steps: ``(B,)`` accepted steps.
        rejected: ``(B,)`` rejected step attempts.
        rounds: Rounds of the batch loop (the batched evaluations are at most 15 per round).
        evaluations: Calls of the backend (batched evaluations), and rows evaluated in all.
    """

    x: np.ndarray
    status: np.ndarray
    t_stop: np.ndarray
    nfev: np.ndarray
    steps: np.ndarray
    rejected: np.ndarray
    rounds: int
    evaluations: tuple[int, int]


class _Rates:
    """``dx/dt`` of rows of the batch: the backend's acceleration plus the ledger's powers."""

    def __init__(self, engine: _Accelerating, nv: int, damping: np.ndarray, tau: np.ndarray | None) -> None:
        self.engine = engine
        self.nv = nv
        self.damping = np.asarray(damping, dtype=float)
        self.damped = bool(np.any(self.damping != 0.0))
        self.tau = tau
        self.calls = 0
        self.rows = 0

    def __call__(self, rows: np.ndarray, x: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write ``dx/dt`` of the states ``x (b, n)`` of motions ``rows`` into ``out``;
        return a ``(b,)`` mask of the rows whose acceleration is finite."""
        nv = self.nv
        q = np.ascontiguousarray(x[:, :nv])
        v = np.ascontiguousarray(x[:, nv : 2 * nv])
        tau = None if self.tau is None else self.tau[rows]
        self.calls += 1
        self.rows += rows.size
        with np.errstate(all="ignore"):
            a = self.engine.acceleration(q, v, tau)
            out[:, :nv] = v
            out[:, nv : 2 * nv] = a
            out[:, 2 * nv] = np.einsum("bj,bj->b", self.damping * v, v) if self.damped else 0.0
            out[:, 2 * nv + 1] = 0.0 if tau is None else np.einsum("bj,bj->b", tau, v)
        return np.isfinite(a.sum(axis=1))


def _rms(x: np.ndarray) -> np.ndarray:
    """SciPy's ``norm``, row by row: ``||x|| / sqrt(n)``."""
    return np.linalg.norm(x, axis=1) / np.sqrt(x.shape[1])


def _initial_steps(rates: _Rates, rows: np.ndarray, y: np.ndarray, f: np.ndarray, t_bound: float,
                   max_step: float, rtol: float, atol: float) -> tuple[np.ndarray, np.ndarray]:
    """SciPy's ``select_initial_step`` (order 7) for each row; ``(h_abs, finite)``."""
    scale = atol + np.abs(y) * rtol
    d0 = _rms(y / scale)
    d1 = _rms(f / scale)
    h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / np.where(d1 == 0, 1.0, d1))
    h0 = np.minimum(h0, t_bound)
    y1 = y + h0[:, None] * f
    f1 = np.empty_like(y)
    ok = rates(rows, y1, f1)
    d2 = _rms((f1 - f) / scale) / h0
    small = (d1 <= 1e-15) & (d2 <= 1e-15)
    with np.errstate(divide="ignore"):
        h1 = np.where(small, np.maximum(1e-6, h0 * 1e-3), (0.01 / np.maximum(d1, d2)) ** (1.0 / 8.0))
    return np.minimum.reduce([100 * h0, h1, np.full_like(h0, t_bound), np.full_like(h0, max_step)]), ok


class AdaptiveSettings(NamedTuple):
    """The run of :func:`integrate_dop853`: end time [s] (> 0), relative tolerance (at least
    SciPy's floor of 100 machine epsilons), absolute tolerance, largest step [s], and the
    evaluations after which a motion stops (:data:`WORK_LIMIT`)."""

    t_final: float
    rtol: float
    atol: float
    max_step: float = math.inf
    max_nfev: int = 10**7


def integrate_dop853(
    engine: _Accelerating,
    nv: int,
    damping: np.ndarray,
    x0: np.ndarray,
    times: np.ndarray,
    settings: AdaptiveSettings,
    *,
    tau: np.ndarray | None = None,
) -> AdaptiveRun:
    """DOP853 per motion from the states ``x0 (B, 2 nv + 2)`` over [0, ``t_final``] s.

    Args:
        engine: ``acceleration(q, v, tau) -> (b, nv)`` [rad/s^2], springs and damping included.
        nv: Joints.
        damping: ``(nv,)`` [N m s/rad], for the dissipated-energy ledger.
        x0: Initial states ``[q, v, dissipated, work]``.
        times: Sorted sample times [s] in [0, ``settings.t_final``].
        settings: End time, tolerances, largest step and evaluation limit.
        tau: ``(B, nv)`` constant input torques [N m], or ``None``.
    """
    with np.errstate(all="ignore"):  # a motion that blows up is reported in its status
        return _integrate(engine, nv, damping, x0, times, settings, tau)


def _integrate(engine: _Accelerating, nv: int, damping: np.ndarray, x0: np.ndarray, times: np.ndarray,
               settings: AdaptiveSettings, tau: np.ndarray | None) -> AdaptiveRun:
    t_final, rtol, atol, max_step, max_nfev = settings
    b_total, n = x0.shape
    rates = _Rates(engine, nv, damping, tau)
    out = np.full((times.size, b_total, n), np.nan)
    status = np.zeros(b_total, dtype=np.int8)
    t = np.zeros(b_total)
    y = np.array(x0, dtype=float)
    f = np.empty_like(y)
    everyone = np.arange(b_total)
    ok = rates(everyone, y, f)
    nfev = np.ones(b_total, dtype=np.int64)
    status[~ok] = NON_FINITE
    next_sample = np.zeros(b_total, dtype=np.int64)
    if times.size and times[0] == 0.0:
        out[0] = y
        next_sample[:] = 1
    h_abs, ok = _initial_steps(rates, everyone, y, f, t_final, max_step, rtol, atol)
    nfev += 1
    status[(~ok) & (status == RUNNING)] = NON_FINITE
    steps = np.zeros(b_total, dtype=np.int64)
    rejected_count = np.zeros(b_total, dtype=np.int64)
    retrying = np.zeros(b_total, dtype=bool)  # within a step: an attempt was rejected
    k = np.empty((b_total, n, _STAGES + 4))  # stages last: each combination is one matrix-vector product
    rounds = 0
    while True:
        rows = np.flatnonzero(status == RUNNING)
        if rows.size == 0:
            break
        rounds += 1
        tr, yr, fr = t[rows], y[rows], f[rows]
        min_step = 10.0 * np.abs(np.nextafter(tr, np.inf) - tr)
        fresh = ~retrying[rows]  # a new step starts with SciPy's clamp to [min_step, max_step]
        hr = h_abs[rows]
        hr = np.where(fresh & (hr > max_step), max_step, np.where(fresh & (hr < min_step), min_step, hr))
        tiny = hr < min_step
        if np.any(tiny):
            status[rows[tiny]] = TOO_SMALL_STEP
            keep = ~tiny
            rows, tr, yr, fr, hr, min_step = rows[keep], tr[keep], yr[keep], fr[keep], hr[keep], min_step[keep]
            if rows.size == 0:
                continue
        over = nfev[rows] + _STAGES > max_nfev
        if np.any(over):
            status[rows[over]] = WORK_LIMIT
            keep = ~over
            rows, tr, yr, fr, hr = rows[keep], tr[keep], yr[keep], fr[keep], hr[keep]
            if rows.size == 0:
                continue
        t_new = tr + hr
        t_new = np.where(t_new - t_final > 0, t_final, t_new)
        h = t_new - tr
        hr = np.abs(h)
        kr = k[: rows.size]
        kr[:, :, 0] = fr
        finite = np.ones(rows.size, dtype=bool)
        stage = np.empty_like(fr)
        for s in range(1, _STAGES):
            dy = (kr[:, :, :s] @ _A[s, :s]) * h[:, None]
            finite &= rates(rows, yr + dy, stage)
            kr[:, :, s] = stage
        y_new = yr + h[:, None] * (kr[:, :, :_STAGES] @ _B)
        finite &= rates(rows, y_new, stage)
        kr[:, :, _STAGES] = stage
        nfev[rows] += _STAGES
        scale = atol + np.maximum(np.abs(yr), np.abs(y_new)) * rtol
        err5 = (kr[:, :, : _STAGES + 1] @ _E5) / scale
        err3 = (kr[:, :, : _STAGES + 1] @ _E3) / scale
        e5 = np.linalg.norm(err5, axis=1) ** 2
        e3 = np.linalg.norm(err3, axis=1) ** 2
        zero = (e5 == 0) & (e3 == 0)
        with np.errstate(all="ignore"):
            error_norm = np.where(zero, 0.0, hr * e5 / np.sqrt((e5 + 0.01 * e3) * n))
            growth = SAFETY * error_norm ** _EXPONENT
        if not np.all(finite):
            status[rows[~finite]] = NON_FINITE
            t[rows[~finite]] = tr[~finite]
        accept = finite & (error_norm < 1)
        reject = finite & ~accept
        factor = np.where(zero, MAX_FACTOR, np.minimum(MAX_FACTOR, growth))
        factor = np.where(retrying[rows], np.minimum(1.0, factor), factor)
        h_abs[rows] = np.where(accept, hr * factor, hr * np.maximum(MIN_FACTOR, growth))
        retrying[rows[reject]] = True
        rejected_count[rows[reject]] += 1
        if not np.any(accept):
            continue
        good = rows[accept]
        retrying[good] = False
        steps[good] += 1
        t_old, y_old, f_old, h_good = tr[accept], yr[accept], fr[accept], h[accept]
        y_good, f_good = y_new[accept], kr[accept, :, _STAGES]
        t[good], y[good], f[good] = t_new[accept], y_good, f_good
        _sample(rates, good, kr[accept], _Step(t_old, y_old, f_old, h_good, t_new[accept], y_good, f_good), times,
                next_sample, out, nfev, status)
        status[good[(t[good] == t_final) & (status[good] == RUNNING)]] = FINISHED
    return AdaptiveRun(x=out, status=status, t_stop=t, nfev=nfev, steps=steps, rejected=rejected_count,
                       rounds=rounds, evaluations=(rates.calls, rates.rows))


class _Step(NamedTuple):
    """The steps just accepted, one row a motion: start time [s], state and rate, step [s],
    end time [s], state and rate."""

    t_old: np.ndarray
    y_old: np.ndarray
    f_old: np.ndarray
    h: np.ndarray
    t_new: np.ndarray
    y_new: np.ndarray
    f_new: np.ndarray


def _sample(rates: _Rates, rows: np.ndarray, k: np.ndarray, step: _Step, times: np.ndarray,
            next_sample: np.ndarray, out: np.ndarray, nfev: np.ndarray, status: np.ndarray) -> None:
    """The samples that fall in the steps just taken by ``rows``: the step's end where a
    time is on it, else SciPy's DOP853 dense output (3 more stages, as SciPy builds it)."""
    t_old, y_old, f_old, h, t_new, y_new, f_new = step
    due = next_sample[rows] < times.size
    due[due] = times[next_sample[rows[due]]] <= t_new[due]
    if not np.any(due):
        return
    sel = np.flatnonzero(due)
    rows_d, kd = rows[sel], k[sel]
    h_d = h[sel]
    finite = np.ones(sel.size, dtype=bool)
    stage = np.empty((sel.size, kd.shape[1]))
    for s, (a, _c) in enumerate(zip(_A_EXTRA, _C_EXTRA), start=_STAGES + 1):
        dy = (kd[:, :, :s] @ a[:s]) * h_d[:, None]
        finite &= rates(rows_d, y_old[sel] + dy, stage)
        kd[:, :, s] = stage
    nfev[rows_d] += 3
    if not np.all(finite):  # SciPy would stop in dense_output: the motion ends here
        status[rows_d[~finite]] = NON_FINITE
    delta = y_new[sel] - y_old[sel]
    big_f = np.empty((7, sel.size, y_old.shape[1]))
    big_f[0] = delta
    big_f[1] = h_d[:, None] * f_old[sel] - delta
    big_f[2] = 2 * delta - h_d[:, None] * (f_new[sel] + f_old[sel])
    big_f[3:] = h_d[None, :, None] * np.moveaxis(kd @ _D.T, 2, 0)
    while True:
        j = next_sample[rows_d]
        pending = (j < times.size) & finite
        pending[pending] = times[j[pending]] <= t_new[sel][pending]
        if not np.any(pending):
            break
        p = np.flatnonzero(pending)
        tj = times[j[p]]
        at_end = tj == t_new[sel][p]
        x = ((tj - t_old[sel][p]) / h_d[p])[:, None]
        value = np.zeros((p.size, y_old.shape[1]))
        for i, fi in enumerate(big_f[::-1, p]):
            value += fi
            value *= x if i % 2 == 0 else 1 - x
        value += y_old[sel][p]
        value[at_end] = y_new[sel][p][at_end]
        out[j[p], rows_d[p]] = value
        next_sample[rows_d[p]] += 1


def status_names(status: np.ndarray) -> list[str]:
    """The outcome codes of :func:`integrate_dop853` as words."""
    names = {RUNNING: "running", FINISHED: "finished", TOO_SMALL_STEP: "step size too small",
             NON_FINITE: "non-finite", WORK_LIMIT: "work limit (max_nfev)"}
    return [names[int(s)] for s in status]


#: The adaptive methods of :func:`~twolink_pin.simulation.batch.simulate_batch`.
ADAPTIVE_METHODS = ("dop853",)


def simulate_adaptive(
    arm: Arm,
    q_all: np.ndarray,
    v_all: np.ndarray,
    torque: np.ndarray | None,
    samples: int,
    settings: AdaptiveSettings,
    *,
    backend: str,
    threads: int | None,
) -> BatchTrajectory:
    """:func:`~twolink_pin.simulation.batch.simulate_batch` with ``method="dop853"`` (arguments checked there)."""
    from .backends import CompiledBackend, make_backend

    t_final, rtol, atol, max_step, max_nfev = settings
    b_total, nv = q_all.shape
    if backend == "auto":
        backend = "pinocchio" if not arm.is_planar_two_link else "compiled" if torque is None else "closed-form"
    if backend == "compiled" and torque is not None:
        raise StateError("backend 'compiled' cannot run this batch: method 'dop853' with an input torque "
                         "(use backend='closed-form' or 'pinocchio')", name="backend", value="compiled")
    engine = make_backend(arm, backend, threads, method="rk4", batch_size=b_total)
    times = np.linspace(0.0, t_final, samples)
    x0 = np.zeros((b_total, 2 * nv + 2))
    x0[:, :nv], x0[:, nv : 2 * nv] = q_all, v_all
    if isinstance(engine, CompiledBackend):
        from ..compiled.dop853 import dop853_batch

        x, code, _t_stop, nfev = dop853_batch(engine.packed, x0, t_final, times, rtol=rtol, atol=atol,
                                              max_step=max_step, max_nfev=max_nfev, threads=engine.threads)
        status = code + 1  # the kernel's codes start at FINISHED
        steps = None
    else:
        run = integrate_dop853(engine, nv, arm.damping, x0, times, settings, tau=torque)
        x, status, nfev, steps = run.x, run.status, run.nfev, run.steps
    q, v = x[:, :, :nv], x[:, :, nv : 2 * nv]
    finite = (status == FINISHED) & np.all(np.isfinite(x[-1]), axis=1)
    energies = [np.full((samples, b_total), np.nan) for _ in range(4)]
    with np.errstate(all="ignore"):
        for s in range(samples):
            ok = np.all(np.isfinite(x[s]), axis=1)
            if np.any(ok):
                e = engine.energy(np.ascontiguousarray(q[s][ok]), np.ascontiguousarray(v[s][ok]))
                for out, value in zip(energies, e):
                    out[s, ok] = value
    return BatchTrajectory(
        t=times, q=np.ascontiguousarray(q), v=np.ascontiguousarray(v), energy=Energy(*energies),
        dissipated=np.ascontiguousarray(x[:, :, 2 * nv]), work=np.ascontiguousarray(x[:, :, 2 * nv + 1]),
        finite=finite, joint_names=arm.joint_names, method="dop853", order=8, dt=math.nan,
        steps=int(np.max(steps)) if steps is not None and steps.size else 0, backend=engine.name,
        threads=engine.threads, chunk_size=b_total, source=arm.source, nfev=nfev,
        status=tuple(status_names(status)), rtol=rtol, atol=atol,
    )
