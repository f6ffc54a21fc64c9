"""The planar two-link chain's compiled kernels: its state derivative (the equations of
:mod:`twolink_pin.model.planar` on scalars) and the solvers that call it.

The derivative does the operations of :func:`twolink_pin.model.planar.accelerations` in the
same order, so both give the same bits on the same machine (tested).

Every kernel that calls :func:`derivative` lives in this file: numba's on-disk cache
is keyed on the file of the function compiled, so a kernel in another file would keep
a stale copy of the derivative after an edit here.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, NamedTuple

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...model.parameters import TwoLinkParameters
from ...model.planar import FIELDS, INDEX, PlanarTwoLink
from ..tableaus import FIXED_STEP, NystromRule
from ._cache import CACHE

if TYPE_CHECKING:
    from ...model.arm import Arm

#: Length of the packed constants (the fields of :class:`~twolink_pin.model.planar.PlanarTwoLink`).
N_PACKED = len(FIELDS)
#: Where the kernels find the damping of each joint (the dissipated-energy ledger).
_D1, _D2 = INDEX["d1"], INDEX["d2"]


def packed_arm(arm: Arm) -> NDArray[np.float64]:
    """The packed constants of a planar two-link :class:`~twolink_pin.model.arm.Arm`
    (:attr:`~twolink_pin.model.arm.Arm.planar`, derived from its model)."""
    planar = arm.planar
    assert planar is not None, "callers check arm.is_planar_two_link"
    return planar.packed()


def packed_parameters(
    p: TwoLinkParameters,
    *,
    stiffness: ArrayLike | None = None,
    rest_angle: ArrayLike | None = None,
    damping: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """:meth:`~twolink_pin.model.planar.PlanarTwoLink.from_parameters` as the array the kernels take."""
    return PlanarTwoLink.from_parameters(p, stiffness=stiffness, rest_angle=rest_angle, damping=damping).packed()


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", inline="always")
def _mass(c, cos2):  # noqa: ANN001, ANN202
    """``(m11, m12, det)`` of the mass matrix in θ-coordinates at ``cos(θ2 + δ)``."""
    m11 = c[0] + 2.0 * c[1] * cos2
    m12 = c[2] + c[1] * cos2
    return m11, m12, m11 * c[2] - m12 * m12


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", inline="always")
def _solve(c, m11, m12, det, f1, f2):  # noqa: ANN001, ANN202
    """``S M_θ^-1 f`` [rad/s^2] for the generalised force ``f`` in θ-coordinates."""
    b, s = c[2], c[4]
    return (b * f1 - m12 * f2) / det, s * ((m11 * f2 - m12 * f1) / det)


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", inline="always")
def _accelerations(c, q1, q2, v1, v2, cos2, sin2, cos12, cos1):  # noqa: ANN001, ANN202
    """``(q1'', q2'', m11, m12, det)`` of the general form without a torque, given its
    four trigonometric values ``cos, sin (θ2 + δ)``, ``cos (q1 + θ2 + φ2)`` and
    ``cos (q1 + φ1)``: the operations of :func:`twolink_pin.model.planar.accelerations`.
    ``c``: the packed constants (an array or a tuple)."""
    a, s, g1, g2 = c[1], c[4], c[5], c[7]
    k1, k2, r1, r2, d1, d2 = c[10], c[11], c[12], c[13], c[14], c[15]
    w2 = s * v2
    h = a * sin2
    m11, m12, det = _mass(c, cos2)
    g12 = g2 * cos12
    rhs1 = h * (2.0 * v1 * w2 + w2 * w2) - g1 * cos1 - g12 - k1 * (q1 - r1) - d1 * v1
    rhs2 = -h * v1 * v1 - g12 - s * k2 * (q2 - r2) - s * d2 * v2
    a1, a2 = _solve(c, m11, m12, det, rhs1, rhs2)
    return a1, a2, m11, m12, det


@numba.njit(cache=CACHE, nogil=True, error_model="numpy")
def derivative(c: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """``out = dx/dt`` for ``x = [q1, q2, q1', q2']`` and packed constants ``c`` (the
    fields of :class:`~twolink_pin.model.planar.PlanarTwoLink`, in order): the operations of
    :func:`twolink_pin.model.planar.accelerations`, with libm's sin and cos."""
    delta, s, phi1, phi2 = c[3], c[4], c[6], c[8]
    q1, q2 = x[0], x[1]
    t2 = s * q2
    a1, a2, _m11, _m12, _det = _accelerations(c, q1, q2, x[2], x[3], math.cos(t2 + delta), math.sin(t2 + delta),
                                              math.cos(q1 + t2 + phi2), math.cos(q1 + phi1))
    out[0] = x[2]
    out[1] = x[3]
    out[2] = a1
    out[3] = a2


def packed_printed(p: TwoLinkParameters) -> NDArray[np.float64]:
    """The constants of :func:`derivative_printed`: (m1, m2, l1, lc1, lc2, I1, I2, g)."""
    return np.array([p.m1, p.m2, p.l1, p.lc1, p.lc2, p.I1, p.I2, p.g], dtype=np.float64)


@numba.njit(cache=CACHE, nogil=True, error_model="numpy")
def derivative_printed(c: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """The paper's eqs. (14)-(15) as printed (stray m2 of erratum 2), no springs: their one
    copy (:func:`twolink_pin.reproduce.forensics.printed_state_derivative` calls it). It is
    not a case of :func:`derivative` (M11's cos q2 term has 2 m2^2 l1 lc2 where M12's has
    m2 l1 lc2, and the search compares the two floating-point forms), and it lives here,
    not in the reproduction, because the ode45 kernel that calls it must share its file
    (see the module docstring)."""
    m1, m2, l1, lc1, lc2, i1, i2, g = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    q1, q2, v1, v2 = x[0], x[1], x[2], x[3]
    m11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * m2 * l1 * lc2 * math.cos(q2)) + i1 + i2
    m12 = m2 * lc2 * (l1 * math.cos(q2) + lc2) + i2
    m22 = m2 * lc2 * lc2 + i2
    h = m2 * l1 * lc2 * math.sin(q2)
    rhs1 = (2 * h * v1 * v2 + h * v2 * v2 - m1 * g * lc1 * math.cos(q1)
            - m2 * g * (l1 * math.cos(q1) + lc2 * math.cos(q1 + q2)))
    rhs2 = -h * v1 * v1 - m2 * g * lc2 * math.cos(q1 + q2)
    det = m11 * m22 - m12 * m12
    out[0] = v1
    out[1] = v2
    out[2] = (m22 * rhs1 - m12 * rhs2) / det
    out[3] = (m11 * rhs2 - m12 * rhs1) / det


#: Equation forms the compiled solvers know: derived (docs/model.md §2) and printed (the paper).
FORMS = {"derived": 0, "printed": 1}


@numba.njit(cache=CACHE, nogil=True, error_model="numpy")
def derivative_of(form: int, c: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """:func:`derivative` (``form`` 0) or :func:`derivative_printed` (``form`` 1)."""
    if form == 0:
        derivative(c, x, out)
    else:
        derivative_printed(c, x, out)


class ODE45Settings(NamedTuple):
    """The run of :func:`ode45_kernel`: from ``t0`` to ``tfinal`` [s], relative tolerance,
    output points per step, largest step [s], first step [s] (``<= 0``: MATLAB's choice)."""

    t0: float
    tfinal: float
    rtol: float
    refine: int
    hmax: float
    htry: float


class ODE45Tableau(NamedTuple):
    """MATLAB's ode45 tables (:mod:`twolink_pin.simulation.matlab`) as :func:`ode45_kernel` takes them:
    ``nodes (5,)``, ``stage (5, 6)`` weights, the solution's and the error's stage indices
    and weights, and the interpolant ``bi (7, 4)``."""

    nodes: np.ndarray
    stage: np.ndarray
    sol_index: np.ndarray
    sol_weight: np.ndarray
    err_index: np.ndarray
    err_weight: np.ndarray
    bi: np.ndarray


class DOP853Settings(NamedTuple):
    """The run of :func:`dop853_kernel`: to ``t_bound`` [s], tolerances, largest and
    first step [s] (``first_step <= 0``: SciPy's choice), the most evaluations."""

    t_bound: float
    rtol: float
    atol: float
    max_step: float
    first_step: float
    max_nfev: int


#: Status codes of :func:`ode45_kernel`.
FINISHED, TOLERANCE_NOT_MET, NON_FINITE = 0, 1, 2


@numba.njit(cache=CACHE, nogil=True, error_model="numpy")
def _spacing(x: float) -> float:
    x = abs(x)
    return np.nextafter(x, np.inf) - x


@numba.njit(cache=CACHE, nogil=True, error_model="numpy")
def ode45_kernel(  # the tableau comes in as an argument: numba freezes globals at compile time
    form: int, c: np.ndarray, y0: np.ndarray, threshold: np.ndarray, settings: ODE45Settings, tableau: ODE45Tableau,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, int, int, int]:
    """The loop of :func:`twolink_pin.simulation.matlab.ode45` (see :mod:`.ode45`); returns
    ``(t, y, h_steps, nsteps, nfailed, nfevals, status)``."""
    t0, tfinal, rtol, refine, hmax, htry = settings
    _nodes, stage, sol_index, sol_weight, err_index, err_weight, bi = tableau
    neq = 4
    tdir = 1.0 if tfinal > t0 else -1.0
    f = np.zeros((7, neq))
    y = y0.copy()
    t = t0
    derivative_of(form, c, y, f[0])
    nfevals, nsteps, nfailed = 1, 0, 0
    hmin = 16.0 * _spacing(t)
    if htry > 0.0:
        absh = min(hmax, max(hmin, htry))
    else:
        absh = min(hmax, abs(tfinal - t0))
        rh = 0.0
        for i in range(neq):
            rh = max(rh, abs(f[0, i]) / max(abs(y[i]), threshold[i]))
        rh = rh / (0.8 * rtol**0.2)
        if absh * rh > 1.0:
            absh = 1.0 / rh
        absh = max(absh, hmin)
    cap = 1024
    t_out = np.empty(cap * refine + 1)
    y_out = np.empty((cap * refine + 1, neq))
    h_steps = np.empty(cap)
    t_out[0] = t
    y_out[0] = y
    n_out = 1
    ystage = np.empty(neq)
    ynew = np.empty(neq)
    status = FINISHED
    err = 0.0
    done = False
    while not done:
        hmin = 16.0 * _spacing(t)
        absh = min(hmax, max(hmin, absh))
        h = tdir * absh
        if 1.1 * absh >= abs(tfinal - t):
            h = tfinal - t
            absh = abs(h)
            done = True
        nofailed = True
        while True:
            for k in range(5):
                for i in range(neq):
                    a = stage[k, 0] * f[0, i]
                    for j in range(1, k + 1):
                        a = a + stage[k, j] * f[j, i]
                    ystage[i] = y[i] + h * a
                derivative_of(form, c, ystage, f[k + 1])
            tnew = tfinal if done else t + h
            h = tnew - t
            for i in range(neq):
                a = sol_weight[0] * f[sol_index[0], i]
                for j in range(1, sol_index.size):
                    a = a + sol_weight[j] * f[sol_index[j], i]
                ynew[i] = y[i] + h * a
            derivative_of(form, c, ynew, f[6])
            nfevals += 6
            err = 0.0
            finite = True
            for i in range(neq):
                e = err_weight[0] * f[err_index[0], i]
                for j in range(1, err_index.size):
                    e = e + err_weight[j] * f[err_index[j], i]
                if not math.isfinite(e) or not math.isfinite(ynew[i]):
                    finite = False
                err = max(err, abs(e) / max(max(abs(y[i]), abs(ynew[i])), threshold[i]))
            if not finite:
                status = NON_FINITE
                done = True
                break
            err = absh * err
            if err <= rtol:
                break
            nfailed += 1
            if absh <= hmin:
                status = TOLERANCE_NOT_MET
                done = True
                break
            if nofailed:
                nofailed = False
                absh = max(hmin, absh * max(0.1, 0.8 * (rtol / err) ** 0.2))
            else:
                absh = max(hmin, 0.5 * absh)
            h = tdir * absh
            done = False
        if status != FINISHED:
            break
        if nsteps == cap:
            cap *= 2
            grown_t = np.empty(cap * refine + 1)
            grown_t[:n_out] = t_out[:n_out]
            grown_y = np.empty((cap * refine + 1, neq))
            grown_y[:n_out] = y_out[:n_out]
            grown_h = np.empty(cap)
            grown_h[:nsteps] = h_steps[:nsteps]
            t_out, y_out, h_steps = grown_t, grown_y, grown_h
        h_steps[nsteps] = h
        nsteps += 1
        for r in range(1, refine):  # ntrp45 at s = r / refine
            tref = t + (tnew - t) * (r / refine)
            s = (tref - t) / h
            powers = np.array([s, s * s, s * s * s, s * s * s * s])
            for i in range(neq):
                total = 0.0
                for m in range(4):
                    coeff = 0.0
                    for j in range(7):
                        coeff += f[j, i] * (h * bi[j, m])
                    total += coeff * powers[m]
                y_out[n_out, i] = y[i] + total
            t_out[n_out] = tref
            n_out += 1
        t_out[n_out] = tnew
        y_out[n_out] = ynew
        n_out += 1
        if done:
            break
        if nofailed:
            temp = 1.25 * (err / rtol) ** 0.2
            absh = absh / temp if temp > 0.2 else 5.0 * absh
        t = tnew
        y[:] = ynew
        f[0] = f[6]
    return t_out[:n_out], y_out[:n_out], h_steps[:nsteps], nsteps, nfailed, nfevals, status


# ---------------------------------------------------------------------------------------
# sin and cos in lanes: plain arithmetic that LLVM vectorises (libm's calls do not, and
# numba's SVML route needs an llvmlite built with it).  Range reduction to
# r = x - j pi/2, |r| <= pi/4, with pi/2 in three parts (Cody and Waite; Cephes' split of
# pi/4, doubled): j P1 and j P2 are exact for |j| < 2^30, so x - j P1 - j P2 is exact and
# only j P3 and the last subtraction round.  Then Cephes' minimax polynomials of sin and
# cos on [-pi/4, pi/4] and the quadrant j mod 4 by selects.  Measured against libm
# (tests/test_lane_trig.py): at most 2.5e-16 absolute (about 1 ulp of 1) for
# |x| <= LANE_TRIG_BOUND; past it a caller must use libm (the reduction is not exact).

#: Largest |x| [rad] that :func:`lane_sincos` reduces exactly (2^29: |j| < 2^29 < 2^30).
LANE_TRIG_BOUND = 536870912.0
_TWO_OVER_PI = 0.63661977236758134308
_PIO2_1, _PIO2_2, _PIO2_3 = 1.570796251296997, 7.549789415861596e-08, 5.390302858158119e-15
_S1, _S2, _S3 = 1.58962301576546568060e-10, -2.50507477628578072866e-8, 2.75573136213857245213e-6
_S4, _S5, _S6 = -1.98412698295895385996e-4, 8.33333333332211858878e-3, -1.66666666666666307295e-1
_C1, _C2, _C3 = -1.13585365213876817300e-11, 2.08757008419747316778e-9, -2.75573141792967388112e-7
_C4, _C5, _C6 = 2.48015872888517045348e-5, -1.38888888888730564116e-3, 4.16666666666665929218e-2


_ROUNDER = 6755399441055744.0  # 1.5 2^52: x + it - it is x rounded to an integer, for |x| < 2^51


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", inline="always")
def lane_floor(x: float) -> float:
    """``floor(x)`` as arithmetic and selects (numba's ``np.floor`` is a call to libm,
    which stops the vectoriser); NaN stays NaN."""
    rounded = (x + _ROUNDER) - _ROUNDER
    below = rounded - 1.0 if rounded > x else rounded
    return x if abs(x) >= 2251799813685248.0 else below  # 2^51: x is an integer already


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", inline="always")
def lane_sincos(x: float) -> tuple[float, float]:
    """``(sin x, cos x)`` without a branch or a call, for ``|x| <= LANE_TRIG_BOUND``
    (NaN and infinity give NaN, as libm)."""
    j = lane_floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - j * _PIO2_1) - j * _PIO2_2) - j * _PIO2_3
    z = r * r
    sin_r = r + r * z * (((((_S1 * z + _S2) * z + _S3) * z + _S4) * z + _S5) * z + _S6)
    cos_r = 1.0 - 0.5 * z + z * z * (((((_C1 * z + _C2) * z + _C3) * z + _C4) * z + _C5) * z + _C6)
    quadrant = j - 4.0 * lane_floor(0.25 * j)  # 0, 1, 2, 3
    odd = (quadrant == 1.0) | (quadrant == 3.0)
    sin_x = cos_r if odd else sin_r
    cos_x = sin_r if odd else cos_r
    sin_x = -sin_x if quadrant >= 2.0 else sin_x
    cos_x = -cos_x if (quadrant == 1.0) | (quadrant == 2.0) else cos_x
    return sin_x, cos_x


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", fastmath={"contract"})
def lane_sincos_array(x, sin_out, cos_out):  # noqa: ANN001, ANN201
    """:func:`lane_sincos` of each entry of ``x``, fused multiply-adds allowed as in a
    kernel on lanes (tests and the assembly check: this loop vectorises)."""
    for i in range(x.size):
        sin_out[i], cos_out[i] = lane_sincos(x[i])


# ---------------------------------------------------------------------------------------
# Fixed-step batch kernels: the rules of twolink_pin.simulation.tableaus.FIXED_STEP (as
# twolink_pin.simulation.batch.integrators steps them), LANES motions at a time, with the
# sweeps' observers in the same loop.

#: The fixed-step methods of the batch kernels, by name (the rules the kernels take).
BATCH_METHODS = FIXED_STEP


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", inline="always")
def torque_acceleration(c: np.ndarray, q2: float, tau1: float, tau2: float) -> tuple[float, float]:
    """``S M_θ^-1 S tau`` [rad/s^2]: what an input torque ``tau`` [N m] adds to the
    acceleration of :func:`derivative` (the same mass matrix, inverse written out)."""
    m11, m12, det = _mass(c, math.cos(c[4] * q2 + c[3]))
    return _solve(c, m11, m12, det, tau1, c[4] * tau2)


@numba.njit(cache=CACHE, nogil=True, error_model="numpy")
def accelerations(c, q, v, tau, out):  # noqa: ANN001, ANN201
    """Joint accelerations ``out (b, 2)`` [rad/s^2] of the states ``q, v (b, 2)`` under the
    torques ``tau`` [N m], ``(b, 2)`` (one per motion) or ``(0, 2)`` (none): :func:`derivative`
    plus :func:`torque_acceleration`."""
    x = np.empty(4)
    dx = np.empty(4)
    for i in range(q.shape[0]):
        x[0], x[1], x[2], x[3] = q[i, 0], q[i, 1], v[i, 0], v[i, 1]
        derivative(c, x, dx)
        if tau.shape[0] > 0:
            t1, t2 = torque_acceleration(c, x[1], tau[i, 0], tau[i, 1])
            dx[2] += t1
            dx[3] += t2
        out[i, 0] = dx[2]
        out[i, 1] = dx[3]


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", inline="always")
def energies(c, q1, q2, v1, v2):  # noqa: ANN001, ANN201
    """Kinetic, gravity, spring and total energy [J] of one state (the equations of
    :mod:`twolink_pin.model.planar`, packed constants)."""
    m11_0, a, b, delta, s, g1, phi1, g2, phi2, v0 = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9]
    k1, k2, r1, r2 = c[10], c[11], c[12], c[13]
    t2, w2 = s * q2, s * v2
    cos2 = math.cos(t2 + delta)
    kinetic = 0.5 * ((m11_0 + 2.0 * a * cos2) * v1 * v1 + 2.0 * (b + a * cos2) * v1 * w2 + b * w2 * w2)
    gravity = v0 + g1 * math.sin(q1 + phi1) + g2 * math.sin(q1 + t2 + phi2)
    spring = 0.5 * (k1 * (q1 - r1) ** 2 + k2 * (q2 - r2) ** 2)
    return kinetic, gravity, spring, kinetic + gravity + spring


@numba.njit(cache=CACHE, nogil=True, error_model="numpy")
def energy_rows(c, q, v, out):  # noqa: ANN001, ANN201
    """:func:`energies` of the states ``q, v (b, 2)`` into ``out (4, b)`` [J]."""
    for i in range(q.shape[0]):
        out[0, i], out[1, i], out[2, i], out[3, i] = energies(c, q[i, 0], q[i, 1], v[i, 0], v[i, 1])


@numba.njit(cache=CACHE, nogil=True, error_model="numpy")
def _record(c, i, s, x, w, out, dissipating, working):  # noqa: ANN001, ANN202
    """Sample ``s`` of motion ``i`` into ``out`` (see :func:`integrate_batch_parallel`):
    state, energies, the ledger's rows that run (an output row never written stays
    untouched zeros, which take no memory), and whether it is still finite."""
    q_out, v_out, e_out, w_out, finite = out
    q_out[s, i, 0], q_out[s, i, 1] = x[0], x[1]
    v_out[s, i, 0], v_out[s, i, 1] = x[2], x[3]
    e_out[0, s, i], e_out[1, s, i], e_out[2, s, i], e_out[3, s, i] = energies(c, x[0], x[1], x[2], x[3])
    if dissipating:
        w_out[0, s, i] = w[0]
    if working:
        w_out[1, s, i] = w[1]
    for j in range(4):
        if not math.isfinite(x[j]):
            finite[i] = False


#: Columns of the observer state, one row a motion: the time [s], absolute angles
#: [rad] and turns of the last step, the first flip times [s] and the peak speeds [rad/s].
OBSERVER_COLUMNS = 9
_PREV_T, _PREV_THETA, _PREV_LEVEL, _FLIP, _PEAK = 0, 1, 3, 5, 7
#: The first column of each: ``prev_t`` one column, the others one per link.
OBSERVER_LAYOUT = {"prev_t": _PREV_T, "prev_theta": _PREV_THETA, "prev_level": _PREV_LEVEL, "flip_time": _FLIP,
                   "peak_velocity": _PEAK}


#: Motions the batch kernels step together in SIMD lanes (8 doubles: one AVX-512 register).
LANES = 8


#: Most stages of a rule the lane kernel takes (RK4's 4).
MAX_STAGES = 4


def lane_weights(method: str, h: float) -> tuple[float, ...]:
    """The weights of ``method``'s rule scaled by the step ``h`` [s]
    (:meth:`NystromRule.scaled`) as the lane kernel reads them, ``c (4), a_bar (6), a (6),
    b (4), b_bar (4)`` in one flat tuple (the lower triangles row by row, zeros past the
    rule's stages; flat: a nested tuple does not pass into numba's parallel loop)."""
    r = _four_stages(method).scaled(h)
    return tuple(np.concatenate([r.c, r.a_bar[_LOWER], r.a[_LOWER], r.b, r.b_bar]).tolist())


_LOWER = np.tril_indices(MAX_STAGES, -1)


@functools.cache
def _four_stages(method: str) -> NystromRule:
    """``method``'s rule with stages of zero weight up to :data:`MAX_STAGES`."""
    rule = FIXED_STEP[method]
    pad = MAX_STAGES - rule.b.size
    assert pad >= 0 and rule.c[0] == 0.0, "the lane kernel takes explicit rules of at most 4 stages"
    c, a, a_bar, b, b_bar = (np.pad(x, (0, pad)) for x in (rule.c, rule.a, rule.a_bar, rule.b, rule.b_bar))
    return NystromRule(c, a, a_bar, b, b_bar, rule.order)


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", inline="always")
def _lane_rates(k, q1, q2, v1, v2, tau1, tau2, libm):  # noqa: ANN001, ANN202
    """``(q1'', q2'', damping power, torque power, wild)`` of one lane under its torque:
    :func:`_accelerations` plus ``M^-1 tau``, and ``v^T D v``, ``tau^T v`` [W]; sin and cos
    by :func:`lane_sincos`, or libm's with ``libm`` (a constant at each call, so the branch
    folds away); ``wild`` when an angle is past :data:`LANE_TRIG_BOUND`."""
    s = k[4]
    t2 = s * q2
    x2, x12, x1 = t2 + k[3], q1 + t2 + k[8], q1 + k[6]
    if libm:
        sin2, cos2, cos12, cos1 = math.sin(x2), math.cos(x2), math.cos(x12), math.cos(x1)
    else:
        sin2, cos2 = lane_sincos(x2)
        cos12 = lane_sincos(x12)[1]
        cos1 = lane_sincos(x1)[1]
    a1, a2, m11, m12, det = _accelerations(k, q1, q2, v1, v2, cos2, sin2, cos12, cos1)
    u1, u2 = _solve(k, m11, m12, det, tau1, s * tau2)
    wild = (abs(x2) > LANE_TRIG_BOUND) | (abs(x12) > LANE_TRIG_BOUND) | (abs(x1) > LANE_TRIG_BOUND)
    return a1 + u1, a2 + u2, k[14] * (v1 * v1) + k[15] * (v2 * v2), tau1 * v1 + tau2 * v2, wild


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", inline="always")
def _step_lane(k, w, h, x, u, lane, libm):  # noqa: ANN001, ANN202
    """One step ``h`` [s] of a rule of at most 4 stages at ``lane`` of ``x`` (rows q1, q2,
    q1', q2', dissipated, work of LANES each, in place; ``u`` the torques' 2 rows): the
    equations of :class:`~twolink_pin.simulation.tableaus.NystromRule`, the sums in stage
    order as :func:`twolink_pin.simulation.batch.integrators.nystrom_step` (their zero
    weights included: ``x + 0 A`` is ``x``).  ``w = (c, a_bar, a, b, b_bar)`` scaled by
    ``h`` (:func:`lane_weights`).  Returns whether an angle was past :data:`LANE_TRIG_BOUND`.

    Always 4 stages: a rule of fewer (Euler, midpoint) has zero weights for the rest and
    takes RK4's time.  Measured in one run (B 2000, 1 ms, 1000 steps, one thread, ns per
    motion-step): 35 for every method, against the hand-written kernels' 34 (RK4 on lanes),
    144 (midpoint), 72 (Euler), 80 (symplectic Euler; one motion at a time, libm).  A copy
    of this body per number of stages (1, 2, 4) took 204 s to compile the step alone; a
    loop over the lanes per stage, the stages' rates in memory, 7 s but 1.35x the time for
    RK4."""
    c, ab, a, b, bb = w
    q1, q2, v1, v2 = x[lane], x[LANES + lane], x[2 * LANES + lane], x[3 * LANES + lane]
    tau1, tau2 = u[lane], u[LANES + lane]
    e1, e2, pe, re, we = _lane_rates(k, q1, q2, v1, v2, tau1, tau2, libm)  # c[0] = 0 (lane_weights)
    f1, f2, pf, rf, wf = _lane_rates(k, q1 + c[1] * v1 + ab[0] * e1, q2 + c[1] * v2 + ab[0] * e2,
                                     v1 + a[0] * e1, v2 + a[0] * e2, tau1, tau2, libm)
    g1, g2, pg, rg, wg = _lane_rates(k, q1 + c[2] * v1 + ab[1] * e1 + ab[2] * f1,
                                     q2 + c[2] * v2 + ab[1] * e2 + ab[2] * f2,
                                     v1 + a[1] * e1 + a[2] * f1, v2 + a[1] * e2 + a[2] * f2, tau1, tau2, libm)
    j1, j2, pj, rj, wj = _lane_rates(k, q1 + c[3] * v1 + ab[3] * e1 + ab[4] * f1 + ab[5] * g1,
                                     q2 + c[3] * v2 + ab[3] * e2 + ab[4] * f2 + ab[5] * g2,
                                     v1 + a[3] * e1 + a[4] * f1 + a[5] * g1,
                                     v2 + a[3] * e2 + a[4] * f2 + a[5] * g2, tau1, tau2, libm)
    x[lane] = q1 + h * v1 + bb[0] * e1 + bb[1] * f1 + bb[2] * g1 + bb[3] * j1
    x[LANES + lane] = q2 + h * v2 + bb[0] * e2 + bb[1] * f2 + bb[2] * g2 + bb[3] * j2
    x[2 * LANES + lane] = v1 + b[0] * e1 + b[1] * f1 + b[2] * g1 + b[3] * j1
    x[3 * LANES + lane] = v2 + b[0] * e2 + b[1] * f2 + b[2] * g2 + b[3] * j2
    x[4 * LANES + lane] = x[4 * LANES + lane] + b[0] * pe + b[1] * pf + b[2] * pg + b[3] * pj
    x[5 * LANES + lane] = x[5 * LANES + lane] + b[0] * re + b[1] * rf + b[2] * rg + b[3] * rj
    return we | wf | wg | wj




@numba.njit(cache=CACHE, nogil=True, error_model="numpy", inline="always")
def _observe_lanes(o, t, x, flips, peaks, width):  # noqa: ANN001, ANN202
    """The step observer after a step that reached time ``t`` [s], on the lanes' observer
    state ``o`` (:data:`OBSERVER_COLUMNS` rows of LANES), as selects: the first time each
    link's absolute angle crosses pi/2 + 2 pi n, by linear interpolation in time, and the
    peak ``|v|`` (NaN wins, as in ``np.maximum``); the operations of
    ``twolink_pin.simulation.batch.observers.StepObserver``."""
    if peaks:
        for lane in range(width):
            for j in range(2):
                speed, peak = abs(x[(2 + j) * LANES + lane]), o[(_PEAK + j) * LANES + lane]
                o[(_PEAK + j) * LANES + lane] = speed if (speed > peak) | (speed != speed) else peak
    if flips:
        for lane in range(width):
            prev_t = o[_PREV_T * LANES + lane]
            for j in range(2):
                theta = x[lane] if j == 0 else x[lane] + x[LANES + lane]
                level = lane_floor((theta - 0.5 * math.pi) / (2.0 * math.pi))
                prev, n_prev = o[(_PREV_THETA + j) * LANES + lane], o[(_PREV_LEVEL + j) * LANES + lane]
                flip = o[(_FLIP + j) * LANES + lane]
                top = 0.5 * math.pi + 2.0 * math.pi * (n_prev + 1.0 if theta > prev else n_prev)
                crossed = (level != n_prev) & (flip != flip)
                at = prev_t + (top - prev) / (theta - prev) * (t - prev_t)
                o[(_FLIP + j) * LANES + lane] = at if crossed else flip
                o[(_PREV_LEVEL + j) * LANES + lane] = level
                o[(_PREV_THETA + j) * LANES + lane] = theta
            o[_PREV_T * LANES + lane] = t


@numba.njit(cache=CACHE, nogil=True, error_model="numpy")
def _record_lanes(c, first, n, s, x, out, dissipating, working):  # noqa: ANN001, ANN202
    """:func:`_record` of the block's ``n`` motions from ``first`` (energies with libm)."""
    y, w = np.empty(4), np.empty(2)
    for lane in range(n):
        for j in range(4):
            y[j] = x[j * LANES + lane]
        w[0], w[1] = x[4 * LANES + lane], x[5 * LANES + lane]
        _record(c, first + lane, s, y, w, out, dissipating, working)


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", inline="always")
def _lanes(first, stop, c, weights, run, q0, v0, tau, observer, out, libm):  # noqa: ANN001, ANN202
    """Motions ``first .. min(stop, first + LANES) - 1`` (see
    :func:`integrate_batch_parallel`) in SIMD lanes, :func:`lane_sincos` for sin and cos
    (libm's with ``libm``); spare lanes repeat the last motion, their results dropped.
    Returns False, the observer untouched, when an angle passed :data:`LANE_TRIG_BOUND`
    (the caller then runs the block again on libm, :func:`integrate_lanes_libm`).  Fused multiply-adds allowed
    (``contract``), nothing else of fastmath: NaN and infinity keep their meaning."""
    steps, stride, t_final, dissipating, flips, peaks = run
    # LANES, but not a constant to LLVM: it unrolls a loop of a constant 8 before its
    # vectoriser sees it (measured: scalar code, 10x slower)
    width = int(stride > 0) * LANES
    h = t_final / steps
    k = (c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11], c[12], c[13], c[14], c[15])
    w = (weights[0:4], weights[4:10], weights[10:16], weights[16:20], weights[20:24])
    n = min(LANES, stop - first)
    x, u, o = np.zeros(6 * LANES), np.zeros(2 * LANES), np.zeros(OBSERVER_COLUMNS * LANES)
    working = tau.shape[0] > 0
    observed = flips or peaks
    for lane in range(LANES):
        i = first + min(lane, n - 1)
        x[lane], x[LANES + lane], x[2 * LANES + lane], x[3 * LANES + lane] = q0[i, 0], q0[i, 1], v0[i, 0], v0[i, 1]
        if working:
            u[lane], u[LANES + lane] = tau[i, 0], tau[i, 1]
        if observed:
            for j in range(OBSERVER_COLUMNS):
                o[j * LANES + lane] = observer[i, j]
    _record_lanes(c, first, n, 0, x, out, dissipating, working)
    for s in range(1, steps // stride + 1):
        for step in range((s - 1) * stride + 1, s * stride + 1):
            wild = False
            for lane in range(width):  # one loop that LLVM vectorises
                wild |= _step_lane(k, w, h, x, u, lane, libm)
            if wild and not libm:
                return False
            if observed:
                _observe_lanes(o, t_final * step / steps, x, flips, peaks, width)
        _record_lanes(c, first, n, s, x, out, dissipating, working)
    if observed:
        for lane in range(n):
            for j in range(OBSERVER_COLUMNS):
                observer[first + lane, j] = o[j * LANES + lane]
    return True


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", fastmath={"contract"})
def integrate_lanes(first, stop, c, weights, run, q0, v0, tau, observer, out):  # noqa: ANN001, ANN201
    """:func:`_lanes` with :func:`lane_sincos`: False when an angle passed its range."""
    return _lanes(first, stop, c, weights, run, q0, v0, tau, observer, out, False)


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", fastmath={"contract"})
def integrate_lanes_libm(first, stop, c, weights, run, q0, v0, tau, observer, out):  # noqa: ANN001, ANN201
    """:func:`_lanes` with libm's sin and cos (a function of its own: in one function with
    :func:`integrate_lanes`, the first compile took several times as long)."""
    return _lanes(first, stop, c, weights, run, q0, v0, tau, observer, out, True)


@numba.njit(cache=CACHE, nogil=True, error_model="numpy")
def _block(first, stop, c, weights, run, q0, v0, tau, observer, out):  # noqa: ANN001, ANN202
    """:func:`integrate_lanes`, or where it met an angle past its sin and cos's range, the
    block again on libm's (it rewrites every sample from the first)."""
    if not integrate_lanes(first, stop, c, weights, run, q0, v0, tau, observer, out):
        for i in range(first, min(stop, first + LANES)):
            out[4][i] = True
        integrate_lanes_libm(first, stop, c, weights, run, q0, v0, tau, observer, out)


@numba.njit(cache=CACHE, nogil=True, error_model="numpy")
def integrate_batch(start, stop, c, weights, run, q0, v0, tau, observer, out):  # noqa: ANN001, ANN201
    """Motions ``start .. stop - 1`` on the calling thread (see :func:`integrate_batch_parallel`)."""
    for first in range(start, stop, LANES):
        _block(first, stop, c, weights, run, q0, v0, tau, observer, out)


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", parallel=True)
def integrate_batch_parallel(start, stop, c, weights, run, q0, v0, tau, observer, out):  # noqa: ANN001, ANN201
    """Motions ``start .. stop - 1`` of a batch, each integrated whole, in parallel over
    blocks of :data:`LANES` motions (:func:`integrate_lanes`).

    ``c``: :func:`packed_parameters`; ``weights``: the method's rule (:func:`lane_weights`);
    ``run = (steps, stride, t_final, dissipating, flips, peaks)``: ``steps`` steps of
    ``t_final / steps`` [s] to ``t_final``, a sample every ``stride`` steps, and whether
    to write the dissipated energy and run the flip and peak observers.  Arrays (B
    motions, S samples): ``q0, v0 (B, 2)`` [rad, rad/s]; ``tau (B, 2)`` [N m] or ``(0, 2)``
    (no torque); ``observer (B, 9)`` (:data:`OBSERVER_COLUMNS`), read and updated in place
    as the NumPy step observer does, when ``flips`` or ``peaks``; ``out = (q, v (S, B, 2),
    energy (4, S, B)`` kinetic, gravity, spring, total [J], ``ledger (2, S, B)``
    dissipated [J] (written when ``dissipating``) and work [J] (written with a torque),
    ``finite (B,)``), cleared when a sample is non-finite.
    """
    for block in numba.prange((stop - start + LANES - 1) // LANES):
        _block(start + block * LANES, stop, c, weights, run, q0, v0, tau, observer, out)


# ---------------------------------------------------------------------------------------
# DOP853 for one motion: SciPy's scipy.integrate.DOP853 step for step (its step-size
# control, initial step, error norm and dense output), on the state
# x = [q1, q2, q1', q2', dissipated, input work] of twolink_pin.simulation.motion.simulate.

#: Status codes of :func:`dop853_kernel`.
DOP_FINISHED, DOP_TOO_SMALL_STEP, DOP_NON_FINITE, DOP_WORK_LIMIT = 0, 1, 2, 3


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", inline="always")
def _ledger_rates(c, x, out):  # noqa: ANN001, ANN202
    """``out = dx/dt`` of the 6-entry state: :func:`derivative`, the damping power
    ``(d1 v1) v1 + (d2 v2) v2`` [W] (``dot(d * v, v)``, as the SciPy path) and no input work."""
    derivative(c, x, out)
    out[4] = (c[_D1] * x[2]) * x[2] + (c[_D2] * x[3]) * x[3]
    out[5] = 0.0
    return math.isfinite(out[2] + out[3])


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", inline="always")
def _rms(x, scale):  # noqa: ANN001, ANN202
    total = 0.0
    for j in range(x.size):
        total += (x[j] / scale[j]) ** 2
    return math.sqrt(total) / math.sqrt(x.size)


@numba.njit(cache=CACHE, nogil=True, error_model="numpy")
def dop853_kernel(c, y0, times, settings, tableau):  # noqa: ANN001, ANN201 -- the tableau is an argument, as for ode45
    """SciPy's DOP853 from t = 0 to ``t_bound`` [s], sampled at ``times`` (sorted, in
    [0, t_bound]) as :func:`twolink_pin.simulation.motion.simulate` samples it: the state at a
    step's end where a time falls on it, else the step's dense output.

    ``settings``: :class:`DOP853Settings`; ``tableau``:
    :class:`twolink_pin.simulation.tableaus.DOP853Tableau`.  ``first_step <= 0`` selects the
    initial step as SciPy does.  Returns ``(samples
    (S, 6), taken, nfev, status, t_status, x_status (6,), f_status (6,))``: the first
    ``taken`` rows of ``samples`` are filled; ``status`` is a ``DOP_*`` code; for
    :data:`DOP_NON_FINITE` and :data:`DOP_WORK_LIMIT`, ``t_status`` [s] is the time of
    the evaluation that met it, ``x_status`` its state and ``f_status`` its derivative.
    """
    t_bound, rtol, atol, max_step, first_step, max_nfev = settings
    a, b, nodes, e3, e5, a_extra, c_extra, dense = tableau
    n = 6
    stages = 12
    k = np.zeros((16, n))
    samples = np.zeros((times.size, n))
    y = y0.copy()
    y_new = np.empty(n)
    stage = np.empty(n)
    scale = np.empty(n)
    err = np.empty(n)
    f = np.empty(n)
    x_status = np.zeros(n)
    f_status = np.zeros(n)
    nfev = 1
    if not _ledger_rates(c, y, f):
        return samples, 0, nfev, DOP_NON_FINITE, 0.0, y.copy(), f.copy()
    taken = 0
    if times.size > 0 and times[0] == 0.0:
        samples[0] = y
        taken = 1
    t = 0.0
    if first_step > 0.0:
        h_abs = first_step
    else:  # scipy.integrate._ivp.common.select_initial_step, order 7
        for j in range(n):
            scale[j] = atol + abs(y[j]) * rtol
        d0 = _rms(y, scale)
        d1 = _rms(f, scale)
        h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
        h0 = min(h0, t_bound)
        for j in range(n):
            stage[j] = y[j] + h0 * f[j]
        nfev += 1
        if nfev > max_nfev:
            return samples, taken, nfev, DOP_WORK_LIMIT, h0, stage.copy(), f_status
        if not _ledger_rates(c, stage, k[1]):
            return samples, taken, nfev, DOP_NON_FINITE, h0, stage.copy(), k[1].copy()
        for j in range(n):
            err[j] = k[1, j] - f[j]
        d2 = _rms(err, scale) / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
        h_abs = min(100.0 * h0, h1, t_bound, max_step)
    exponent = -1.0 / 8.0
    while t != t_bound:
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs > max_step:
            h_abs = max_step
        elif h_abs < min_step:
            h_abs = min_step
        rejected = False
        while True:
            if h_abs < min_step:
                return samples, taken, nfev, DOP_TOO_SMALL_STEP, t, y.copy(), f.copy()
            t_new = t + h_abs
            if t_new - t_bound > 0.0:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            for j in range(n):
                k[0, j] = f[j]
            for s in range(1, stages + 1):  # stage 12 is the new state's derivative
                for j in range(n):
                    acc = 0.0
                    for r in range(s):
                        acc += k[r, j] * (a[s, r] if s < stages else b[r])
                    stage[j] = y[j] + acc * h if s < stages else y[j] + h * acc
                nfev += 1
                if nfev > max_nfev:
                    return samples, taken, nfev, DOP_WORK_LIMIT, t + nodes[s] * h, stage.copy(), f_status
                if not _ledger_rates(c, stage, k[s]):
                    return samples, taken, nfev, DOP_NON_FINITE, t + nodes[s] * h, stage.copy(), k[s].copy()
            for j in range(n):
                y_new[j] = stage[j]
                scale[j] = atol + max(abs(y[j]), abs(y_new[j])) * rtol
            sum5 = 0.0
            sum3 = 0.0
            for j in range(n):
                acc5 = 0.0
                acc3 = 0.0
                for r in range(stages + 1):
                    acc5 += k[r, j] * e5[r]
                    acc3 += k[r, j] * e3[r]
                sum5 += (acc5 / scale[j]) ** 2
                sum3 += (acc3 / scale[j]) ** 2
            norm5 = math.sqrt(sum5) ** 2
            norm3 = math.sqrt(sum3) ** 2
            if norm5 == 0.0 and norm3 == 0.0:
                error_norm = 0.0
            else:
                error_norm = abs(h) * norm5 / math.sqrt((norm5 + 0.01 * norm3) * n)
            if error_norm < 1.0:
                factor = 10.0 if error_norm == 0.0 else min(10.0, 0.9 * error_norm ** exponent)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            h_abs *= max(0.2, 0.9 * error_norm ** exponent)
            rejected = True
        t_old = t
        t = t_new
        first_sample = taken
        while taken < times.size and times[taken] <= t:
            taken += 1
        if taken > first_sample:  # dense output of the step, as SciPy builds it
            for s in range(13, 16):
                for j in range(n):
                    acc = 0.0
                    for r in range(s):
                        acc += k[r, j] * a_extra[s - 13, r]
                    stage[j] = y[j] + acc * h
                nfev += 1
                if nfev > max_nfev:
                    return samples, first_sample, nfev, DOP_WORK_LIMIT, t_old + c_extra[s - 13] * h, stage.copy(), \
                        f_status
                if not _ledger_rates(c, stage, k[s]):
                    return samples, first_sample, nfev, DOP_NON_FINITE, t_old + c_extra[s - 13] * h, stage.copy(), \
                        k[s].copy()
            for i in range(first_sample, taken):
                if times[i] == t:
                    samples[i] = y_new
                    continue
                x = (times[i] - t_old) / h
                for j in range(n):
                    delta = y_new[j] - y[j]
                    value = 0.0
                    for p in range(6, -1, -1):  # F[6] .. F[0], alternately times x and 1 - x
                        if p == 0:
                            fp = delta
                        elif p == 1:
                            fp = h * k[0, j] - delta
                        elif p == 2:
                            fp = 2.0 * delta - h * (k[stages, j] + k[0, j])
                        else:
                            acc = 0.0
                            for r in range(16):
                                acc += dense[p - 3, r] * k[r, j]
                            fp = h * acc
                        value += fp
                        value *= x if (6 - p) % 2 == 0 else 1.0 - x
                    samples[i, j] = value + y[j]
        for j in range(n):
            y[j] = y_new[j]
            f[j] = k[stages, j]
    return samples, taken, nfev, DOP_FINISHED, t, x_status, f_status


@numba.njit(cache=CACHE, nogil=True, error_model="numpy", parallel=True)
def dop853_batch_parallel(c, x0, times, settings, tableau, samples, status, t_stop, nfev):  # noqa: ANN001, ANN201
    """:func:`dop853_kernel` for each motion of ``x0 (B, 6)``, in parallel over motions:
    ``samples (S, B, 6)`` (NaN where a motion stopped before a sample), and per motion
    ``status``, ``t_stop`` [s] (the time reached or of the failed evaluation) and ``nfev``
    (separate arrays: written through a tuple unpacked before the parallel loop, they
    stayed unwritten)."""
    for i in numba.prange(x0.shape[0]):
        out, taken, used, code, t_end, _x, _f = dop853_kernel(c, x0[i], times, settings, tableau)
        for s in range(taken):
            for j in range(6):
                samples[s, i, j] = out[s, j]
        status[i] = code
        t_stop[i] = t_end
        nfev[i] = used
