r"""A reference motion as a function of time, twice differentiable.

:class:`~twolink_pin.analysis.motions.Motion` holds samples of ``q, v, a``; a
controller needs them at any time.  Between two samples :class:`Reference` uses the
quintic Hermite polynomial that matches ``q``, ``v`` and ``a`` at both ends, and gives
its value and its first two derivatives, so ``v_ref`` is exactly the derivative of
``q_ref`` and ``a_ref`` that of ``v_ref`` (a quintic move is reproduced exactly).
Before the first sample and after the last the reference holds that sample's pose at
rest.  Angles [rad], velocities [rad/s], accelerations [rad/s^2].
"""

from __future__ import annotations

import numpy as np

from ..analysis.motions import Motion
from ..checks import FloatArray
from ..errors import StateError


class Reference:
    """``(q_ref, v_ref, a_ref)`` at any time from the samples of a timed :class:`Motion`."""

    def __init__(self, motion: Motion) -> None:
        if not motion.timed or len(motion) < 2:
            raise StateError(f"a reference needs a timed motion of >= 2 samples, got {motion.kind} with "
                             f"{len(motion)}", name="motion", value=motion.kind)
        self.motion = motion
        self._t = np.asarray(motion.t, dtype=float)
        self.t_start = float(self._t[0])
        self.t_end = float(self._t[-1])

    def __call__(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(q, v, a)`` of the reference at time ``t`` [s], each ``(nv,)``."""
        m = self.motion
        if t < self.t_start:
            return m.q[0].copy(), np.zeros(m.nv), np.zeros(m.nv)
        if t > self.t_end:
            return m.q[-1].copy(), np.zeros(m.nv), np.zeros(m.nv)
        i = int(np.searchsorted(self._t, t, side="right")) - 1
        i = min(max(i, 0), len(self._t) - 2)
        h = self._t[i + 1] - self._t[i]
        s = (t - self._t[i]) / h
        p0, p1 = m.q[i], m.q[i + 1]
        v0, v1 = m.v[i] * h, m.v[i + 1] * h
        a0, a1 = m.a[i] * h * h, m.a[i + 1] * h * h
        # Quintic Hermite basis on s in [0, 1] (value, slope, curvature at both ends).
        s2, s3, s4, s5 = s * s, s**3, s**4, s**5
        b = np.array([1 - 10 * s3 + 15 * s4 - 6 * s5, s - 6 * s3 + 8 * s4 - 3 * s5, 0.5 * (s2 - 3 * s3 + 3 * s4 - s5),
                      0.5 * (s3 - 2 * s4 + s5), -4 * s3 + 7 * s4 - 3 * s5, 10 * s3 - 15 * s4 + 6 * s5])
        db = np.array([-30 * s2 + 60 * s3 - 30 * s4, 1 - 18 * s2 + 32 * s3 - 15 * s4,
                       0.5 * (2 * s - 9 * s2 + 12 * s3 - 5 * s4), 0.5 * (3 * s2 - 8 * s3 + 5 * s4),
                       -12 * s2 + 28 * s3 - 15 * s4, 30 * s2 - 60 * s3 + 30 * s4])
        ddb = np.array([-60 * s + 180 * s2 - 120 * s3, -36 * s + 96 * s2 - 60 * s3,
                        0.5 * (2 - 18 * s + 36 * s2 - 20 * s3), 0.5 * (6 * s - 24 * s2 + 20 * s3),
                        -24 * s + 84 * s2 - 60 * s3, 60 * s - 180 * s2 + 120 * s3])
        coeffs = np.array([p0, v0, a0, a1, v1, p1])
        return b @ coeffs, (db @ coeffs) / h, (ddb @ coeffs) / (h * h)
