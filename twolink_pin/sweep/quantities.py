r"""What a study keeps of each motion, and the step observer that measures it.

===================  =====================  ===================================================
keep                 stored arrays          meaning
===================  =====================  ===================================================
``final_state``      ``final_q`` (..., nv)  q(t_final) [rad]
                     ``final_v`` (..., nv)  q'(t_final) [rad/s]
``flip_time``        ``flip_time`` (..., 2) first time [s] link i points straight up while
                                            passing over the top; NaN if it never does
``peak_velocity``    ``peak_velocity``      max over the integration steps of \|q_i'\| [rad/s]
                     (..., nv)
``energy_drift``     ``energy_drift`` (...) max over the sample times of \|E(t) - E(0)\| [J]
===================  =====================  ===================================================

A link *flips* when its absolute angle from the horizontal,

.. math::

    \theta_1 = q_1, \qquad \theta_2 = q_1 + q_2,

crosses :math:`\pi/2 + 2\pi n` for some integer n (straight up, going over the top).
Between two integration steps the crossing is found by linear interpolation of
:math:`\theta` in time, so the flip time is known to the step's accuracy, O(dt^2) for a
smooth motion.  Touching the top and falling back is not a flip.  Without damping or
input torque the energy is conserved and ``energy_drift`` measures the integrator's
error; with damping it also holds the energy dissipated.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError

UP = 0.5 * math.pi  # [rad], the absolute angle of a link pointing straight up
TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class StoredArray:
    """One array a kept quantity writes: its name, trailing dimension, unit and meaning."""

    name: str
    trailing: str | None  # name of the per-joint/per-link trailing dimension, None for a scalar
    unit: str
    description: str


#: The quantities a study can keep, and the arrays each one writes.
QUANTITIES: dict[str, tuple[StoredArray, ...]] = {
    "final_state": (
        StoredArray("final_q", "joint", "rad", "joint angles at t_final"),
        StoredArray("final_v", "joint", "rad/s", "joint velocities at t_final"),
    ),
    "flip_time": (
        StoredArray("flip_time", "link", "s",
                    "first time the link passes over the top (absolute angle crosses pi/2 + 2 pi n); NaN: never"),
    ),
    "peak_velocity": (
        StoredArray("peak_velocity", "joint", "rad/s", "max |joint velocity| over the integration steps"),
    ),
    "energy_drift": (
        StoredArray("energy_drift", None, "J", "max |E(t) - E(0)| over the sample times"),
    ),
}


def check_keep(keep: Sequence[str]) -> tuple[str, ...]:
    """The kept quantities, validated and without repeats, in the order given."""
    out: list[str] = []
    for name in keep:
        if name not in QUANTITIES:
            raise ParameterError(
                f"--keep {name!r}: unknown quantity; expected some of {', '.join(QUANTITIES)}", name="keep", value=name
            )
        if name not in out:
            out.append(name)
    if not out:
        raise ParameterError(f"keep at least one quantity of {', '.join(QUANTITIES)}", name="keep")
    return tuple(out)


def stored_arrays(keep: Sequence[str]) -> tuple[StoredArray, ...]:
    """Every array the kept quantities write."""
    return tuple(a for name in keep for a in QUANTITIES[name])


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
    the initial state and every step.
    """

    def __init__(self, q0: np.ndarray, v0: np.ndarray, *, flips: bool = True, peaks: bool = True) -> None:
        q0 = np.asarray(q0, dtype=float)
        v0 = np.asarray(v0, dtype=float)
        self._flips = flips
        self._peaks = peaks
        self._prev_t = np.zeros(q0.shape[0])
        self._prev_theta = absolute_angles(q0)
        self._prev_level = _level(self._prev_theta)
        self.flip_time = np.full(q0.shape, np.nan)
        self.peak_velocity = np.abs(v0)

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray, rows: slice) -> None:
        """Record one step: the state at time ``t`` [s] of batch rows ``rows``."""
        if self._peaks:
            self.peak_velocity[rows] = np.maximum(self.peak_velocity[rows], np.abs(v))
        if not self._flips:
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


def energy_drift(energies: np.ndarray) -> np.ndarray:
    """``max_s |E(t_s) - E(t_0)|`` [J] per motion from total energies ``(S, B)``."""
    energies = np.asarray(energies, dtype=float)
    return np.max(np.abs(energies - energies[0]), axis=0)
