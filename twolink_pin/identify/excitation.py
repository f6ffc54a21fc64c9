r"""Excitation motions: a periodic sum of sinusoids per joint, within the joint limits,
chosen to make the identification well conditioned.

.. math::

    q_j(t) = c_j + \sum_{l=1}^{H} a_{jl} \sin(l \omega_0 t) + b_{jl} \cos(l \omega_0 t),
    \qquad \omega_0 = 2\pi f_0

(Swevers et al., IEEE Trans. Robotics and Automation 13(5), 1997, use the same finite
Fourier series.)  The coefficients minimise the condition number of the column-scaled
base regressor (spring, damping and, when asked for, friction columns included) over
the motion, by Nelder-Mead from a few seeded random starts; after each trial the
amplitudes are scaled down where needed so that every joint stays within
``c_j +- amplitude_j`` and under its velocity limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike

from ..checks import FloatArray, integer, positive
from ..model.arm import Arm
from .base_parameters import base_parameters
from .recording import Recording
from .regressor import regressor, standard_parameters

#: Default largest excursion from the centre [rad] where the joint limits allow it.
DEFAULT_AMPLITUDE = 1.0
#: Share of a joint's half-range an excursion may use.
LIMIT_MARGIN = 0.9
#: Samples of the motion at which the condition number is evaluated while optimising.
OPTIMISATION_SAMPLES = 120


@dataclass(frozen=True)
class Excitation:
    """An excitation motion. N samples, nv joints, H harmonics.

    Attributes:
        t: Times [s], ``(N,)``.
        q: Angles [rad], ``(N, nv)``.
        v: Velocities [rad/s], ``(N, nv)``.
        a: Accelerations [rad/s^2], ``(N, nv)``.
        centre: ``c`` [rad], ``(nv,)``.
        sine: ``a_jl`` [rad], ``(nv, H)``.
        cosine: ``b_jl`` [rad], ``(nv, H)``.
        base_frequency_hz: ``f_0`` [Hz].
        condition_number: Of the column-scaled base regressor over the samples.
        joint_names: The arm's joints.
    """

    t: FloatArray
    q: FloatArray
    v: FloatArray
    a: FloatArray
    centre: FloatArray
    sine: FloatArray
    cosine: FloatArray
    base_frequency_hz: float
    condition_number: float
    joint_names: tuple[str, ...]

    def recording(self, arm: Arm, coulomb: ArrayLike | None = None) -> Recording:
        """The log a driven arm would give along this motion: motor torques from inverse
        dynamics (springs and damping included) plus Coulomb friction ``coulomb`` [N m]
        per joint, exact velocities and accelerations."""
        fc = np.zeros(arm.nv) if coulomb is None else np.asarray(coulomb, dtype=float)
        tau = np.array([arm.inverse_dynamics(q, v, a) for q, v, a in zip(self.q, self.v, self.a)])
        return Recording(t=self.t, q=self.q, joint_names=self.joint_names, tau=tau + fc * np.sign(self.v),
                         v=self.v, a=self.a, source=f"excitation of {arm.source}")

    def describe(self) -> str:
        """One line: harmonics, base frequency, duration, condition number."""
        return (f"excitation: {self.sine.shape[1]} harmonics of {self.base_frequency_hz:.4g} Hz per joint over "
                f"{self.t[-1] - self.t[0]:.4g} s, condition number {self.condition_number:.4g}")


def _series(t: FloatArray, centre: FloatArray, sine: FloatArray, cosine: FloatArray,
            w0: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    w = w0 * np.arange(1, sine.shape[1] + 1)  # (H,)
    s, c = np.sin(np.outer(t, w)), np.cos(np.outer(t, w))  # (N, H)
    q = centre + s @ sine.T + c @ cosine.T
    v = (c * w) @ sine.T - (s * w) @ cosine.T
    a = -(s * w**2) @ sine.T - (c * w**2) @ cosine.T
    return q, v, a


def _within_limits(sine: FloatArray, cosine: FloatArray, amplitude: FloatArray, speed: FloatArray,
                   w0: float) -> tuple[FloatArray, FloatArray]:
    """The coefficients scaled down per joint so that the excursion and the speed bounds hold."""
    magnitude = np.hypot(sine, cosine)  # (nv, H)
    w = w0 * np.arange(1, sine.shape[1] + 1)
    reach = magnitude.sum(axis=1)  # bounds |q - c|
    fastest = (magnitude * w).sum(axis=1)  # bounds |v|
    factor = np.minimum(1.0, np.minimum(amplitude / np.maximum(reach, 1e-300), speed / np.maximum(fastest, 1e-300)))
    return sine * factor[:, np.newaxis], cosine * factor[:, np.newaxis]


def excitation_motion(
    arm: Arm,
    duration: float,
    *,
    harmonics: int = 3,
    base_frequency_hz: float | None = None,
    samples: int | None = None,
    centre: ArrayLike | None = None,
    amplitude: ArrayLike | None = None,
    friction: bool = False,
    trials: int = 4,
    iterations: int = 300,
    seed: int = 0,
) -> Excitation:
    """A sum-of-sinusoids motion of ``arm`` over ``duration`` [s] that excites its base
    parameters, springs and damping (and friction with ``friction``).

    Args:
        arm: The arm.
        duration: Length of the motion [s].
        harmonics: Number of harmonics ``H`` per joint.
        base_frequency_hz: ``f_0`` [Hz]; default ``1 / duration`` (one period).
        samples: Samples of the returned motion (default 50 per second, >= 201).
        centre: ``c`` [rad] per joint; default the middle of the joint limits, or 0.
        amplitude: Largest excursion ``|q - c|`` [rad] per joint; default
            :data:`DEFAULT_AMPLITUDE`, less where the limits are nearer.
        friction: Include the Coulomb friction columns.
        trials: Random starts of the optimisation.
        iterations: Nelder-Mead iterations per start.
        seed: Seed of the random starts.
    """
    duration = positive(duration, "duration", "s")
    harmonics = integer(harmonics, "harmonics", minimum=1)
    f0 = 1.0 / duration if base_frequency_hz is None else positive(base_frequency_hz, "base_frequency_hz", "Hz")
    w0 = 2.0 * np.pi * f0
    nv = arm.nv
    lower, upper = arm.model.lowerPositionLimit, arm.model.upperPositionLimit
    bounded = np.isfinite(lower) & np.isfinite(upper)
    mid = np.where(bounded, 0.5 * (np.where(bounded, lower, 0.0) + np.where(bounded, upper, 0.0)), 0.0)
    c = mid if centre is None else np.broadcast_to(np.asarray(centre, dtype=float), (nv,)).copy()
    room = np.where(bounded, LIMIT_MARGIN * np.minimum(np.abs(upper - c), np.abs(c - lower)), np.inf)
    amp = np.minimum(DEFAULT_AMPLITUDE if amplitude is None else np.broadcast_to(np.asarray(amplitude, float), (nv,)),
                     room)
    limit = np.asarray(arm.model.velocityLimit, dtype=float)
    speed = np.where(limit > 0.0, limit, np.inf)
    parameters = standard_parameters(arm, friction=friction)
    base = base_parameters(arm, parameters, friction=friction)
    t_opt = np.linspace(0.0, duration, OPTIMISATION_SAMPLES)

    def unpack(x: FloatArray) -> tuple[FloatArray, FloatArray]:
        sine, cosine = x[: nv * harmonics].reshape(nv, harmonics), x[nv * harmonics:].reshape(nv, harmonics)
        return _within_limits(sine, cosine, amp, speed, w0)

    def condition(x: FloatArray, t: FloatArray) -> float:
        q, v, a = _series(t, c, *unpack(x), w0)
        w = base.reduce(regressor(arm, q, v, a, friction=friction))
        norms = np.linalg.norm(w, axis=0)
        if np.any(norms == 0.0):
            return 1e300
        wn = w / norms
        eig = np.linalg.eigvalsh(wn.T @ wn)  # squared singular values: cheaper than an SVD of the tall matrix
        return float(np.sqrt(eig[-1] / eig[0])) if eig[0] > 0 else 1e300

    rng = np.random.default_rng(integer(seed, "seed", minimum=0))
    best_x, best = None, np.inf
    for _ in range(integer(trials, "trials", minimum=1)):
        x0 = (rng.normal(size=(2, nv, harmonics)) * (amp / harmonics)[np.newaxis, :, np.newaxis]).ravel()
        found = scipy.optimize.minimize(lambda x: np.log(condition(x, t_opt)), x0, method="Nelder-Mead",
                                        options={"maxiter": integer(iterations, "iterations", minimum=1),
                                                 "xatol": 1e-4, "fatol": 1e-6})
        if found.fun < best:
            best_x, best = found.x, float(found.fun)
    assert best_x is not None
    n = max(201, int(np.ceil(50 * duration)) + 1) if samples is None else integer(samples, "samples", minimum=3)
    t = np.linspace(0.0, duration, n)
    sine, cosine = unpack(best_x)
    q, v, a = _series(t, c, sine, cosine, w0)
    return Excitation(t=t, q=q, v=v, a=a, centre=c, sine=sine, cosine=cosine, base_frequency_hz=f0,
                      condition_number=condition(best_x, t), joint_names=arm.joint_names)
