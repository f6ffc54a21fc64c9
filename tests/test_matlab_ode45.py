"""twolink_pin.simulation.matlab.ode45 against things that do not come from it.

* Published MATLAB output (Stats lines and the row count of ``[t, y]``).
* A second ode45 written here from the published formulas: the Dormand-Prince 5(4)
  tableau (Dormand & Prince, J. Comput. Appl. Math. 6, 1980, RK5(4)7M; Shampine &
  Reichelt, SIAM J. Sci. Comput. 18, 1997) typed in below as exact fractions and
  checked against the Runge-Kutta order conditions, and the step-size rules of
  Shampine & Reichelt / the documented behaviour of ode45.  Nothing of it is imported
  from twolink_pin.simulation.matlab.
* Exact solutions (linear systems, y' = y^2, quadratures).

None of the expected values is the module's own earlier output.
"""

from __future__ import annotations

import math
import time
from fractions import Fraction as Fr

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy.linalg import expm

from twolink_pin.errors import SolverError, TwoLinkError, TwoLinkWarning
from twolink_pin.simulation import matlab
from twolink_pin.simulation.matlab import ntrp45, ode45

EPS = float(np.finfo(float).eps)

# --------------------------------------------------------------------------------------
# The Dormand-Prince 5(4) pair, typed in from Dormand & Prince (1980), as fractions.
# --------------------------------------------------------------------------------------
C_FR = [Fr(0), Fr(1, 5), Fr(3, 10), Fr(4, 5), Fr(8, 9), Fr(1), Fr(1)]
A_FR = [
    [],
    [Fr(1, 5)],
    [Fr(3, 40), Fr(9, 40)],
    [Fr(44, 45), Fr(-56, 15), Fr(32, 9)],
    [Fr(19372, 6561), Fr(-25360, 2187), Fr(64448, 6561), Fr(-212, 729)],
    [Fr(9017, 3168), Fr(-355, 33), Fr(46732, 5247), Fr(49, 176), Fr(-5103, 18656)],
    [Fr(35, 384), Fr(0), Fr(500, 1113), Fr(125, 192), Fr(-2187, 6784), Fr(11, 84)],
]
#: 5th-order weights (= the last row of A: first same as last).
B5_FR = [Fr(35, 384), Fr(0), Fr(500, 1113), Fr(125, 192), Fr(-2187, 6784), Fr(11, 84), Fr(0)]
#: 4th-order (embedded) weights.
B4_FR = [Fr(5179, 57600), Fr(0), Fr(7571, 16695), Fr(393, 640), Fr(-92097, 339200), Fr(187, 2100), Fr(1, 40)]
E_FR = [b5 - b4 for b5, b4 in zip(B5_FR, B4_FR)]
#: ode45's "free" 4th-order continuous extension (ntrp45): weight i is
#: b_i(s) = sum_k BI[i][k] s^(k+1).
BI_FR = [
    [Fr(1), Fr(-183, 64), Fr(37, 12), Fr(-145, 128)],
    [Fr(0), Fr(0), Fr(0), Fr(0)],
    [Fr(0), Fr(1500, 371), Fr(-1000, 159), Fr(1000, 371)],
    [Fr(0), Fr(-125, 32), Fr(125, 12), Fr(-375, 64)],
    [Fr(0), Fr(9477, 3392), Fr(-729, 106), Fr(25515, 6784)],
    [Fr(0), Fr(-11, 7), Fr(11, 3), Fr(-55, 28)],
    [Fr(0), Fr(3, 2), Fr(-4), Fr(5, 2)],
]

C = [float(x) for x in C_FR]
A = [[float(x) for x in row] for row in A_FR]
B5 = [float(x) for x in B5_FR]
E = [float(x) for x in E_FR]
BI = [[float(x) for x in row] for row in BI_FR]
POW = 1.0 / 5.0


def _poly_eq(p, q):
    n = max(len(p), len(q))
    return [*p, *[Fr(0)] * (n - len(p))] == [*q, *[Fr(0)] * (n - len(q))]


def test_typed_tableau_satisfies_the_order_conditions():
    """The coefficients typed above are a consistent 5(4) pair with a 4th-order interpolant."""
    c = C_FR
    for i in range(1, 7):
        assert sum(A_FR[i]) == c[i]
    ac = [sum((A_FR[i][j] * c[j] for j in range(i)), Fr(0)) for i in range(7)]
    ac2 = [sum((A_FR[i][j] * c[j] ** 2 for j in range(i)), Fr(0)) for i in range(7)]
    aac = [sum((A_FR[i][j] * ac[j] for j in range(i)), Fr(0)) for i in range(7)]
    ac3 = [sum((A_FR[i][j] * c[j] ** 3 for j in range(i)), Fr(0)) for i in range(7)]
    cac = [sum((A_FR[i][j] * c[j] * ac[j] for j in range(i)), Fr(0)) for i in range(7)]
    aac2 = [sum((A_FR[i][j] * ac2[j] for j in range(i)), Fr(0)) for i in range(7)]
    aaac = [sum((A_FR[i][j] * aac[j] for j in range(i)), Fr(0)) for i in range(7)]

    def dot(b, v):
        return sum((x * y for x, y in zip(b, v)), Fr(0))

    # The 17 conditions of order 5 for the propagating weights (B5) ...
    order5 = [
        (c, 0, 1), (c, 1, Fr(1, 2)), (c, 2, Fr(1, 3)), (c, 3, Fr(1, 4)), (c, 4, Fr(1, 5)),
    ]
    for base, power, value in order5:
        assert dot(B5_FR, [x ** power for x in base]) == value
    assert dot(B5_FR, ac) == Fr(1, 6)
    assert dot(B5_FR, [ci * x for ci, x in zip(c, ac)]) == Fr(1, 8)
    assert dot(B5_FR, ac2) == Fr(1, 12)
    assert dot(B5_FR, aac) == Fr(1, 24)
    assert dot(B5_FR, [ci ** 2 * x for ci, x in zip(c, ac)]) == Fr(1, 10)
    assert dot(B5_FR, [x * x for x in ac]) == Fr(1, 20)
    assert dot(B5_FR, [ci * x for ci, x in zip(c, ac2)]) == Fr(1, 15)
    assert dot(B5_FR, ac3) == Fr(1, 20)
    assert dot(B5_FR, [ci * x for ci, x in zip(c, aac)]) == Fr(1, 30)
    assert dot(B5_FR, cac) == Fr(1, 40)
    assert dot(B5_FR, aac2) == Fr(1, 60)
    assert dot(B5_FR, aaac) == Fr(1, 120)
    # ... and the 8 of order 4 for the embedded weights (B4), which are not of order 5.
    for power in range(4):
        assert dot(B4_FR, [x ** power for x in c]) == Fr(1, power + 1)
    assert dot(B4_FR, ac) == Fr(1, 6)
    assert dot(B4_FR, [ci * x for ci, x in zip(c, ac)]) == Fr(1, 8)
    assert dot(B4_FR, ac2) == Fr(1, 12)
    assert dot(B4_FR, aac) == Fr(1, 24)
    assert dot(B4_FR, [x ** 4 for x in c]) != Fr(1, 5)
    # FSAL: the 7th stage is evaluated at the 5th-order solution.
    assert A_FR[6] + [Fr(0)] == B5_FR
    # The error weights are the ones Shampine & Reichelt print.
    assert E_FR == [Fr(71, 57600), 0, Fr(-71, 16695), Fr(71, 1920), Fr(-17253, 339200), Fr(22, 525), Fr(-1, 40)]

    # The interpolant: b_i(1) = B5_i (continuous at the step end), and the 8 order-4
    # conditions hold as polynomial identities in s.
    bpoly = [[Fr(0), *row] for row in BI_FR]  # coefficients of s^0 .. s^4
    for i in range(7):
        assert sum(bpoly[i]) == B5_FR[i]

    def poly_dot(v):
        out = [Fr(0)] * 5
        for i in range(7):
            out = [a + b * v[i] for a, b in zip(out, bpoly[i])]
        return out

    s_pow = {k: [Fr(0)] * k + [Fr(1)] for k in range(1, 5)}
    for k in range(1, 5):
        assert _poly_eq(poly_dot([x ** (k - 1) for x in c]), [v / k for v in s_pow[k]])
    assert _poly_eq(poly_dot(ac), [v / 6 for v in s_pow[3]])
    assert _poly_eq(poly_dot([ci * x for ci, x in zip(c, ac)]), [v / 8 for v in s_pow[4]])
    assert _poly_eq(poly_dot(ac2), [v / 12 for v in s_pow[4]])
    assert _poly_eq(poly_dot(aac), [v / 24 for v in s_pow[4]])


def test_module_tables_equal_the_published_coefficients():
    assert_array_equal(matlab.A, np.array(C[1:]))
    for k in range(6):  # column k: the weights of stage k + 2
        assert_array_equal(matlab.B[:, k], np.array(A[k + 1] + [0.0] * (7 - len(A[k + 1]))))
    assert_array_equal(matlab.E, np.array(E))
    assert_array_equal(matlab.BI, np.array(BI))


# --------------------------------------------------------------------------------------
# A second ode45, from the published rules (scalar Python arithmetic, no matrices).
# --------------------------------------------------------------------------------------
def _call(fun, t, y):
    return [float(v) for v in np.asarray(fun(t, np.array(y)), dtype=float).ravel()]


def _dp_attempt_with_f1(fun, t, y, h, f1, done_at=None):
    """One Dormand-Prince attempt from (t, y) with slope f1: (tnew, ynew, K1..K7, h, f E)."""
    n = len(y)
    K = [f1]
    for i in range(1, 6):
        yi = [y[c] + h * sum(A[i][j] * K[j][c] for j in range(i)) for c in range(n)]
        K.append(_call(fun, t + C[i] * h, yi))
    tnew = t + h
    if done_at is not None:
        tnew = done_at  # hit the end point exactly
    h = tnew - t  # purify h
    ynew = [y[c] + h * sum(B5[j] * K[j][c] for j in range(6)) for c in range(n)]
    K.append(_call(fun, tnew, ynew))
    fE = [sum(E[j] * K[j][c] for j in range(7)) for c in range(n)]
    return tnew, ynew, K, h, fE


class Ref:
    """What the reference integrator records."""

    def __init__(self):
        self.t_steps: list[float] = []
        self.h_steps: list[float] = []
        self.y_steps: list[list[float]] = []
        self.stages: list[list[list[float]]] = []
        self.events: list[tuple] = []
        self.nsteps = self.nfailed = self.nfevals = 0
        self.success = True


class Rules:
    """ode45's step-size rules (Shampine & Reichelt 1997; MATLAB's documented defaults)."""

    def __init__(self, tspan, y0, *, rtol=1e-3, atol=1e-6, max_step=None, initial_step=None,
                 norm_control=False, nctl=None):
        self.tspan = [float(x) for x in np.ravel(tspan)]
        self.t0, self.tfinal = self.tspan[0], self.tspan[-1]
        self.tdir = 1.0 if self.tfinal > self.t0 else -1.0
        self.m = len(np.ravel(y0)) if nctl is None else nctl
        self.rtol = max(rtol, 100 * EPS)  # RelTol below 100 eps is raised to it
        at = [float(a) for a in np.ravel(atol)]
        self.thr = [a / self.rtol for a in (at * self.m if len(at) == 1 else at)]
        span = abs(self.tfinal - self.t0)
        self.hmax = min(span, 0.1 * span if max_step is None else max_step)
        self.initial_step = initial_step
        self.norm_control = norm_control

    def norm2(self, v):
        return math.sqrt(sum(x * x for x in v[: self.m]))

    @staticmethod
    def hmin(t):
        return 16 * float(np.spacing(abs(t)))  # 16 eps(t)

    def first_absh(self, y, f0):
        hmin = self.hmin(self.t0)
        if self.initial_step is not None:
            return min(self.hmax, max(hmin, self.initial_step))
        absh = min(self.hmax, abs(self.tspan[1] - self.tspan[0]))
        if self.norm_control:
            rh = (self.norm2(f0) / max(self.norm2(y), self.thr[0])) / (0.8 * self.rtol ** POW)
        else:
            rh = max(abs(f0[c]) / max(abs(y[c]), self.thr[c]) for c in range(self.m)) / (0.8 * self.rtol ** POW)
        if absh * rh > 1:
            absh = 1 / rh
        return max(absh, hmin)

    def err(self, absh, y, ynew, fE):
        if self.norm_control:
            return absh * self.norm2(fE) / max(self.norm2(y), self.norm2(ynew), self.thr[0])
        return absh * max(abs(fE[c]) / max(abs(y[c]), abs(ynew[c]), self.thr[c]) for c in range(self.m))

    def after_failure(self, absh, err, first, hmin):
        if first:
            return max(hmin, absh * max(0.1, 0.8 * (self.rtol / err) ** POW))
        return max(hmin, 0.5 * absh)

    def after_success(self, absh, err):
        temp = 1.25 * (err / self.rtol) ** POW
        return (absh / temp if temp > 0.2 else 5.0 * absh), temp


def reference_ode45(fun, tspan, y0, **opts) -> Ref:
    """A whole ode45 run by the rules above, in scalar Python arithmetic."""
    rules = Rules(tspan, y0, **opts)
    tfinal, tdir = rules.tfinal, rules.tdir
    y = [float(v) for v in np.ravel(y0)]
    out = Ref()
    t = rules.t0
    f1 = _call(fun, t, y)
    out.nfevals = 1
    absh = rules.first_absh(y, f1)
    out.t_steps.append(t)
    out.y_steps.append(list(y))
    done = False
    while not done:
        hmin = rules.hmin(t)
        absh = min(rules.hmax, max(hmin, absh))
        h = tdir * absh
        if 1.1 * absh >= abs(tfinal - t):  # stretch to land on tfinal
            h = tfinal - t
            absh = abs(h)
            done = True
            out.events.append(("stretch", t, absh))
        nofailed = True
        while True:
            tnew, ynew, K, h, fE = _dp_attempt_with_f1(fun, t, y, h, f1, tfinal if done else None)
            out.nfevals += 6
            err = rules.err(absh, y, ynew, fE)
            if err <= rules.rtol:
                break
            out.nfailed += 1
            if absh <= hmin:
                out.success = False
                out.events.append(("hmin", t, absh, err))
                return out
            out.events.append(("fail-first" if nofailed else "fail-halve", t, absh, err))
            absh = rules.after_failure(absh, err, nofailed, hmin)
            nofailed = False
            h = tdir * absh
            done = False
        out.nsteps += 1
        out.events.append(("accept", t, absh, err))
        out.t_steps.append(tnew)
        out.h_steps.append(h)
        out.y_steps.append(list(ynew))
        out.stages.append(K)
        if done:
            break
        if nofailed:
            absh, temp = rules.after_success(absh, err)
            out.events.append(("grow-x5" if temp <= 0.2 else "grow-temp", t, temp))
        t, y, f1 = tnew, ynew, K[6]
    return out


def _noise(rules, absh, y, ynew, fE, K):
    """Relative rounding noise of err: f E is a sum of stage slopes that largely cancel."""
    m = rules.m
    if rules.norm_control:
        size = math.sqrt(sum(sum(abs(E[j] * K[j][c]) for j in range(7)) ** 2 for c in range(m)))
        return size / max(rules.norm2(fE), 1e-300)
    w = [abs(fE[c]) / max(abs(y[c]), abs(ynew[c]), rules.thr[c]) for c in range(m)]
    c = int(np.argmax(w))
    return sum(abs(E[j] * K[j][c]) for j in range(7)) / max(abs(fE[c]), 1e-300)


def assert_each_step_follows_the_rules(fun, tspan, y0, res, *, y_tol=1e-14, **opts):
    """Re-take every step of a module run (refine=1, two-element tspan) from the module's
    own (t_k, y_k) by the rules above.

    Two correct implementations whose sums are rounded in another order drift apart over
    a run: the error estimate f E is a difference of stage slopes that cancel, so a
    last-bit change in a stage moves ``err`` (and the next step size) by up to ~1e-11
    relative, and that accumulates.  Re-synchronising at each step removes the drift:
    the step end must then agree to rounding (``y_tol`` of the size of the terms summed),
    and the step size the rules predict to that noise (20 eps times the cancellation
    ratio of the deciding component, times 1/5 from the fifth root).
    """
    rules = Rules(tspan, y0, **opts)
    n = res.stats.nsteps
    assert res.y.shape[0] == n + 1, "needs refine=1 and a two-element tspan"
    t, y = float(res.t_steps[0]), [float(v) for v in res.y[0]]
    f1 = _call(fun, t, y)
    absh = rules.first_absh(y, f1)
    h_tol = 1e-14
    nfailed = 0
    for k in range(n):
        t, y = float(res.t_steps[k]), [float(v) for v in res.y[k]]
        f1 = _call(fun, t, y)
        hmin = rules.hmin(t)
        absh = min(rules.hmax, max(hmin, absh))
        done = 1.1 * absh >= abs(rules.tfinal - t)
        if done:
            absh = abs(rules.tfinal - t)
        nofailed = True
        while True:
            h = (rules.tfinal - t) if done else rules.tdir * absh
            _, ynew, K, _, fE = _dp_attempt_with_f1(fun, t, y, h, f1, rules.tfinal if done else None)
            err = rules.err(absh, y, ynew, fE)
            if err <= rules.rtol:
                break
            nfailed += 1
            h_tol += 4 * EPS * _noise(rules, absh, y, ynew, fE, K)
            absh = rules.after_failure(absh, err, nofailed, hmin)
            nofailed = False
            done = False
        assert abs(abs(res.h_steps[k]) - absh) <= h_tol * absh, (k, res.h_steps[k], absh, h_tol)
        assert done == (k == n - 1)
        # the accepted step, re-taken with the module's own step size
        h_mod = float(res.h_steps[k])
        tnew, ynew, K, _, fE = _dp_attempt_with_f1(fun, t, y, h_mod, f1, rules.tfinal if done else None)
        assert tnew == pytest.approx(float(res.t_steps[k + 1]), rel=1e-15, abs=1e-300)
        # Rounding allowance: y_tol of the terms summed, plus the step taken with an h
        # that may differ by a rounding of t from the purified h = tnew - t used here.
        dh = 2 * float(np.spacing(max(abs(t), abs(tnew))))
        incr = [sum(abs(B5[j] * K[j][c]) for j in range(6)) for c in range(len(y))]
        allow = [y_tol * (abs(y[c]) + abs(h_mod) * incr[c]) + dh * incr[c] for c in range(len(y))]
        assert np.all(np.abs(res.y[k + 1] - ynew) <= np.array(allow)), (k, res.y[k + 1] - ynew)
        err = rules.err(abs(h_mod), y, ynew, fE)
        absh = abs(h_mod)
        h_tol = 1e-14
        if nofailed:
            h_tol += 4 * EPS * _noise(rules, absh, y, ynew, fE, K)
            absh, _ = rules.after_success(absh, err)
    assert nfailed == res.stats.nfailed
    assert res.t_steps[-1] == rules.tfinal


def module_step(fun, res, k, refine=1):
    """(t, y, h, K1..K7, ynew) of module step k, the stages re-computed here from the
    module's own (t_k, y_k) (row k * refine of a two-element-tspan run)."""
    t, h = float(res.t_steps[k]), float(res.h_steps[k])
    y = [float(v) for v in res.y[k * refine]]
    done_at = float(res.t_steps[-1]) if k == res.stats.nsteps - 1 else None
    _, ynew, K, _, _ = _dp_attempt_with_f1(fun, t, y, h, _call(fun, t, y), done_at)
    return t, y, h, K, ynew


def interpolate(ref: Ref, k: int, tq: float) -> np.ndarray:
    """The continuous extension on reference step k (from t_steps[k])."""
    t, h = ref.t_steps[k], ref.h_steps[k]
    y, K = ref.y_steps[k], ref.stages[k]
    return _interp(t, y, h, K, tq)


def _interp(t, y, h, K, tq):
    s = (tq - t) / h
    w = [h * sum(BI[i][p] * s ** (p + 1) for p in range(4)) for i in range(7)]
    return np.array([y[c] + sum(w[i] * K[i][c] for i in range(7)) for c in range(len(y))])


def assert_same_counts(res, ref: Ref, *, t_tol=1e-7):
    """Whole runs: the same numbers of steps, failures and evaluations, and step times
    that agree up to the drift explained in assert_each_step_follows_the_rules."""
    assert (res.stats.nsteps, res.stats.nfailed, res.stats.nfevals) == (ref.nsteps, ref.nfailed, ref.nfevals)
    assert res.stats.success is ref.success
    scale_t = max(abs(ref.t_steps[0]), abs(ref.t_steps[-1]), 1.0)
    assert_allclose(res.t_steps, ref.t_steps, rtol=0, atol=t_tol * scale_t)


# --- test problems ---------------------------------------------------------------------
def vdp1(t, y):  # MATLAB's vdp1, mu = 1
    return np.array([y[1], (1 - y[0] ** 2) * y[1] - y[0]])


def published(t, x):  # MATLAB Answers 480688
    return -2 * x + t


ALPHA, OMEGA = -0.1, 1.0
LIN = np.array([[ALPHA, OMEGA], [-OMEGA, ALPHA]])


def linear(t, y):
    return LIN @ y


def linear_exact(t, y0, t0=0.0):
    return np.array([expm(LIN * (tk - t0)) @ y0 for tk in np.atleast_1d(t)])


# --------------------------------------------------------------------------------------
# 1. Published MATLAB output
# --------------------------------------------------------------------------------------
def test_published_matlab_answers_480688():
    # MATLAB R2019a: [t,x] = ode45(@(t,x) -2*x+t, [0 10], 0, odeset('Stats','on')) printed
    # "14 successful steps / 2 failed attempts / 97 function evaluations" and t, x were
    # 57x1.  https://www.mathworks.com/matlabcentral/answers/480688-why-does-ode45-generate-different-sized-vectors-depending-on-how-output-is-defined
    res = ode45(published, [0, 10], [0.0])
    assert (res.stats.nsteps, res.stats.nfailed, res.stats.nfevals) == (14, 2, 97)
    assert str(res.stats) == "14 successful steps\n2 failed attempts\n97 function evaluations"
    assert res.t.shape == (57,) and res.y.shape == (57, 1)
    assert res.t[0] == 0.0 and res.t[-1] == 10.0
    # sol = ode45(...) in the same post has 15 points: the step ends.
    assert res.t_steps.size == 15
    # The reference written here from the published rules agrees with MATLAB too, so it
    # is a fair judge of the cases no one has published.
    ref = reference_ode45(published, [0, 10], [0.0])
    assert (ref.nsteps, ref.nfailed, ref.nfevals) == (14, 2, 97)
    assert_same_counts(res, ref, t_tol=1e-12)
    assert_each_step_follows_the_rules(published, [0, 10], [0.0], ode45(published, [0, 10], [0.0], refine=1))
    # x(t) = t/2 - 1/4 + exp(-2t)/4 exactly; ode45 at default tolerances is close.
    exact = res.t / 2 - 0.25 + np.exp(-2 * res.t) / 4
    assert np.max(np.abs(res.y[:, 0] - exact)) < 1e-3


# No other fully specified ode45 Stats output or row count was found in the searchable
# sources (MATLAB Answers / documentation pages), so only the case above is used.


# --------------------------------------------------------------------------------------
# 2. Step-by-step traces
# --------------------------------------------------------------------------------------
def test_hand_trace_first_three_steps_of_vdp1():
    rtol, threshold = 1e-3, 1e-6 / 1e-3  # AbsTol 1e-6 over RelTol 1e-3
    t0, tf, y0 = 0.0, 20.0, [2.0, 0.0]
    hmax = 0.1 * abs(tf - t0)
    f0 = _call(vdp1, t0, y0)
    assert f0 == [0.0, -2.0]
    # initial step: ||f0 ./ max(|y0|, threshold)||_inf / (0.8 rtol^(1/5))
    rh = max(abs(f0[0]) / max(abs(y0[0]), threshold), abs(f0[1]) / max(abs(y0[1]), threshold))
    rh /= 0.8 * rtol ** 0.2
    absh = min(hmax, abs(tf - t0))
    assert absh == 2.0 and absh * rh > 1
    absh = 1 / rh
    assert absh == pytest.approx(0.8 * 1e-3 ** 0.2 / 2000, rel=1e-15)

    t, y, f1 = t0, list(y0), f0
    expected_t, expected_y, expected_h = [t0], [list(y0)], []
    for _ in range(3):
        hmin = 16 * float(np.spacing(abs(t)))
        absh = min(hmax, max(hmin, absh))
        assert 1.1 * absh < abs(tf - t)  # no stretching this early
        tnew, ynew, K, h, fE = _dp_attempt_with_f1(vdp1, t, y, absh, f1)
        err = absh * max(abs(fE[c]) / max(abs(y[c]), abs(ynew[c]), threshold) for c in range(2))
        assert err <= rtol  # accepted at the first attempt
        temp = 1.25 * (err / rtol) ** 0.2
        assert temp <= 0.2  # tiny error: the step grows by the maximal factor 5
        absh *= 5.0
        expected_t.append(tnew)
        expected_y.append(ynew)
        expected_h.append(h)
        t, y, f1 = tnew, ynew, K[6]

    res = ode45(vdp1, [t0, tf], y0, refine=1)
    assert_allclose(res.t_steps[:4], expected_t, rtol=1e-13, atol=0)
    assert_allclose(res.h_steps[:3], expected_h, rtol=1e-13)
    assert_allclose(res.y[:4], expected_y, rtol=1e-13, atol=1e-13)
    assert res.h_steps[1] / res.h_steps[0] == pytest.approx(5.0, rel=1e-12)


def test_hand_trace_of_failed_attempts_both_branches():
    """InitialStep 1 with RelTol 1e-6 on vdp1: the first failure cuts by at most 10x, the
    second halves, then the step is accepted and the next starts from the failed size."""
    rtol, threshold = 1e-6, 1e-6 / 1e-6
    t, y = 0.0, [2.0, 0.0]
    f1 = _call(vdp1, t, y)
    absh = min(2.0, 1.0)  # InitialStep 1 < MaxStep 2
    attempts = []
    nofailed = True
    while True:
        tnew, ynew, K, _, fE = _dp_attempt_with_f1(vdp1, t, y, absh, f1)
        err = absh * max(abs(fE[c]) / max(abs(y[c]), abs(ynew[c]), threshold) for c in range(2))
        attempts.append((absh, err))
        if err <= rtol:
            break
        if nofailed:
            nofailed = False
            factor = max(0.1, 0.8 * (rtol / err) ** 0.2)
            absh *= factor
        else:
            absh *= 0.5
    assert len(attempts) == 3
    (h1, e1), (h2, e2), (h3, e3) = attempts
    assert h1 == 1.0
    assert e1 > rtol and e2 > rtol and e3 <= rtol
    assert 0.8 * (rtol / e1) ** 0.2 < 0.1 and h2 == pytest.approx(0.1, rel=1e-15)  # the 10x floor
    assert h3 == pytest.approx(0.05, rel=1e-15)  # halved on the second failure
    # The next step keeps the accepted size (no growth after a failure) ...
    tnew2, ynew2, _, _, fE2 = _dp_attempt_with_f1(vdp1, tnew, ynew, h3, K[6])
    err2 = h3 * max(abs(fE2[c]) / max(abs(ynew[c]), abs(ynew2[c]), threshold) for c in range(2))
    assert err2 <= rtol
    # ... and the third grows by 1 / (1.25 (err/rtol)^(1/5)) without reaching the 5x cap.
    temp = 1.25 * (err2 / rtol) ** 0.2
    assert temp > 0.2
    h_third = h3 / temp

    res = ode45(vdp1, [0, 20], [2.0, 0.0], rtol=rtol, initial_step=1.0, refine=1)
    assert_allclose(res.t_steps[:3], [0.0, tnew, tnew2], rtol=1e-13, atol=0)
    assert_allclose(res.h_steps[:2], [h3, h3], rtol=1e-13)
    # err2 is ~1e-7 of the slopes it is computed from (cancellation), so the next step
    # size carries ~1e-11 relative rounding noise: compared more loosely.
    assert res.h_steps[2] == pytest.approx(h_third, rel=1e-10)
    assert_allclose(res.y[1:3], [ynew, ynew2], rtol=1e-13, atol=1e-14)
    # the whole run, against the reference
    ref = reference_ode45(vdp1, [0, 20], [2.0, 0.0], rtol=rtol, initial_step=1.0)
    kinds = [e[0] for e in ref.events]
    assert kinds[:4] == ["fail-first", "fail-halve", "accept", "accept"]
    assert_same_counts(res, ref)
    assert_each_step_follows_the_rules(vdp1, [0, 20], [2.0, 0.0], res, rtol=rtol, initial_step=1.0)


@pytest.mark.parametrize(
    ("fun", "tspan", "y0", "opts"),
    [
        (vdp1, [0, 20], [2.0, 0.0], {}),
        (vdp1, [0, 20], [2.0, 0.0], {"rtol": 1e-8, "atol": 1e-10}),
        (vdp1, [0, 20], [2.0, 0.0], {"atol": [1e-8, 1e-3]}),
        (vdp1, [0, 20], [2.0, 0.0], {"norm_control": True}),
        (vdp1, [0, 20], [2.0, 0.0], {"max_step": 0.3, "rtol": 1e-5}),
        (linear, [10, 0], [1.0, 0.5], {"rtol": 1e-6}),  # backwards
        (lambda t, y: np.array([y[0] * (1 - y[0]) + np.sin(3 * t)]), [0.5, 7.3], [0.1], {"rtol": 1e-4}),
        (published, [0, 10], [0.0], {"initial_step": 3.0}),
    ],
    ids=["vdp-default", "vdp-tight", "vdp-vector-atol", "vdp-normcontrol", "vdp-maxstep", "linear-backward",
         "logistic-forced", "published-initialstep"],
)
def test_whole_runs_match_the_reference(fun, tspan, y0, opts):
    res = ode45(fun, tspan, y0, refine=1, **opts)
    assert res.t[-1] == tspan[-1]
    assert_array_equal(res.h_steps, np.diff(res.t_steps))  # h is purified: h = tnew - t
    assert_each_step_follows_the_rules(fun, tspan, y0, res, **opts)
    ref = reference_ode45(fun, tspan, y0, **opts)
    assert_same_counts(res, ref)
    scale = max(1.0, float(np.max(np.abs(ref.y_steps))))
    assert_allclose(res.y, ref.y_steps, rtol=0, atol=1e-6 * scale)  # drift, see above


def test_stretch_to_tfinal():
    """y' = 0: err = 0, so steps are MaxStep; the last is stretched when within 10 %."""
    def zero(t, y):
        return np.zeros(1)

    res = ode45(zero, [0, 1.04], [3.0], max_step=0.5, refine=1)
    assert_array_equal(res.t_steps, [0.0, 0.5, 1.04])  # 1.1 * 0.5 >= 0.54: one stretched step
    assert res.stats.nfevals == 1 + 6 * 2
    res = ode45(zero, [0, 1.06], [3.0], max_step=0.5, refine=1)
    assert_array_equal(res.t_steps, [0.0, 0.5, 1.0, 1.06])  # 0.55 < 0.56: not stretched
    assert_array_equal(res.y[:, 0], 3.0)
    # default MaxStep = 0.1 |tf - t0|, and rh = 0 leaves absh = min(hmax, |t1 - t0|)
    res = ode45(zero, [2, 7], [1.0], refine=1)
    assert_allclose(np.diff(res.t_steps), 0.5, rtol=1e-12)
    assert res.stats.nsteps == 10 and res.t_steps[-1] == 7.0
    # with a longer tspan the initial step is min(hmax, |tspan[1] - tspan[0]|)
    res = ode45(zero, [2, 2.1, 7], [1.0])
    assert res.h_steps[0] == pytest.approx(0.1, rel=1e-12)
    assert_array_equal(res.t, [2, 2.1, 7])


def test_tiny_rtol_is_raised_to_100_eps_with_a_warning():
    def decay(t, y):
        return -y

    with pytest.warns(TwoLinkWarning, match="RelTol"):
        res = ode45(decay, [0, 1], [1.0], rtol=1e-17, atol=1e-20, refine=1)
    ref = reference_ode45(decay, [0, 1], [1.0], rtol=1e-17, atol=1e-20)
    # at RelTol = 100 eps the error estimate is itself mostly rounding, so whole runs
    # drift apart quickly; the step-by-step check below is the sharp one.
    assert_same_counts(res, ref, t_tol=1e-4)
    assert_each_step_follows_the_rules(decay, [0, 1], [1.0], res, rtol=1e-17, atol=1e-20)
    assert abs(res.y[-1, 0] - math.exp(-1)) < 1e-13
    with pytest.warns(TwoLinkWarning):
        same = ode45(decay, [0, 1], [1.0], rtol=1e-14, atol=1e-20, refine=1)  # 45 eps
    assert_array_equal(same.t_steps, res.t_steps)


# --------------------------------------------------------------------------------------
# 3. Exact solutions, output, options
# --------------------------------------------------------------------------------------
def test_linear_system_error_vs_expm_shrinks_with_rtol():
    y0 = np.array([1.0, 0.5])
    errors = []
    for rtol in (1e-3, 1e-6, 1e-9):
        res = ode45(linear, [0, 10], y0, rtol=rtol, atol=rtol * 1e-3)
        exact = linear_exact(res.t, y0)
        errors.append(float(np.max(np.abs(res.y - exact))))
    assert errors[0] < 2e-2
    assert errors[1] < errors[0] / 100
    assert errors[2] < errors[1] / 100
    assert errors[2] < 1e-7


def test_refine_output_points():
    y0 = np.array([1.0, 0.5])
    for refine in (1, 2, 4, 7):
        res = ode45(linear, [0, 10], y0, refine=refine)
        n = res.stats.nsteps
        assert res.t.shape == (1 + refine * n,) and res.y.shape == (1 + refine * n, 2)
        assert_array_equal(res.t[::refine], res.t_steps)
        assert_array_equal(res.t_steps, ode45(linear, [0, 10], y0, refine=1).t_steps)  # refine: output only
        for k in range(n):
            t, y, h, K, ynew = module_step(linear, res, k, refine)
            assert_allclose(res.y[(k + 1) * refine], ynew, rtol=1e-14, atol=1e-15)
            # s = 1 of the continuous extension gives the step end
            assert_allclose(_interp(t, y, h, K, t + h), ynew, rtol=1e-14, atol=1e-15)
            for j in range(1, refine):
                row = k * refine + j
                assert res.t[row] == pytest.approx(t + h * j / refine, rel=0, abs=1e-14)
                assert_allclose(res.y[row], _interp(t, y, h, K, res.t[row]), rtol=1e-14, atol=1e-15)
    res1 = ode45(linear, [0, 10], y0, refine=1)
    assert_array_equal(res1.t, res1.t_steps)


def test_ntrp45_at_step_ends_and_against_typed_interpolant():
    ref = reference_ode45(vdp1, [0, 20], [2.0, 0.0])
    for k in (0, 5, 17, len(ref.h_steps) - 1):
        t, h, y, K = ref.t_steps[k], ref.h_steps[k], np.array(ref.y_steps[k]), np.array(ref.stages[k]).T
        at_end = ntrp45([t + h], t, y, h, K)[:, 0]
        assert_allclose(at_end, ref.y_steps[k + 1], rtol=1e-14, atol=1e-15)
        assert_array_equal(ntrp45([t], t, y, h, K)[:, 0], y)  # s = 0
        s = np.array([0.1, 0.37, 0.5, 0.93])
        got = ntrp45(t + s * h, t, y, h, K)
        want = np.column_stack([interpolate(ref, k, t + si * h) for si in s])
        assert_allclose(got, want, rtol=1e-14, atol=1e-15)


def test_interpolant_local_error_is_fifth_order():
    """One step of y' = y^2 (y = 1/(1 - t)) of fixed size h: the worst interpolation
    error over s = k/8 falls like h^5."""
    hs = [0.08, 0.04, 0.02, 0.01]
    errs = []
    for h in hs:
        res = ode45(lambda t, y: y ** 2, [0, 0.5], [1.0], rtol=0.5, atol=0.5, initial_step=h, max_step=0.5,
                    refine=8)
        assert res.t_steps[1] == pytest.approx(h, rel=1e-15)  # the first step is h, accepted
        first = res.t[1:8]
        errs.append(float(np.max(np.abs(res.y[1:8, 0] - 1 / (1 - first)))))
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert 4.5 < slope < 5.6
    # the step end is the 5th-order solution, local error ~h^6: much smaller
    res = ode45(lambda t, y: y ** 2, [0, 0.5], [1.0], rtol=0.5, atol=0.5, initial_step=0.01, max_step=0.5,
                refine=8)
    assert abs(res.y[8, 0] - 1 / (1 - res.t[8])) < errs[-1] / 10


def test_longer_tspan_gives_exactly_those_times():
    y0 = np.array([1.0, 0.5])
    tspan = np.linspace(0, 10, 37)
    res = ode45(linear, tspan, y0)
    assert_array_equal(res.t, tspan)
    # The steps do not depend on tspan here (the initial-slope rule gives a step below
    # |tspan[1] - tspan[0]|), so the refine=1 run has the same steps, and gives each
    # step's stages.
    steps = ode45(linear, [0, 10], y0, refine=1)
    assert_array_equal(res.t_steps, steps.t_steps)
    k = 0
    for tq, yq in zip(tspan[1:], res.y[1:]):
        while steps.t_steps[k + 1] < tq:
            k += 1
        t, y, h, K, ynew = module_step(linear, steps, k)
        want = ynew if steps.t_steps[k + 1] == tq else _interp(t, y, h, K, tq)
        assert_allclose(yq, want, rtol=1e-14, atol=1e-15)
    assert_array_equal(res.y[0], y0)
    assert np.max(np.abs(res.y - linear_exact(tspan, y0))) < 1e-2
    # output times that are step ends take the step-end value itself
    def one(t, y):
        return np.ones(1)

    res = ode45(one, [0, 0.5, 0.75, 1.04], [0.0], max_step=0.5, initial_step=0.5)
    assert_array_equal(res.t_steps, [0.0, 0.5, 1.04])
    assert_allclose(res.y[:, 0], [0, 0.5, 0.75, 1.04], rtol=1e-15)


def test_nfevals_is_one_plus_six_attempts():
    cases = [
        ode45(vdp1, [0, 20], [2, 0]),
        ode45(vdp1, [0, 20], [2, 0], rtol=1e-7, initial_step=2.0),
        ode45(published, [0, 10], [0.0]),
        ode45(linear, [5, -5], [1, 1], norm_control=True),
        ode45(lambda t, y: y ** 2, [0, 2], [1.0]),
    ]
    assert any(r.stats.nfailed > 0 for r in cases)
    for r in cases:
        s = r.stats
        assert s.nfevals == 1 + 6 * (s.nsteps + s.nfailed)
        assert s.nsteps == r.h_steps.size == r.t_steps.size - 1


def test_backward_integration():
    y10 = linear_exact(10.0, np.array([1.0, 0.5]))[0]
    res = ode45(linear, [10, 0], y10, rtol=1e-8, atol=1e-11)
    assert res.t[0] == 10 and res.t[-1] == 0
    assert np.all(np.diff(res.t) < 0) and np.all(res.h_steps < 0)
    assert_allclose(res.y[-1], [1.0, 0.5], atol=1e-6)
    assert np.max(np.abs(res.y - linear_exact(res.t, y10, t0=10.0))) < 1e-6
    # decreasing requested times
    res = ode45(linear, [10, 7, 3, 0], y10)
    assert_array_equal(res.t, [10, 7, 3, 0])


def test_vector_atol_and_norm_control_change_the_steps():
    base = ode45(vdp1, [0, 20], [2.0, 0.0])
    vec = ode45(vdp1, [0, 20], [2.0, 0.0], atol=[1e-8, 1e-3])
    same = ode45(vdp1, [0, 20], [2.0, 0.0], atol=[1e-6, 1e-6])
    nc = ode45(vdp1, [0, 20], [2.0, 0.0], norm_control=True)
    assert_array_equal(same.t_steps, base.t_steps)  # a vector of the scalar: identical
    assert vec.t_steps.size != base.t_steps.size or np.any(vec.t_steps != base.t_steps)
    assert nc.t_steps.size != base.t_steps.size or np.any(nc.t_steps != base.t_steps)
    for r in (vec, nc):  # both still solve the problem to about the tolerance
        assert r.stats.success and r.t[-1] == 20.0
        assert abs(r.y[-1, 0] - base.y[-1, 0]) < 0.05
    # norm_control with a vector atol is refused, as by odeset/odearguments
    with pytest.raises(SolverError):
        ode45(vdp1, [0, 20], [2.0, 0.0], norm_control=True, atol=[1e-6, 1e-6])


def test_quadrature_components_do_not_change_the_steps():
    def osc(t, y):
        return np.array([y[1], -y[0]])

    def osc_with_integrals(t, y):
        # q1' = y1^2 (exactly t/2 + sin 2t / 4), q2' = 50 cos(40 t): would drive the steps
        return np.array([y[1], -y[0], y[0] ** 2, 50 * np.cos(40 * t)])

    tspan, rtol = [0, 8], 1e-6
    plain = ode45(osc, tspan, [1.0, 0.0], rtol=rtol, atol=1e-9)
    quad = ode45(osc_with_integrals, tspan, [1.0, 0.0, 0.0, 0.0], rtol=rtol, atol=1e-9, quadrature=2)
    assert quad.t_steps.size == plain.t_steps.size
    assert_allclose(quad.t_steps, plain.t_steps, rtol=0, atol=1e-13)
    assert_allclose(quad.y[:, :2], plain.y, rtol=0, atol=1e-13)
    q1_exact = quad.t / 2 + np.sin(2 * quad.t) / 4
    assert np.max(np.abs(quad.y[:, 2] - q1_exact)) < 1e-5
    # the reference with only the first two components in the control agrees
    ref = reference_ode45(osc_with_integrals, tspan, [1.0, 0.0, 0.0, 0.0], rtol=rtol, atol=1e-9, nctl=2)
    assert_same_counts(quad, ref)
    assert_each_step_follows_the_rules(osc_with_integrals, tspan, [1.0, 0.0, 0.0, 0.0],
                                       ode45(osc_with_integrals, tspan, [1.0, 0.0, 0.0, 0.0], rtol=rtol,
                                             atol=1e-9, quadrature=2, refine=1),
                                       rtol=rtol, atol=1e-9, nctl=2,
                                       # 50 cos(40 t) turns a rounding of a stage time into
                                       # 2000 times as much in its slope: a looser allowance
                                       y_tol=1e-13)
    # counted as ordinary components they do change the steps (so the test can fail)
    full = ode45(osc_with_integrals, tspan, [1.0, 0.0, 0.0, 0.0], rtol=rtol, atol=1e-9)
    assert full.stats.nsteps > plain.stats.nsteps
    # atol is given for the controlled components only
    ode45(osc_with_integrals, tspan, [1.0, 0.0, 0.0, 0.0], atol=[1e-9, 1e-9], quadrature=2)
    with pytest.raises(SolverError):
        ode45(osc_with_integrals, tspan, [1.0, 0.0, 0.0, 0.0], atol=[1e-9] * 4, quadrature=2)


# --------------------------------------------------------------------------------------
# 4. Bad input and failures
# --------------------------------------------------------------------------------------
def _rhs2(t, y):
    return np.array([y[1], -y[0]])


@pytest.mark.parametrize(
    ("args", "kwargs"),
    [
        (([0.0], [1.0, 0.0]), {}),
        (([], [1.0, 0.0]), {}),
        (([0.0, 2.0, 1.0], [1.0, 0.0]), {}),
        (([0.0, 1.0, 1.0, 2.0], [1.0, 0.0]), {}),
        (([1.0, 1.0], [1.0, 0.0]), {}),
        (([0.0, np.inf], [1.0, 0.0]), {}),
        (([0.0, np.nan], [1.0, 0.0]), {}),
        (([np.nan, 1.0], [1.0, 0.0]), {}),
        (([0.0, 1.0], [np.nan, 0.0]), {}),
        (([0.0, 1.0], [1.0, np.inf]), {}),
        (([0.0, 1.0], []), {}),
        (([0.0, 1.0], [1.0, 0.0]), {"rtol": 0.0}),
        (([0.0, 1.0], [1.0, 0.0]), {"rtol": -1e-3}),
        (([0.0, 1.0], [1.0, 0.0]), {"rtol": np.nan}),
        (([0.0, 1.0], [1.0, 0.0]), {"atol": 0.0}),
        (([0.0, 1.0], [1.0, 0.0]), {"atol": -1e-6}),
        (([0.0, 1.0], [1.0, 0.0]), {"atol": [1e-6, 0.0]}),
        (([0.0, 1.0], [1.0, 0.0]), {"atol": [1e-6, 1e-6, 1e-6]}),
        (([0.0, 1.0], [1.0, 0.0]), {"atol": np.nan}),
        (([0.0, 1.0], [1.0, 0.0]), {"refine": 0}),
        (([0.0, 1.0], [1.0, 0.0]), {"refine": -2}),
        (([0.0, 1.0], [1.0, 0.0]), {"refine": 2.5}),
        (([0.0, 1.0], [1.0, 0.0]), {"refine": True}),
        (([0.0, 1.0], [1.0, 0.0]), {"max_step": 0.0}),
        (([0.0, 1.0], [1.0, 0.0]), {"max_step": -0.1}),
        (([0.0, 1.0], [1.0, 0.0]), {"initial_step": 0.0}),
    ],
)
def test_bad_input_raises_solver_error(args, kwargs):
    with pytest.raises(SolverError) as info:
        ode45(_rhs2, *args, **kwargs)
    assert isinstance(info.value, TwoLinkError)


def test_bad_right_hand_sides():
    with pytest.raises(SolverError):
        ode45(lambda t, y: np.zeros(3), [0, 1], [1.0, 0.0])
    with pytest.raises(SolverError):
        ode45(lambda t, y: np.zeros((2, 2)), [0, 1], [1.0, 0.0])
    with pytest.raises(SolverError):
        ode45(lambda t, y: np.array([np.nan, 0.0]), [0, 1], [1.0, 0.0])
    with pytest.raises(SolverError):
        ode45(lambda t, y: np.array([0.0, np.inf]), [0, 1], [1.0, 0.0])

    def later_nan(t, y):
        return np.array([y[1], np.nan if t > 0.5 else -y[0]])

    with pytest.raises(SolverError) as info:
        ode45(later_nan, [0, 1], [1.0, 0.0])
    assert info.value.time > 0.5

    def raises(t, y):
        raise ValueError("boom")

    with pytest.raises(SolverError) as info:
        ode45(raises, [0, 1], [1.0, 0.0])
    assert isinstance(info.value.__cause__, ValueError)
    with pytest.raises(TwoLinkError):
        ode45(raises, [0, 1], [1.0, 0.0])
    # a column vector, as a MATLAB function returns, is fine
    res = ode45(lambda t, y: np.array([[y[1]], [-y[0]]]), [0, 1], [1.0, 0.0])
    assert res.stats.success


def test_blow_up_stops_with_success_false():
    """y' = y^2, y(0) = 1 blows up at t = 1: the step falls to 16 eps(t) and ode45 gives up
    (MATLAB: warning "Unable to meet integration tolerances"), quickly."""
    start = time.perf_counter()
    res = ode45(lambda t, y: y ** 2, [0, 2], [1.0])
    assert time.perf_counter() - start < 5.0
    assert res.stats.success is False
    assert "tolerances" in res.stats.message
    assert 0.99 < res.t[-1] < 1.0 and res.t[-1] == res.t_steps[-1]
    assert res.stats.nfevals == 1 + 6 * (res.stats.nsteps + res.stats.nfailed)
    # the reference stops at the same place, for the same reason
    ref = reference_ode45(lambda t, y: y ** 2, [0, 2], [1.0])
    assert ref.success is False and ref.events[-1][0] == "hmin"
    assert ref.nsteps == res.stats.nsteps and ref.nfailed == res.stats.nfailed
    assert res.t_steps[-1] == pytest.approx(ref.t_steps[-1], rel=1e-12)
    # a tolerance that can be met: the same problem up to t = 0.9 is accurate
    ok = ode45(lambda t, y: y ** 2, [0, 0.9], [1.0], rtol=1e-8, atol=1e-10)
    assert ok.stats.success and abs(ok.y[-1, 0] - 10.0) < 1e-5
