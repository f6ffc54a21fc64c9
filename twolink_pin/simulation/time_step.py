r"""How large a fixed step classical RK4 may take on an arm, from its linearised modes.

Applied to :math:`\dot x = \lambda x`, one RK4 step multiplies by the stability
polynomial

.. math::

    R(z) = 1 + z + \frac{z^2}{2} + \frac{z^3}{6} + \frac{z^4}{24}, \qquad z = h\lambda .

A step ``h`` is stable for the mode when :math:`|R(h\lambda)| \le 1`.  Along the ray
of each eigenvalue the boundary :math:`|R(r e^{i\theta})| = 1` is found numerically
(on the imaginary axis it is :math:`r = 2\sqrt 2`, on the negative real axis
:math:`r \approx 2.7853`); the largest stable step is the smallest ``r / |lambda|`` over
the decaying and oscillating eigenvalues of the linear model.  Growing eigenvalues (an
unstable pose) have no stable step and bound only the accuracy.

The step for an accuracy ``eps`` makes, for every mode, the relative error of the RK4
solution after one natural period :math:`T = 2\pi / |\lambda|` at most ``eps``:
:math:`|R(h\lambda)^{T/h} e^{-\lambda T} - 1| \le \varepsilon`.

Both numbers come from one pose: the modes change with the pose and, far from rest,
with the speed (centrifugal stiffening is not in a rest linearisation).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, overload

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from ..checks import joint_vector, positive
from ..errors import PhysicsWarning, StateError
from ..model.arm import Arm
from ..model.linearisation import linearise

RK4_IMAGINARY_LIMIT = 2.0 * math.sqrt(2.0)  # |h lambda| on the imaginary axis


_ComplexArray = NDArray[np.complexfloating[Any, Any]]


@overload
def rk4_amplification(z: complex) -> complex: ...


@overload
def rk4_amplification(z: _ComplexArray) -> _ComplexArray: ...


def rk4_amplification(z: complex | _ComplexArray) -> complex | _ComplexArray:
    """The RK4 stability polynomial ``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24`` (elementwise on arrays)."""
    return 1 + z * (1 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)))


def rk4_stability_radius(direction: complex) -> float:
    """Largest ``r`` with ``|R(s u)| <= 1`` for all ``0 < s <= r``, ``u = direction / |direction|``.

    Only for ``Re(u) <= 0`` (a growing mode has no stable step: raises ``StateError``).
    The scan step is 1e-3 and the boundary is refined with Brent's method to ~1e-14.
    """
    u = complex(direction) / abs(complex(direction))
    if u.real > 1e-12:
        raise StateError(f"a growing eigenvalue direction {u:.3g} has no RK4 stability radius", name="direction")
    u = complex(min(u.real, 0.0), u.imag)
    u /= abs(u)

    def excess(r: float) -> float:
        return abs(rk4_amplification(r * u)) ** 2 - 1.0

    grid = np.linspace(1e-3, 4.0, 4000)
    values = np.abs(rk4_amplification(grid * u)) ** 2 - 1.0
    above = np.flatnonzero(values > 0)
    if above.size == 0:
        raise StateError(f"no RK4 stability boundary found along {u:.3g}", name="direction")
    k = int(above[0])
    if k == 0:
        # On the imaginary axis |R| - 1 ~ -r^6/72 < 0 near 0, so this is a numerical edge.
        return 0.0
    return float(scipy.optimize.brentq(excess, grid[k - 1], grid[k], xtol=1e-15, rtol=1e-15))


def _period_error(h: float, lam: complex) -> float:
    period = 2.0 * math.pi / abs(lam)
    z = h * lam
    return float(abs(np.exp((period / h) * np.log(complex(rk4_amplification(z))) - lam * period) - 1.0))


@dataclass(frozen=True)
class TimeStepAdvice:
    """Fixed-step RK4 advice for an arm about a pose.

    Attributes:
        q: The pose [rad].
        max_stable_step: Largest stable RK4 step [s] (``inf`` if no oscillating or
            decaying mode).
        accurate_step: Largest step [s] meeting ``accuracy`` on every mode.
        accuracy: Relative error per natural period that ``accurate_step`` meets.
        fastest_frequency_hz: ``max |lambda| / 2 pi`` [Hz] over the eigenvalues.
        limiting_eigenvalue: The eigenvalue [1/s] that sets ``max_stable_step``.
    """

    q: NDArray[np.float64]
    max_stable_step: float
    accurate_step: float
    accuracy: float
    fastest_frequency_hz: float
    limiting_eigenvalue: complex | None

    def to_dict(self) -> dict:
        """The advice as JSON-ready values (the eigenvalue as ``[re, im]`` [1/s])."""
        lim = self.limiting_eigenvalue
        return {
            "q": self.q.tolist(), "max_stable_step": self.max_stable_step, "accurate_step": self.accurate_step,
            "accuracy": self.accuracy, "fastest_frequency_hz": self.fastest_frequency_hz,
            "limiting_eigenvalue": None if lim is None else [lim.real, lim.imag],
        }


def advice_from_eigenvalues(eigenvalues: ArrayLike, accuracy: float = 1e-3,
                            q: ArrayLike | None = None) -> TimeStepAdvice:
    """:class:`TimeStepAdvice` for a linear system with these eigenvalues [1/s]."""
    accuracy = positive(accuracy, "accuracy")
    if accuracy >= 1.0:
        raise StateError(f"accuracy must be < 1 (a relative error), got {accuracy!r}", name="accuracy")
    lam = np.asarray(eigenvalues, dtype=complex).ravel()
    scale = max(1.0, float(np.max(np.abs(lam)))) if lam.size else 1.0
    nonzero = lam[np.abs(lam) > 1e-12 * scale]
    # A conjugate pair has one stable step and one period error (|R(conj z)| = |R(z)|):
    # a lower member whose conjugate is present is left out (a real matrix's eigenvalues
    # come in exact pairs, which halves the work of the batch's step check).
    lower = nonzero.imag < 0.0
    nonzero = nonzero[~lower | ~np.isin(np.conj(nonzero), nonzero[~lower])]
    stable_step, limiting = math.inf, None
    for z in nonzero:
        if z.real > 1e-9 * abs(z):
            continue  # growing: no stable step exists
        h = rk4_stability_radius(z) / abs(z)
        if h < stable_step:
            stable_step, limiting = h, complex(z)
    accurate = math.inf
    for z in nonzero:
        upper = RK4_IMAGINARY_LIMIT / abs(z) if z.real <= 1e-9 * abs(z) else 1.0 / abs(z)
        lo = upper * 1e-6
        if _period_error(upper, z) <= accuracy:
            h = upper
        else:
            h = scipy.optimize.brentq(lambda s, z=z: math.log(max(_period_error(s, z), 1e-300) / accuracy), lo, upper,
                                      xtol=1e-14 * upper)
        accurate = min(accurate, h)
    fastest = float(np.max(np.abs(lam)) / (2 * math.pi)) if lam.size else 0.0
    return TimeStepAdvice(
        q=np.zeros(0) if q is None else np.asarray(q, dtype=float), max_stable_step=float(stable_step),
        accurate_step=float(min(accurate, stable_step)), accuracy=accuracy, fastest_frequency_hz=fastest,
        limiting_eigenvalue=limiting,
    )


def time_step_advice(arm: Arm, q: ArrayLike | None = None, accuracy: float = 1e-3) -> TimeStepAdvice:
    """RK4 step advice about the rest pose ``q`` [rad] (default: the springs' rest angles)."""
    q = arm.rest_angles.copy() if q is None else joint_vector(q, "q", arm.joint_names)
    return advice_from_eigenvalues(np.linalg.eigvals(linearise(arm, q).A), accuracy, q)


#: Poses of a batch that :func:`check_time_step` linearises about (about 1.4 ms each):
#: it is a warning for a coarse step, not a proof, and it runs on every simulate_batch.
MAX_CHECKED_POSES = 8


def check_time_step(arm: Arm, dt: float, q: ArrayLike | None = None, *, accuracy: float = 1e-2) -> None:
    """Warn (:class:`PhysicsWarning`) when a fixed RK4 step ``dt`` [s] is too coarse.

    The arm is linearised at rest about ``q`` [rad]: shape ``(nv,)``, or ``(B, nv)`` for
    a batch of initial poses (at most :data:`MAX_CHECKED_POSES` of them, evenly spread, are checked); default
    the springs' rest angles.  It warns when ``dt`` exceeds the largest stable RK4 step
    of the fastest mode (the run would blow up), or the step that keeps the error per
    period of every mode below ``accuracy`` (default 1 %, about ten steps per period).

    Raises:
        StateError: ``dt`` not finite and > 0, or ``q`` of the wrong shape.
    """
    dt = positive(dt, "dt", "s")
    if q is None:
        poses = arm.rest_angles[np.newaxis, :].copy()
    else:
        poses = np.asarray(q, dtype=float)
        if poses.ndim == 1:
            poses = poses[np.newaxis, :]
        if poses.ndim != 2 or poses.shape[1] != arm.nv:
            raise StateError(f"q must have shape ({arm.nv},) or (B, {arm.nv}), got {poses.shape}", name="q",
                             expected=f"shape (B, {arm.nv})", value=poses.shape)
        if poses.shape[0] > MAX_CHECKED_POSES:
            poses = poses[np.linspace(0, poses.shape[0] - 1, MAX_CHECKED_POSES).round().astype(int)]
    worst = None
    for pose in poses:
        advice = time_step_advice(arm, pose, accuracy)
        if worst is None or advice.accurate_step < worst.accurate_step:
            worst = advice
    assert worst is not None
    pose = ", ".join(f"{x:.4g}" for x in worst.q)
    if dt > worst.max_stable_step:
        warnings.warn(
            f"{arm.source}: dt = {dt:.4g} s exceeds the largest stable RK4 step {worst.max_stable_step:.4g} s "
            f"of the fastest mode ({worst.fastest_frequency_hz:.4g} Hz at q = ({pose}) rad); the integration "
            f"will diverge. Use dt <= {worst.accurate_step:.3g} s.",
            PhysicsWarning, stacklevel=2,
        )
    elif dt > worst.accurate_step:
        warnings.warn(
            f"{arm.source}: dt = {dt:.4g} s is too coarse for the fastest mode ({worst.fastest_frequency_hz:.4g} Hz "
            f"at q = ({pose}) rad): RK4 errs by more than {accuracy:.0%} per period. "
            f"Use dt <= {worst.accurate_step:.3g} s.",
            PhysicsWarning, stacklevel=2,
        )
