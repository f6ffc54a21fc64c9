r"""How large a fixed step classical RK4 may take on an arm, from its linearised modes.

Applied to :math:`\dot x = \lambda x`, one RK4 step multiplies by the stability
polynomial

.. math::

    R(z) = 1 + z + \frac{z^2}{2} + \frac{z^3}{6} + \frac{z^4}{24}, \qquad z = h\lambda .

A step ``h`` is stable for the mode when :math:`|R(h\lambda)| \le 1`.  Along the ray
of each eigenvalue the boundary :math:`|R(r e^{i\theta})| = 1` is crossed once below
``r = 3``, between 2.6157 and 2.9601 (on the imaginary axis at :math:`r = 2\sqrt 2`, on
the negative real axis at :math:`r \approx 2.7853`), and found to rounding; the largest
stable step is the smallest ``r / |lambda|`` over the decaying and oscillating
eigenvalues of the linear model.  Growing eigenvalues (an unstable pose) have no stable
step and bound only the accuracy.

The error of a step ``h`` on a mode is the relative error of the RK4 solution after one
natural period :math:`T = 2\pi / |\lambda|`,
:math:`|R(h\lambda)^{T/h} e^{-\lambda T} - 1|`.  The accurate step for an accuracy
``eps`` is the largest ``h`` below which every step's error on every mode is at most
``eps`` (the error is not monotone in ``h`` on every ray: amplitude and phase errors can
cancel, so the first crossing is found, on a scan).

Both numbers come from one pose: the modes change with the pose and, far from rest,
with the speed (centrifugal stiffening is not in a rest linearisation).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import joint_vector, positive
from ..errors import PhysicsWarning, StateError
from ..model.arm import Arm
from ..model.linearisation import rest_state_matrices

RK4_IMAGINARY_LIMIT = 2.0 * math.sqrt(2.0)  # |h lambda| on the imaginary axis


_ComplexArray = NDArray[np.complexfloating[Any, Any]]


@overload
def rk4_amplification(z: complex) -> complex: ...


@overload
def rk4_amplification(z: _ComplexArray) -> _ComplexArray: ...


def rk4_amplification(z: complex | _ComplexArray) -> complex | _ComplexArray:
    """The RK4 stability polynomial ``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24`` (elementwise on arrays)."""
    return 1 + z * (1 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)))


_INVERSE_FACTORIALS = 1.0 / np.array([1.0, 1.0, 2.0, 6.0, 24.0])
_POWERS = np.arange(9)
#: Radii between which the boundary crosses every ray of the closed left half-plane,
#: once (``tests/test_time_step_advice.py`` scans the rays).
RK4_RADIUS_BRACKET = (2.5, 3.0)
#: Steps over the stable one (``1/|lambda|`` for a growing mode), ten a decade, scanned
#: for the first whose period error exceeds the accuracy (``tests/test_time_step_advice.py``
#: holds the first crossing inside the cell this finds, against a scan a thousand times
#: finer, for accuracies up to 0.9).
STEP_SCAN = np.geomspace(1e-6, 1.0, 61)
#: A period error below which RK4's error never falls back once past it, on any ray, as
#: the step grows (``tests/test_time_step_advice.py`` scans the rays; at 1e-2 it can: the
#: amplitude and phase errors cancel near some steps).
MONOTONE_ERROR = 1e-3


def _excess_coefficients(u: _ComplexArray) -> NDArray[np.float64]:
    """``c (N, 9)`` with ``|R(r u)|^2 - 1 = sum_n c_n r^n`` for each direction ``u (N,)``:
    with ``R(r u) = sum_k a_k r^k``, ``c_n`` sums ``Re(a_j conj(a_k))`` over ``j + k = n``
    (``c_0 = 0``: the 1 of ``|R(0)|^2`` cancels)."""
    a = u[:, np.newaxis] ** np.arange(5) * _INVERSE_FACTORIALS
    outer = (a[:, :, np.newaxis] * np.conj(a)[:, np.newaxis, :]).real
    c = np.zeros((u.shape[0], 9))
    for j in range(5):
        c[:, j:j + 5] += outer[:, j, :]
    c[:, 0] = 0.0
    return c


def _excess(c: NDArray[np.float64], powers: NDArray[np.float64]) -> NDArray[np.float64]:
    """``|R(r u)|^2 - 1`` per direction, from its coefficients ``c (N, 9)`` and ``r^0 .. r^8 (N, 9)``."""
    return np.sum(c * powers, axis=1)


def _left_of_the_axis(z: _ComplexArray) -> _ComplexArray:
    """The unit directions of ``z``, a positive real part (of rounding) set to zero."""
    u: _ComplexArray = np.where(z.real > 0.0, 1j * z.imag, z)
    return u / np.abs(u)


def _stability_radii(u: _ComplexArray) -> NDArray[np.float64]:
    """:func:`rk4_stability_radius` of each unit direction ``u (N,)`` with ``Re(u) <= 0``:
    the root of ``|R(r u)|^2 - 1`` in :data:`RK4_RADIUS_BRACKET`, by Newton's method kept
    inside the bracket (bisection where a step leaves it), to rounding."""
    c = _excess_coefficients(u)
    slope = c[:, 1:] * _POWERS[1:]  # the derivative's coefficients, of r^0 .. r^7
    lo, hi = np.full(u.shape, RK4_RADIUS_BRACKET[0]), np.full(u.shape, RK4_RADIUS_BRACKET[1])
    r = 0.5 * (lo + hi)
    for _ in range(100):  # Newton's steps converge in about 6; bisection would take 50
        powers = r[:, np.newaxis] ** _POWERS
        f = _excess(c, powers)
        lo, hi = np.where(f <= 0.0, r, lo), np.where(f > 0.0, r, hi)
        newton = r - f / np.sum(slope * powers[:, :-1], axis=1)
        step = np.where((newton >= lo) & (newton <= hi), newton, 0.5 * (lo + hi))
        done = np.all((np.abs(step - r) <= 4e-16 * r) | (hi - lo <= 4e-16 * r))
        r = step
        if done:
            break
    return r


def rk4_stability_radius(direction: complex) -> float:
    """Largest ``r`` with ``|R(s u)| <= 1`` for all ``0 < s <= r``, ``u = direction / |direction|``.

    Only for ``Re(u) <= 0`` (a growing mode has no stable step: raises ``StateError``).
    The boundary crosses the ray once below ``r = 3`` (:data:`RK4_RADIUS_BRACKET`); the
    crossing is found to rounding (a few units in the last place) by Newton's method on
    ``|R(r u)|^2 - 1``, a polynomial of degree 8 in ``r``.
    """
    u = complex(direction) / abs(complex(direction))
    if u.real > 1e-12:
        raise StateError(f"a growing eigenvalue direction {u:.3g} has no RK4 stability radius", name="direction")
    return float(_stability_radii(_left_of_the_axis(np.array([u])))[0])


def _unstable(h: float, lam: _ComplexArray) -> NDArray[np.bool_]:
    """Whether a step ``h`` [s] is past the RK4 stability boundary of each decaying or
    oscillating eigenvalue ``lam`` [1/s] (without finding the boundary: the sign of
    ``|R|^2 - 1`` at ``h |lam|``, which is crossed once below 3)."""
    r = h * np.abs(lam)
    c = _excess_coefficients(_left_of_the_axis(lam))
    excess = _excess(c, np.minimum(r, RK4_RADIUS_BRACKET[1])[:, np.newaxis] ** _POWERS)
    return (r > RK4_RADIUS_BRACKET[1]) | ((r >= RK4_RADIUS_BRACKET[0]) & (excess > 0.0))


def _period_errors(h: NDArray[np.float64] | float, lam: _ComplexArray) -> NDArray[np.float64]:
    """RK4's relative error after one period ``T = 2 pi / |lam|`` with steps ``h`` [s]:
    ``|R(h lam)^(T/h) exp(-lam T) - 1|``, elementwise."""
    period = 2.0 * math.pi / np.abs(lam)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        return np.abs(np.exp((period / h) * np.log(rk4_amplification(h * lam)) - lam * period) - 1.0)


def _accuracy_bounds(lam: _ComplexArray, decaying: NDArray[np.bool_]) -> NDArray[np.float64]:
    """The step [s] each eigenvalue's accurate step is sought below: its stable step on
    the imaginary axis, ``2 sqrt 2 / |lam|``, or ``1 / |lam|`` for a growing mode."""
    return np.where(decaying, RK4_IMAGINARY_LIMIT, 1.0) / np.abs(lam)


def _first_excess(lam: _ComplexArray, decaying: NDArray[np.bool_],
                  accuracy: float) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.bool_]]:
    """The steps [s] of :data:`STEP_SCAN` times :func:`_accuracy_bounds` per eigenvalue
    ``lam (N,)``, ``(N, S)``; the index of the first whose period error exceeds
    ``accuracy``; and whether one does.  Raises ``StateError`` when the first does: the
    accuracy is below the error's rounding floor."""
    scan = _accuracy_bounds(lam, decaying)[:, np.newaxis] * STEP_SCAN
    above = ~(_period_errors(scan, lam[:, np.newaxis]) <= accuracy)
    k = np.argmax(above, axis=1)
    found = above[np.arange(lam.shape[0]), k]
    if np.any(found & (k == 0)):
        raise StateError(f"accuracy {accuracy:.3g} is finer than RK4's period error resolves (its rounding "
                         f"floor, at a millionth of the stable step)", name="accuracy", value=accuracy)
    return scan, k, found


def _accurate_steps(lam: _ComplexArray, decaying: NDArray[np.bool_], accuracy: float) -> NDArray[np.float64]:
    """The accurate step [s] per eigenvalue ``lam (N,)``: the bound of
    :func:`_accuracy_bounds` when no step of :data:`STEP_SCAN` below it errs by more than
    ``accuracy``, else the crossing in the scan's cell below the first that does, by the
    Illinois variant of regula falsi on ``log(error / accuracy)`` in ``log h``, to 1e-13
    relative."""
    scan, k, found = _first_excess(lam, decaying, accuracy)
    steps = scan[:, -1].copy()
    if not np.any(found):
        return steps
    rows, k = np.nonzero(found)[0], k[found]
    z = lam[rows]

    def excess(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.log(np.maximum(_period_errors(np.exp(x), z), 1e-300) / accuracy)

    lo, hi = np.log(scan[rows, k - 1]), np.log(scan[rows, k])
    f_lo, f_hi = excess(lo), excess(hi)
    kept = np.zeros(rows.shape, dtype=np.int8)  # +1: the lower end stayed at the last step, -1: the upper
    x = lo
    for _ in range(100):
        x = np.where(f_hi > f_lo, (lo * f_hi - hi * f_lo) / (f_hi - f_lo), 0.5 * (lo + hi))
        fx = excess(x)
        right = fx > 0.0  # x replaces the upper end
        f_lo = np.where(right & (kept == 1), 0.5 * f_lo, f_lo)  # an end kept twice running: its value halved
        f_hi = np.where(~right & (kept == -1), 0.5 * f_hi, f_hi)
        lo, f_lo = np.where(right, lo, x), np.where(right, f_lo, fx)
        hi, f_hi = np.where(right, x, hi), np.where(right, fx, f_hi)
        kept = np.where(right, 1, -1).astype(np.int8)
        if np.all((hi - lo <= 1e-13) | (np.abs(fx) <= 1e-13)):
            break
    steps[rows] = np.exp(x)
    return steps


def _too_coarse(h: float, lam: _ComplexArray, decaying: NDArray[np.bool_], accuracy: float) -> NDArray[np.bool_]:
    """Whether a step ``h`` [s] is past each eigenvalue's accurate step, decided as
    :func:`_accurate_steps` finds it without the root: past the bound, past the first
    scan step that errs, or inside the cell below it and erring (no scan for a step that
    errs by less than :data:`MONOTONE_ERROR`)."""
    error = _period_errors(h, lam)
    # Below an error of MONOTONE_ERROR no smaller step errs more: such a step needs no scan.
    coarse = ~((error <= min(accuracy, MONOTONE_ERROR)) & (h <= _accuracy_bounds(lam, decaying)))
    if np.any(coarse):
        scan, k, found = _first_excess(lam[coarse], decaying[coarse], accuracy)
        rows = np.arange(k.shape[0])
        inside = (h > scan[rows, k - 1]) & ~(error[coarse] <= accuracy)
        coarse[coarse] = np.where(found, (h >= scan[rows, k]) | inside, h > scan[:, -1])
    return coarse


@dataclass(frozen=True)
class TimeStepAdvice:
    """Fixed-step RK4 advice for an arm about a pose.

    Attributes:
        q: The pose [rad].
        max_stable_step: Largest stable RK4 step [s] (``inf`` if no oscillating or
            decaying mode).
        accurate_step: Largest step [s] below which every step meets ``accuracy`` on
            every mode.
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


def _accuracy(accuracy: float) -> float:
    accuracy = positive(accuracy, "accuracy")
    if accuracy >= 1.0:
        raise StateError(f"accuracy must be < 1 (a relative error), got {accuracy!r}", name="accuracy")
    return accuracy


def _modes(
    eigenvalues: _ComplexArray,
) -> tuple[_ComplexArray, NDArray[np.bool_], NDArray[np.intp], NDArray[np.float64]]:
    """Of the rows ``eigenvalues (P, n)`` [1/s]: the eigenvalues that set a step, whether
    each decays (or oscillates), the row of each, and each row's fastest frequency [Hz].

    Those smaller than 1e-12 of their row's largest (at least 1) set none; of a conjugate
    pair only the upper member is kept (``|R(conj z)| = |R(z)|``: a real matrix's
    eigenvalues come in exact pairs, which halves the work); a lower member given without
    its conjugate is kept."""
    size = np.abs(eigenvalues)
    biggest = size.max(axis=1, initial=0.0)
    lower = eigenvalues.imag < 0.0
    paired = (np.conj(eigenvalues)[:, :, np.newaxis] == eigenvalues[:, np.newaxis, :]).any(axis=2)
    sets_a_step = (size > 1e-12 * np.maximum(1.0, biggest)[:, np.newaxis]) & ~(lower & paired)
    lam = eigenvalues[sets_a_step]
    return lam, lam.real <= 1e-9 * np.abs(lam), np.nonzero(sets_a_step)[0], biggest / (2 * math.pi)


def advice_from_eigenvalues(eigenvalues: ArrayLike, accuracy: float = 1e-3,
                            q: ArrayLike | None = None) -> TimeStepAdvice:
    """:class:`TimeStepAdvice` for a linear system with these eigenvalues [1/s]."""
    accuracy = _accuracy(accuracy)
    lam, decaying, _, fastest = _modes(np.asarray(eigenvalues, dtype=complex).reshape(1, -1))
    stable, limiting = math.inf, None
    if np.any(decaying):
        radii = _stability_radii(_left_of_the_axis(lam[decaying])) / np.abs(lam[decaying])
        j = int(np.argmin(radii))
        stable, limiting = float(radii[j]), complex(lam[decaying][j])
    accurate = float(np.min(_accurate_steps(lam, decaying, accuracy), initial=math.inf))
    return TimeStepAdvice(
        q=np.zeros(0) if q is None else np.asarray(q, dtype=float), max_stable_step=stable,
        accurate_step=min(accurate, stable), accuracy=accuracy, fastest_frequency_hz=float(fastest[0]),
        limiting_eigenvalue=limiting,
    )


def time_step_advice(arm: Arm, q: ArrayLike | None = None, accuracy: float = 1e-3) -> TimeStepAdvice:
    """RK4 step advice about the rest pose ``q`` [rad] (default: the springs' rest angles)."""
    q = arm.rest_angles.copy() if q is None else joint_vector(q, "q", arm.joint_names)
    return advice_from_eigenvalues(np.linalg.eigvals(rest_state_matrices(arm, q[np.newaxis])[0]), accuracy, q)


#: Poses of a batch that :func:`check_time_step` linearises about: it is a warning for
#: a coarse step, not a proof, and it runs on every simulate_batch.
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
    accuracy = _accuracy(accuracy)
    eigenvalues = np.linalg.eigvals(rest_state_matrices(arm, poses)).astype(complex)  # (P, 2 nv)
    lam, decaying, owner, _ = _modes(eigenvalues)
    coarse = _too_coarse(dt, lam, decaying, accuracy)
    coarse[decaying] |= _unstable(dt, lam[decaying])
    flagged = [advice_from_eigenvalues(eigenvalues[p], accuracy, poses[p]) for p in np.unique(owner[coarse])]
    if not flagged:
        return
    worst = min(flagged, key=lambda a: a.accurate_step)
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
