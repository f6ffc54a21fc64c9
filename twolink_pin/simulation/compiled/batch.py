"""Batches of two-link motions on the compiled kernels: the Python side of
:func:`~.two_link.integrate_batch_parallel` and :func:`~.two_link.accelerations`.

:func:`integrate` runs every motion's whole fixed-step integration inside one kernel
call (the methods of :mod:`twolink_pin.simulation.batch.integrators`, stage for stage), with the
samples, energies, damping and torque ledgers and the flip and peak observers of
:class:`twolink_pin.simulation.batch.observers.StepObserver` computed in the same loop.  No Python
runs per step.  :func:`twolink_pin.simulate_batch` calls it for ``backend="compiled"``
(and ``"auto"`` on the planar two-link arm).
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Iterator
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import ArrayLike

from ...errors import StateError
from ...model.planar import INDEX, PlanarTwoLink
from .two_link import (
    BATCH_METHODS,
    N_PACKED,
    OBSERVER_COLUMNS,
    OBSERVER_LAYOUT,
    accelerations,
    energy_rows,
    integrate_batch,
    integrate_batch_parallel,
    lane_weights,
)

__all__ = ["BATCH_METHODS", "BatchSamples", "batch_accelerations", "batch_energies", "integrate", "max_threads",
           "pack_observer", "unpack_observer", "warm_up"]

#: One parallel kernel at a time: every launch already takes the threads it is given, and
#: not every numba threading layer takes launches from two Python threads at once.
_PARALLEL = threading.Lock()


@contextlib.contextmanager
def parallel_threads(threads: int) -> Iterator[None]:
    """Inside: this process's one parallel kernel launch (:data:`_PARALLEL`), on ``threads``
    threads (at most :func:`max_threads`); numba's thread count is restored after."""
    with _PARALLEL:
        previous = numba.get_num_threads()
        numba.set_num_threads(max(1, min(int(threads), max_threads())))
        try:
            yield
        finally:
            numba.set_num_threads(previous)


def max_threads() -> int:
    """Threads a parallel kernel may use (numba's ``NUMBA_NUM_THREADS``)."""
    return int(getattr(numba.config, "NUMBA_NUM_THREADS"))  # set at import from the environment, untyped


def _float_rows(x: ArrayLike, name: str, rows: int | None = None) -> np.ndarray:
    arr = np.ascontiguousarray(x, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2 or (rows is not None and arr.shape[0] != rows):
        want = "(B, 2)" if rows is None else f"({rows}, 2)"
        raise StateError(f"{name} must have shape {want}, got {arr.shape}", name=name, value=arr.shape)
    return arr


def _packed(packed: ArrayLike) -> np.ndarray:
    c = np.ascontiguousarray(packed, dtype=np.float64)
    if c.shape != (N_PACKED,):
        raise StateError(f"packed constants must have shape ({N_PACKED},) (PlanarTwoLink.packed), got {c.shape}",
                         name="packed", value=c.shape)
    return c


def _torque(tau: ArrayLike | None, rows: int) -> np.ndarray:
    return np.zeros((0, 2)) if tau is None else _float_rows(tau, "tau", rows)


def batch_accelerations(packed: ArrayLike, q: ArrayLike, v: ArrayLike, tau: ArrayLike | None = None) -> np.ndarray:
    """Joint accelerations [rad/s^2], ``(b, 2)``, of the states ``q`` [rad], ``v`` [rad/s]
    ``(b, 2)`` under the torques ``tau`` [N m] ``(b, 2)`` (or none), for the arm of
    ``packed`` (:func:`~.two_link.packed_parameters`)."""
    q = _float_rows(q, "q")
    v = _float_rows(v, "v", q.shape[0])
    out = np.empty_like(q)
    accelerations(_packed(packed), q, v, _torque(tau, q.shape[0]), out)
    return out


def batch_energies(packed: ArrayLike, q: ArrayLike, v: ArrayLike) -> np.ndarray:
    """Kinetic, gravity, spring and total energy [J], ``(4, b)``, of the states ``q, v (b, 2)``
    of the arm of ``packed``."""
    q = _float_rows(q, "q")
    v = _float_rows(v, "v", q.shape[0])
    out = np.empty((4, q.shape[0]))
    energy_rows(_packed(packed), q, v, out)
    return out


def pack_observer(prev_t: np.ndarray, prev_theta: np.ndarray, prev_level: np.ndarray, flip_time: np.ndarray,
                  peak_velocity: np.ndarray) -> np.ndarray:
    """The state of :class:`~twolink_pin.simulation.batch.observers.StepObserver` (``prev_t (B,)``,
    the others ``(B, 2)``) as the kernel's ``(B, 9)`` observer rows (``OBSERVER_LAYOUT``)."""
    rows = np.empty((prev_t.shape[0], OBSERVER_COLUMNS))
    rows[:, OBSERVER_LAYOUT["prev_t"]] = prev_t
    for name, arr in (("prev_theta", prev_theta), ("prev_level", prev_level), ("flip_time", flip_time),
                      ("peak_velocity", peak_velocity)):
        rows[:, OBSERVER_LAYOUT[name]:OBSERVER_LAYOUT[name] + 2] = arr
    return rows


def unpack_observer(rows: np.ndarray, prev_t: np.ndarray, prev_theta: np.ndarray, prev_level: np.ndarray,
                    flip_time: np.ndarray, peak_velocity: np.ndarray) -> None:
    """Write the kernel's observer rows back into the step observer's arrays, in place."""
    prev_t[...] = rows[:, OBSERVER_LAYOUT["prev_t"]]
    for name, arr in (("prev_theta", prev_theta), ("prev_level", prev_level), ("flip_time", flip_time),
                      ("peak_velocity", peak_velocity)):
        arr[...] = rows[:, OBSERVER_LAYOUT[name]:OBSERVER_LAYOUT[name] + 2]


class BatchSamples(NamedTuple):
    """The output of :func:`integrate` (S samples, B motions): ``q, v (S, B, 2)``;
    ``energy (4, S, B)`` kinetic, gravity, spring and total [J]; ``dissipated, work
    (S, B)`` [J] (zeros without damping, without torque); ``finite (B,)``."""

    q: np.ndarray
    v: np.ndarray
    energy: np.ndarray
    dissipated: np.ndarray
    work: np.ndarray
    finite: np.ndarray


def integrate(
    packed: ArrayLike,
    q0: ArrayLike,
    v0: ArrayLike,
    *,
    method: str,
    steps: int,
    stride: int,
    t_final: float,
    tau: ArrayLike | None = None,
    observer: np.ndarray | None = None,
    flips: bool = False,
    peaks: bool = False,
    threads: int = 1,
    rows: int | None = None,
    done: Callable[[int], object] | None = None,
) -> BatchSamples:
    """Integrate ``B`` motions of the arm of ``packed`` from ``(q0, v0)`` ``(B, 2)``
    over ``steps`` fixed steps of ``t_final / steps`` [s], sampled every ``stride`` steps.

    Args:
        packed: :func:`~.two_link.packed_parameters` of the arm (gravity, springs, damping).
        method: A name of :data:`BATCH_METHODS`.
        tau: Input torque [N m] held constant over each motion, ``(B, 2)``, or ``None``.
        observer: The flip and peak observer's state (:func:`pack_observer`), updated
            in place as the step observer would be, or ``None``.
        flips, peaks: Which of the observer's parts to run.
        threads: Threads of the parallel kernel (1: the serial kernel, no thread pool).
        rows: Motions per kernel call (default: all); ``done(rows_done)`` is called after each.

    The dissipated energy is written when the arm has damping (``d1``, ``d2``), the
    work when ``tau`` is given (else those rows stay zeros never touched);
    ``S = steps / stride + 1``.
    """
    if method not in BATCH_METHODS:
        raise StateError(f"unknown method {method!r}; expected one of {', '.join(BATCH_METHODS)}",
                         name="method", value=method)
    c = _packed(packed)
    q0 = _float_rows(q0, "q0")
    b = q0.shape[0]
    v0 = _float_rows(v0, "v0", b)
    torque = _torque(tau, b)
    samples = steps // stride + 1
    dissipating = bool(c[INDEX["d1"]] != 0.0 or c[INDEX["d2"]] != 0.0)
    q = np.empty((samples, b, 2))
    v = np.empty((samples, b, 2))
    energy = np.empty((4, samples, b))
    ledgers = np.zeros((2, samples, b))
    finite = np.ones(b, dtype=np.bool_)
    if observer is None:
        observer, flips, peaks = np.zeros((0, OBSERVER_COLUMNS)), False, False
    elif observer.shape != (b, OBSERVER_COLUMNS) or observer.dtype != np.float64 or not observer.flags.c_contiguous:
        raise StateError(f"observer must be a C-ordered float64 array of shape ({b}, {OBSERVER_COLUMNS}) "
                         "(pack_observer)", name="observer", value=observer.shape)
    weights = lane_weights(method, float(t_final) / int(steps))
    run = (int(steps), int(stride), float(t_final), dissipating, bool(flips), bool(peaks))
    out = (q, v, energy, ledgers, finite)
    kernel = integrate_batch_parallel if threads > 1 and b > 1 else integrate_batch
    rows = b if rows is None else max(1, int(rows))
    with parallel_threads(threads) if kernel is integrate_batch_parallel else contextlib.nullcontext():
        for start in range(0, b, rows):
            stop = min(b, start + rows)
            kernel(start, stop, c, weights, run, q0, v0, torque, observer, out)
            if done is not None:
                done(stop - start)
    return BatchSamples(q, v, energy, ledgers[0], ledgers[1], finite)


def warm_up(threads: int = 1) -> None:
    """Load (or on a machine's first run, compile) the kernel that ``threads`` threads
    use, with a motion of one step: a Dask worker calls it before the timing starts."""
    c = PlanarTwoLink(m11_0=2.0, a=0.0, b=1.0, delta=0.0, s=1.0, g1=0.0, phi1=0.0, g2=0.0, phi2=0.0, V0=0.0,
                      k1=0.0, k2=0.0, r1=0.0, r2=0.0, d1=0.0, d2=0.0).packed()  # a regular mass matrix
    state = np.zeros((2, 2))
    integrate(c, state, state, method="rk4", steps=1, stride=1, t_final=1e-3, threads=threads)
