"""Integrator tableaus shared by the Python and the compiled solvers, each defined once:
DOP853 (adaptive) and the fixed-step methods (:data:`FIXED_STEP`).

SciPy's DOP853 (``scipy.integrate._ivp.dop853_coefficients``, the numbers of Hairer's
DOP853) as :func:`twolink_pin.simulation.batch.adaptive.integrate_dop853` and the compiled
:mod:`twolink_pin.simulation.compiled.dop853` take it: contiguous float64 arrays, which the
compiled kernels receive as one argument (numba freezes globals at compile time).
MATLAB's ode45 tables are :mod:`twolink_pin.simulation.matlab`'s, which the compiled ode45 reads.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _coefficients

#: Stages of a DOP853 step (the 13th is the new state's derivative, 14-16 the dense output's).
DOP853_STAGES = int(_coefficients.N_STAGES)


class DOP853Tableau(NamedTuple):
    """SciPy's DOP853 coefficients: ``a (16, 16)`` stage weights, ``b (12,)`` solution
    weights, ``nodes (16,)``, error weights ``e3, e5 (13,)``, the dense output's extra
    stages ``a_extra (3, 16)``, ``c_extra (3,)`` and its interpolant ``dense (4, 16)``."""

    a: np.ndarray
    b: np.ndarray
    nodes: np.ndarray
    e3: np.ndarray
    e5: np.ndarray
    a_extra: np.ndarray
    c_extra: np.ndarray
    dense: np.ndarray


def _array(x: object) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64)


DOP853 = DOP853Tableau(a=_array(_coefficients.A), b=_array(_coefficients.B), nodes=_array(_coefficients.C),
                       e3=_array(_coefficients.E3), e5=_array(_coefficients.E5),
                       a_extra=_array(_coefficients.A[DOP853_STAGES + 1:]),
                       c_extra=_array(_coefficients.C[DOP853_STAGES + 1:]), dense=_array(_coefficients.D))


# ---------------------------------------------------------------------------------------
# The fixed-step methods of the batch integrators (twolink_pin.simulation.batch.integrators
# and the compiled lane kernel), for the second-order system q' = v, v' = a(q, v).


class ButcherTableau(NamedTuple):
    """An explicit Runge-Kutta method: stage weights ``a (S, S)`` (strictly lower),
    solution weights ``b (S,)`` and its global order; its nodes are the row sums of ``a``
    (:func:`nystrom`)."""

    a: np.ndarray
    b: np.ndarray
    order: int


#: The classical fourth-order Runge-Kutta method (MuJoCo's ``RK4``).
RK4 = ButcherTableau(a=_array([[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1, 0]]),
                     b=_array([1 / 6, 1 / 3, 1 / 3, 1 / 6]), order=4)
#: The explicit midpoint rule.
MIDPOINT = ButcherTableau(a=_array([[0, 0], [0.5, 0]]), b=_array([0, 1]), order=2)
#: Explicit (forward) Euler.
EULER = ButcherTableau(a=_array([[0]]), b=_array([1]), order=1)


class NystromRule(NamedTuple):
    r"""One step of ``q' = v, v' = a(q, v)`` from ``S`` accelerations ``A_j = a(Q_j, V_j)``:

    .. math::

        Q_s = q + c_s h v + h^2 \sum_{j<s} \bar a_{sj} A_j, \quad
        V_s = v + h \sum_{j<s} a_{sj} A_j, \\
        q^+ = q + h v + h^2 \sum_j \bar b_j A_j, \quad
        v^+ = v + h \sum_j b_j A_j, \quad w^+ = w + h \sum_j b_j p(Q_j, V_j)

    (``w`` a ledger, ``p`` its rate).  An explicit Runge-Kutta method on the state
    ``(q, v)`` is the rule with ``a_bar = a a`` and ``b_bar = b a`` (:func:`nystrom`; the
    same step, the velocity stages substituted into the position's).  :meth:`scaled`
    gives the coefficients times ``h`` and ``h^2`` that the integrators use."""

    c: np.ndarray
    a: np.ndarray
    a_bar: np.ndarray
    b: np.ndarray
    b_bar: np.ndarray
    order: int

    def scaled(self, h: float) -> NystromRule:
        """``c h, a h, a_bar h^2, b h, b_bar h^2`` [s, s, s^2, s, s^2] for a step ``h`` [s]."""
        hh = h * h
        return NystromRule(self.c * h, self.a * h, self.a_bar * hh, self.b * h, self.b_bar * hh, self.order)


def nystrom(t: ButcherTableau) -> NystromRule:
    """The explicit Runge-Kutta method ``t`` on ``q' = v, v' = a(q, v)`` as a :class:`NystromRule`."""
    return NystromRule(c=_array(t.a.sum(axis=1)), a=t.a, a_bar=_array(t.a @ t.a), b=t.b, b_bar=_array(t.b @ t.a),
                       order=t.order)


#: The fixed-step methods by name.  Symplectic (semi-implicit) Euler is no explicit
#: Runge-Kutta method of ``(q, v)``: ``v`` moves first and ``q`` with the new ``v``,
#: ``q+ = q + h (v + h A_0)``, so its ``b_bar`` is ``b = 1``, not ``b a = 0`` as Euler's.
FIXED_STEP: dict[str, NystromRule] = {
    "rk4": nystrom(RK4),
    "midpoint": nystrom(MIDPOINT),
    "euler": nystrom(EULER),
    "semi-implicit-euler": NystromRule(c=_array([0]), a=_array([[0]]), a_bar=_array([[0]]), b=_array([1]),
                                       b_bar=_array([1]), order=1),
}
