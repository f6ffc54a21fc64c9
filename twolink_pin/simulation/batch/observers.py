r"""The step observer of :func:`~twolink_pin.simulation.batch.simulate_batch` that the sweeps use:
the first flip time of each link and the peak joint velocities.

A link *flips* when its absolute angle from the horizontal,

.. math::

    \theta_1 = q_1, \qquad \theta_2 = q_1 + q_2,

crosses :math:`\pi/2 + 2\pi n` for some integer n (straight up, going over the top).
Between two integration steps the crossing is found by linear interpolation of
:math:`\theta` in time, so the flip time is known to the step's accuracy, O(dt^2) for a
smooth motion.  Touching the top and falling back is not a flip.

:class:`StepObserver` is the readable NumPy form, called after every step; the compiled
backend does the same arithmetic inside its loop (``twolink_pin.simulation.compiled.two_link``)
when it is given a :class:`StepObserver` sized to the batch.
"""

from __future__ import annotations

import math

import numpy as np

UP = 0.5 * math.pi  # [rad], the absolute angle of a link pointing straight up
TWO_PI = 2.0 * math.pi


def absolute_angles(q: np.ndarray) -> np.ndarray:
    """Absolute angle of each link of a planar chain from the horizontal [rad]:
    ``theta_i = q_1 + ... + q_i``; ``q`` is ``(b, nv)``."""
    return np.cumsum(q, axis=-1)


class StepObserver:
    """The ``observe`` callback of :func:`twolink_pin.simulate_batch` that records the
    first flip time of each link and the peak velocities.

    Args:
        q0: Initial angles ``(B, nv)`` [rad] of the whole batch.
        v0: Initial velocities ``(B, nv)`` [rad/s].
        flips: Whether to detect flips (the arm must be a planar chain).
        peaks: Whether to track the peak velocities.

    After the run, :attr:`flip_time` ``(B, nv)`` [s] holds NaN where a link never
    flipped, and :attr:`peak_velocity` ``(B, nv)`` [rad/s] the max of ``|v|`` over
    the initial state and every step; :attr:`flips` and :attr:`peaks` keep the two
    switches.
    """

    def __init__(self, q0: np.ndarray, v0: np.ndarray, *, flips: bool = True, peaks: bool = True) -> None:
        q0 = np.asarray(q0, dtype=float)
        v0 = np.asarray(v0, dtype=float)
        self.flips = flips
        self.peaks = peaks
        self._prev_t = np.zeros(q0.shape[0])
        self._prev_theta = absolute_angles(q0)
        self._prev_level = _level(self._prev_theta)
        self.flip_time = np.full(q0.shape, np.nan)
        self.peak_velocity = np.abs(v0)

    def fits(self, b: int, nv: int) -> bool:
        """True when the observer holds exactly ``b`` motions of ``nv`` joints and is
        the plain :class:`StepObserver` (a subclass may observe something else), so a
        compiled loop may do its work for a whole batch of ``b`` motions."""
        return type(self).__call__ is StepObserver.__call__ and self.flip_time.shape == (b, nv) == \
            self.peak_velocity.shape

    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The observer's own arrays, which :meth:`__call__` updates and a compiled loop
        reads and writes back in their place: ``(prev_t (B,), prev_theta, prev_level,
        flip_time, peak_velocity)``, each ``(B, nv)`` but the first."""
        return self._prev_t, self._prev_theta, self._prev_level, self.flip_time, self.peak_velocity

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray, rows: slice) -> None:
        """Record one step: the state at time ``t`` [s] of batch rows ``rows``."""
        if self.peaks:
            self.peak_velocity[rows] = np.maximum(self.peak_velocity[rows], np.abs(v))
        if not self.flips:
            return
        theta = absolute_angles(q)
        level = _level(theta)
        crossed = level != self._prev_level[rows]
        if crossed.any():
            crossed &= np.isnan(self.flip_time[rows])
            prev = self._prev_theta[rows]
            prev_t = self._prev_t[rows]
            # the first level crossed: the one above prev going up, at or below it going down
            n_prev = self._prev_level[rows]
            top = UP + TWO_PI * np.where(theta > prev, n_prev + 1.0, n_prev)
            with np.errstate(divide="ignore", invalid="ignore"):  # rows that did not cross
                fraction = (top - prev) / (theta - prev)
            times = prev_t[:, None] + fraction * (t - prev_t)[:, None]
            block = self.flip_time[rows]
            block[crossed] = times[crossed]
            self.flip_time[rows] = block
        self._prev_level[rows] = level
        self._prev_theta[rows] = theta
        self._prev_t[rows] = t


def _level(theta: np.ndarray) -> np.ndarray:
    """``floor((theta - pi/2) / (2 pi))``: which turn a link is in; it changes exactly
    when the link passes straight up."""
    return np.floor((theta - UP) / TWO_PI)
