"""SciPy's DOP853 for the free two-link arm, compiled: :class:`scipy.integrate.DOP853`
step for step (initial step, step-size control, error norm, dense output), on the
6-entry state of :func:`twolink_pin.simulation.motion.simulate` with the right-hand side of
:mod:`.two_link`.  ``simulate`` uses it for the two-link arm without an input torque.

The tableau is SciPy's own (:data:`twolink_pin.simulation.tableaus.DOP853`, the numbers of
Hairer's DOP853), passed to the kernel.  The sums run in a fixed order where NumPy
calls BLAS, so results equal SciPy's to rounding, not bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..tableaus import DOP853
from .two_link import DOP_FINISHED, DOP_NON_FINITE, DOP_TOO_SMALL_STEP, DOP_WORK_LIMIT, DOP853Settings, dop853_kernel

__all__ = ["DOP853Run", "dop853_two_link", "DOP_FINISHED", "DOP_NON_FINITE", "DOP_TOO_SMALL_STEP", "DOP_WORK_LIMIT"]


@dataclass(frozen=True)
class DOP853Run:
    """What :func:`dop853_two_link` returns.

    Attributes:
        samples: ``(taken, 6)`` states at the first ``taken`` sample times.
        nfev: Right-hand-side evaluations.
        status: A ``DOP_*`` code of :mod:`.two_link`.
        t_status: For a non-finite evaluation or the work limit, the time [s] of that
            evaluation; else the time reached.
        x_status: The state of that evaluation (6,).
        f_status: Its derivative (6,), for a non-finite one.
    """

    samples: np.ndarray
    nfev: int
    status: int
    t_status: float
    x_status: np.ndarray
    f_status: np.ndarray


def dop853_two_link(
    packed: np.ndarray,
    y0: np.ndarray,
    t_final: float,
    times: np.ndarray,
    *,
    rtol: float,
    atol: float,
    max_step: float = np.inf,
    first_step: float | None = None,
    max_nfev: int = 10**7,
) -> DOP853Run:
    """DOP853 on the two-link arm of ``packed`` (:func:`~.two_link.packed_parameters`)
    from the state ``y0 = [q1, q2, q1', q2', dissipated, work]`` over [0, ``t_final``] s.

    Arguments are taken as checked (by :func:`twolink_pin.simulation.motion.simulate`): ``rtol``
    at least SciPy's floor of 100 machine epsilons, ``times`` sorted within
    [0, t_final] [s], ``max_step`` > 0 [s], ``first_step`` in (0, t_final] [s] or
    ``None`` for SciPy's initial-step selection.
    """
    settings = DOP853Settings(t_bound=float(t_final), rtol=float(rtol), atol=float(atol), max_step=float(max_step),
                              first_step=-1.0 if first_step is None else float(first_step), max_nfev=int(max_nfev))
    samples, taken, nfev, status, t_status, x_status, f_status = dop853_kernel(
        np.asarray(packed, dtype=np.float64), np.asarray(y0, dtype=np.float64).copy(),
        np.ascontiguousarray(times, dtype=np.float64), settings, DOP853)
    return DOP853Run(samples=samples[:taken], nfev=int(nfev), status=int(status), t_status=float(t_status),
                     x_status=x_status, f_status=f_status)


def dop853_batch(
    packed: np.ndarray,
    x0: np.ndarray,
    t_final: float,
    times: np.ndarray,
    *,
    rtol: float,
    atol: float,
    max_step: float = np.inf,
    max_nfev: int = 10**7,
    threads: int = 1,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`dop853_two_link` for each motion of ``x0 (B, 6)`` on ``threads`` threads:
    ``(samples (S, B, 6), status (B,), t_stop (B,) [s], nfev (B,))``, NaN samples after a
    motion stopped."""
    from .batch import parallel_threads
    from .two_link import dop853_batch_parallel

    b_total = x0.shape[0]
    samples = np.full((times.size, b_total, 6), np.nan)
    status = np.zeros(b_total, dtype=np.int64)
    t_stop = np.zeros(b_total)
    nfev = np.zeros(b_total, dtype=np.int64)
    with parallel_threads(threads):
        settings = DOP853Settings(t_bound=float(t_final), rtol=float(rtol), atol=float(atol),
                                  max_step=float(max_step), first_step=-1.0, max_nfev=int(max_nfev))
        dop853_batch_parallel(np.asarray(packed, dtype=np.float64), np.ascontiguousarray(x0, dtype=np.float64),
                              np.ascontiguousarray(times, dtype=np.float64), settings, DOP853, samples, status,
                              t_stop, nfev)
    return samples, status, t_stop, nfev
