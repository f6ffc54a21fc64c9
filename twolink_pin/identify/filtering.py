r"""Velocities and accelerations from sampled angles: a Savitzky-Golay filter (SciPy).

A Savitzky-Golay filter fits a polynomial of degree ``polyorder`` to a sliding window of
``window`` samples by least squares and differentiates the polynomial at the window's
centre; its gain is flat up to a cut-off and falls beyond it.  Schafer (IEEE Signal
Processing Magazine 28(4), 2011) gives the -3 dB cut-off of the smoothing filter as

.. math::

    f_c \approx \frac{p + 1}{3.2\,n - 4.6}\, f_s

(``p`` the degree, ``n`` the window, ``f_s`` the sample rate), so the window is chosen
from the sample rate and a cut-off: ``n = (p + 1) f_s / (3.2 f_c) + 4.6 / 3.2``, rounded
up to an odd number and at least ``p + 3``.  The default cut-off is
:data:`DEFAULT_CUTOFF_HZ`; the filter says what it chose (:meth:`SavitzkyGolay.describe`).

The first and last ``window // 2`` samples, where the window is not centred, are
dropped (:meth:`SavitzkyGolay.interior`).  The filter needs evenly spaced samples.

With independent angle noise of standard deviation :math:`\sigma` the filtered values
at two samples are correlated only when their windows overlap (fewer than ``window``
samples apart); :mod:`.estimate` uses that for its standard errors.  The noise itself
is estimated from what the smoothing removes (:meth:`SavitzkyGolay.noise`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike

from ..checks import FloatArray, integer, positive
from ..errors import StateError

#: Default -3 dB cut-off of the smoothing filter [Hz].
DEFAULT_CUTOFF_HZ = 15.0
#: Default polynomial degree (4: accelerations from a locally quartic fit).
DEFAULT_POLYORDER = 4
#: Relative spread of the sample intervals accepted as evenly spaced (beyond the stamps' own rounding).
EVEN_SPACING = 1e-6
#: Longest interval [median periods] :func:`even_samples` fills by interpolation.
MAX_GAP = 5.0


@dataclass(frozen=True)
class SavitzkyGolay:
    """A Savitzky-Golay filter for one sample rate.

    Attributes:
        window: Window length [samples], odd.
        polyorder: Degree of the local polynomial.
        sample_rate: Sample rate [Hz].
    """

    window: int
    polyorder: int
    sample_rate: float

    def __post_init__(self) -> None:
        integer(self.polyorder, "polyorder", minimum=2)
        window = integer(self.window, "window", minimum=self.polyorder + 1)
        if window % 2 == 0:
            raise StateError(f"window must be an odd number of samples, got {window}", name="window", value=window)
        positive(self.sample_rate, "sample_rate", "Hz")

    @property
    def cutoff_hz(self) -> float:
        """Approximate -3 dB cut-off [Hz] of the smoothing (Schafer's formula)."""
        return (self.polyorder + 1) * self.sample_rate / (3.2 * self.window - 4.6)

    @property
    def span_s(self) -> float:
        """Time the window covers [s]."""
        return (self.window - 1) / self.sample_rate

    def describe(self) -> str:
        """One line: the window in samples and seconds, the degree, the sample rate and cut-off."""
        return (f"Savitzky-Golay, degree {self.polyorder}, window {self.window} samples ({self.span_s:.3g} s at "
                f"{self.sample_rate:.6g} Hz), -3 dB near {self.cutoff_hz:.3g} Hz; {self.window // 2} samples "
                "dropped at each end")

    def derivatives(self, q: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Smoothed angles [rad], velocities [rad/s] and accelerations [rad/s^2] at every
        sample of ``q`` ``(N, nv)`` (not yet trimmed: see :meth:`interior`)."""
        q = np.asarray(q, dtype=float)
        if q.shape[0] < self.window:
            raise StateError(f"the filter's window is {self.window} samples but the log has {q.shape[0]}",
                             name="q", expected=f">= {self.window} samples", value=q.shape[0])
        dt = 1.0 / self.sample_rate
        out = tuple(scipy.signal.savgol_filter(q, self.window, self.polyorder, deriv=d, delta=dt, axis=0,
                                               mode="interp") for d in (0, 1, 2))
        return out[0], out[1], out[2]

    def kernels(self) -> FloatArray:
        """``(3, window)``: the coefficients ``c^d`` of the smoothed angle, the velocity and
        the acceleration, ``x_d(n) = sum_k c^d_k q(n - window // 2 + k)`` [1, 1/s, 1/s^2]."""
        dt = 1.0 / self.sample_rate
        return np.array([scipy.signal.savgol_coeffs(self.window, self.polyorder, deriv=d, delta=dt, use="dot")
                         for d in range(3)])

    def interior(self, n: int) -> slice:
        """The samples of a log of ``n`` where the window is centred."""
        half = self.window // 2
        return slice(half, n - half)

    def noise(self, q: ArrayLike) -> FloatArray:
        """Estimated standard deviation per joint of white noise on a sampled signal ``q`` (the
        angles [rad], the torques [N m]), from the residual of the smoothing:
        ``E|q - q_s|^2 = sigma^2 (1 - h_0)``, ``h_0`` the filter's centre coefficient (the
        signal passing the filter unchanged)."""
        q = np.asarray(q, dtype=float)
        smooth = scipy.signal.savgol_filter(q, self.window, self.polyorder, axis=0, mode="interp")
        h0 = float(scipy.signal.savgol_coeffs(self.window, self.polyorder)[self.window // 2])
        inner = self.interior(q.shape[0])
        return np.sqrt(np.mean((q - smooth)[inner] ** 2, axis=0) / (1.0 - h0))


def sample_rate(t: ArrayLike) -> float:
    """The sample rate [Hz] of evenly spaced times ``t`` [s]; :class:`StateError` if they are not."""
    t = np.asarray(t, dtype=float)
    dt = np.diff(t)
    step = float(np.mean(dt))
    # Each stamp is rounded to its float spacing (half an ulp), so an interval between two
    # rounded stamps is off by up to one ulp of the largest stamp: a 200 Hz log stamped in
    # epoch seconds (t ~ 1.7e9 s, ulp 2.4e-7 s) is even to that, not to 1e-6 of 5 ms.
    rounding = 2.0 * float(np.spacing(np.max(np.abs(t))))
    if np.max(np.abs(dt - step)) > EVEN_SPACING * step + rounding:
        worst = int(np.argmax(np.abs(dt - step)))
        raise StateError(f"the filter needs evenly spaced samples; the interval after t = {t[worst]:.9g} s is "
                         f"{dt[worst]:.6g} s, the mean {step:.6g} s (resample the log first, or pass recorded "
                         "velocities and accelerations)", name="t", value=float(t[worst]))
    return 1.0 / step


def even_samples(t: ArrayLike, columns: dict[str, FloatArray | None], *, where: str = "log",
                 max_gap: float = MAX_GAP) -> tuple[FloatArray, dict[str, FloatArray | None], str | None]:
    """Times ``t`` [s] and ``columns`` (each ``(N, ...)`` or None) on an evenly spaced grid, for the filter.

    Evenly spaced times (every interval within :data:`EVEN_SPACING` of the median) are
    returned as they are, with None.  Otherwise every column is resampled at ``t[0] + k P``
    (``P`` the median interval, up to ``t[-1]``) by a cubic spline through the samples
    (:class:`scipy.interpolate.CubicSpline`, not-a-knot ends), and the third value says so
    in one line: the period, the samples before and after, the missing samples filled.
    Jitter and dropped samples are filled this way; an interval longer than ``max_gap``
    median periods is refused, the spline would invent the motion across it.

    Raises:
        StateError: an interval over ``max_gap`` periods (naming ``where``, the time and its length).
    """
    import scipy.interpolate

    t = np.asarray(t, dtype=float)
    dt = np.diff(t)
    period = float(np.median(dt))
    if np.max(np.abs(dt - period)) <= EVEN_SPACING * period:
        return t, columns, None
    worst = int(np.argmax(dt))
    if dt[worst] > max_gap * period:
        raise StateError(f"{where}: no sample for {dt[worst]:.6g} s after t = {t[worst]:.9g} s "
                         f"({dt[worst] / period:.1f} median periods of {period:.6g} s); at most {max_gap:g} periods "
                         "are filled by interpolation: identify the parts on either side (Recording.part) or "
                         "record again", name="t",
                         expected=f"intervals <= {max_gap:g} median periods", value=float(dt[worst]))
    n = int(np.floor((t[-1] - t[0]) / period * (1.0 + 1e-12))) + 1
    grid = t[0] + period * np.arange(n)
    out = {name: None if x is None else np.asarray(scipy.interpolate.CubicSpline(t, x, axis=0)(grid))
           for name, x in columns.items()}
    missing = int(np.sum(np.maximum(np.rint(dt / period) - 1.0, 0.0)))
    how = (f"{where}: resampled to the median period {period * 1e3:.6g} ms ({1.0 / period:.6g} Hz) by cubic-spline "
           f"interpolation (scipy CubicSpline) of every column, {t.size} samples -> {n}: intervals "
           f"{dt.min() * 1e3:.6g} to {dt.max() * 1e3:.6g} ms, about {missing} missing sample(s) filled")
    return grid, out, how


def savitzky_golay(rate_hz: float, cutoff_hz: float = DEFAULT_CUTOFF_HZ,
                   polyorder: int = DEFAULT_POLYORDER) -> SavitzkyGolay:
    """The filter for sample rate ``rate_hz`` [Hz] whose -3 dB cut-off is about ``cutoff_hz``
    [Hz] (the window from Schafer's formula, odd, at least ``polyorder + 3``)."""
    rate_hz = positive(rate_hz, "sample_rate", "Hz")
    cutoff_hz = positive(cutoff_hz, "cutoff", "Hz")
    polyorder = integer(polyorder, "polyorder", minimum=2)
    n = math.ceil((polyorder + 1) * rate_hz / (3.2 * cutoff_hz) + 4.6 / 3.2)
    n = max(n + (1 - n % 2), polyorder + 3 + (polyorder % 2))
    return SavitzkyGolay(window=n, polyorder=polyorder, sample_rate=rate_hz)
