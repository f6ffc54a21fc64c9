"""Integrator tableaus shared by the Python and the compiled solvers, each defined once.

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
