r"""Validation: simulate the identified arm from the recorded state at the start of a
held-out part of the log and compare its angles with the recorded ones.

The horizon is the first time the largest joint-angle error exceeds a tolerance
(default the reproduction's 0.1 rad).  For a chaotic free motion no model predicts
further than the Lyapunov horizon :math:`t_h = \ln(\Delta / \delta_0) / \lambda` of
:mod:`twolink_pin.analysis.lyapunov`, with :math:`\delta_0` the error of the initial state
(here the filter's angle-noise estimate) and :math:`\lambda` the largest Lyapunov
exponent of the identified arm from that state: a short horizon there is the motion's,
not the identification's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.interpolate

from ..analysis.lyapunov import horizon as lyapunov_horizon
from ..analysis.lyapunov import largest_lyapunov_exponent
from ..checks import FloatArray, positive
from ..model.arm import Arm
from ..simulation.motion import simulate
from .filtering import DEFAULT_CUTOFF_HZ, DEFAULT_POLYORDER, sample_rate, savitzky_golay
from .recording import Recording

#: Default tolerated joint-angle error [rad] (the reproduction's HORIZON_ERROR).
DEFAULT_TOLERANCE = 0.1


@dataclass(frozen=True)
class Validation:
    """Prediction of a held-out part of a log by an identified arm.

    Attributes:
        t: Times of the held-out part [s], ``(N,)``.
        error: Largest joint-angle error at each time [rad], ``(N,)``.
        rms_error: RMS joint-angle error over the part [rad].
        tolerance: The tolerated error [rad].
        horizon: Time from the start of the part [s] until the error first exceeds the
            tolerance (the part's duration when it never does).
        within_whole_part: Whether the prediction stays within tolerance throughout.
        lyapunov_exponent: Largest Lyapunov exponent of the identified arm [1/s], or
            ``None`` when not computed.
        initial_error: Error assumed for the initial state [rad] (the angle noise).
        lyapunov_horizon: ``ln(tolerance / initial_error) / lambda`` [s], or ``None``.
    """

    t: FloatArray
    error: FloatArray
    rms_error: float
    tolerance: float
    horizon: float
    within_whole_part: bool
    lyapunov_exponent: float | None
    initial_error: float
    lyapunov_horizon: float | None

    def describe(self) -> str:
        """A few lines: the horizon, the errors and the Lyapunov bound."""
        duration = float(self.t[-1] - self.t[0])
        lines = [f"validation on the held-out [{self.t[0]:.4g}, {self.t[-1]:.4g}] s: "
                 + (f"the prediction stays within {self.tolerance:g} rad for the whole {duration:.3g} s"
                    if self.within_whole_part else
                    f"the prediction stays within {self.tolerance:g} rad for {self.horizon:.3g} s of {duration:.3g} s"),
                 f"  RMS angle error {self.rms_error:.3g} rad, largest {float(np.max(self.error)):.3g} rad"]
        if self.lyapunov_exponent is not None and self.lyapunov_exponent <= 0.0:
            lines.append(f"  Lyapunov exponent {self.lyapunov_exponent:.3g} 1/s <= 0: the motion is not chaotic over "
                         "the part, and errors do not grow exponentially (no Lyapunov bound)")
        elif self.lyapunov_exponent is not None and self.initial_error >= self.tolerance:
            lines.append(f"  Lyapunov exponent {self.lyapunov_exponent:.3g} 1/s, but the initial error "
                         f"{self.initial_error:.2g} rad is already above the tolerance {self.tolerance:g} rad: "
                         "no prediction horizon to bound (t_h = 0)")
        elif self.lyapunov_exponent is not None and self.lyapunov_horizon is not None:
            lines.append(f"  Lyapunov bound: lambda = {self.lyapunov_exponent:.3g} 1/s from an initial error of "
                         f"{self.initial_error:.2g} rad gives t_h = ln({self.tolerance:g} / "
                         f"{self.initial_error:.2g}) / lambda = {self.lyapunov_horizon:.3g} s")
        return "\n".join(lines)


def validate(arm: Arm, part: Recording, *, tolerance: float = DEFAULT_TOLERANCE, lyapunov: bool = True,
             cutoff_hz: float = DEFAULT_CUTOFF_HZ, polyorder: int = DEFAULT_POLYORDER) -> Validation:
    """Simulate ``arm`` over the held-out ``part`` from its first recorded state (angles
    and velocities from the filter, or recorded ones when present) with the recorded
    torque (linearly interpolated), and compare the angles.

    Args:
        arm: The identified arm (:meth:`IdentificationResult.arm`).
        part: The held-out samples (:meth:`Recording.split`).
        tolerance: Tolerated joint-angle error [rad].
        lyapunov: Also estimate the largest Lyapunov exponent of ``arm`` from that state
            over the part (a few seconds of work for 10 s).
        cutoff_hz: The filter's cut-off [Hz] for the initial velocity.
        polyorder: The filter's degree.
    """
    tolerance = positive(tolerance, "tolerance", "rad")
    if part.v is not None:
        q0, v0, noise = part.q[0], part.v[0], 0.0
        start = 0
    else:
        sg = savitzky_golay(sample_rate(part.t), cutoff_hz, polyorder)
        q_s, v_s, _ = sg.derivatives(part.q)
        start = sg.window // 2  # the first sample with a centred window
        q0, v0 = q_s[start], v_s[start]
        noise = float(np.max(sg.noise(part.q)))
    t = part.t[start:] - part.t[start]
    torque = None
    if not part.free and part.tau is not None:
        spline = scipy.interpolate.interp1d(t, part.tau[start:], axis=0, bounds_error=False,
                                            fill_value=(part.tau[start], part.tau[-1]))

        def torque(time_s: float, _q: np.ndarray, _v: np.ndarray) -> np.ndarray:
            return np.asarray(spline(time_s))
    run = simulate(arm, q0, v0, float(t[-1]), t_eval=t, torque=torque)
    n = len(run.t)
    error = np.max(np.abs(run.q - part.q[start:start + n]), axis=1)
    over = np.flatnonzero(error > tolerance)
    horizon = float(run.t[over[0]]) if over.size else float(run.t[-1])
    lam = None
    bound = None
    initial = max(noise, 1e-9)
    if lyapunov and part.free:
        lam, _, _ = largest_lyapunov_exponent(arm, q0, v0, float(t[-1]))
        bound = lyapunov_horizon(lam, initial, tolerance)
    return Validation(t=part.t[start:start + n], error=error, rms_error=float(math.sqrt(np.mean(error**2))),
                      tolerance=tolerance, horizon=horizon, within_whole_part=not over.size,
                      lyapunov_exponent=lam, initial_error=initial, lyapunov_horizon=bound)
