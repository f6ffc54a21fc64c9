"""MATLAB's ode45 for the free two-link arm, compiled: :func:`twolink_pin.simulation.matlab.ode45`
step for step, with the right-hand side of :mod:`.two_link`, in the same order of
operations.  For the paper-setting search of ``twolink reproduce`` (288 runs), where
the Python loop is the cost.

Two-element ``tspan`` only (every step, refined), no NormControl, no quadrature: the
Python :func:`~twolink_pin.simulation.matlab.ode45` does the rest.  Step ends are bit for bit the
Python solver's with :func:`twolink_pin.reference.closed_form.state_derivative`; the interior
(refined) points come from a loop where NumPy uses a matrix product, so they may differ
in the last bit.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ...errors import SolverError
from ..matlab import BI, ERROR_WEIGHTS, SOLUTION_WEIGHTS, STAGE_WEIGHTS, A, ODE45Result, ODE45Stats, odearguments
from .two_link import FINISHED, FORMS, NON_FINITE, ODE45Settings, ODE45Tableau, ode45_kernel


def _tableau() -> ODE45Tableau:
    stage = np.zeros((5, 6))
    for k, weights in enumerate(STAGE_WEIGHTS):
        stage[k, : len(weights)] = weights
    return ODE45Tableau(nodes=np.array(A[:5]), stage=stage,
                        sol_index=np.array([j for j, _ in SOLUTION_WEIGHTS], dtype=np.int64),
                        sol_weight=np.array([w for _, w in SOLUTION_WEIGHTS]),
                        err_index=np.array([j for j, _ in ERROR_WEIGHTS], dtype=np.int64),
                        err_weight=np.array([w for _, w in ERROR_WEIGHTS]), bi=np.ascontiguousarray(BI))


_TABLEAU = _tableau()


def ode45_two_link(
    packed: np.ndarray,
    tspan: ArrayLike,
    y0: ArrayLike,
    *,
    rtol: float = 1e-3,
    atol: float | ArrayLike = 1e-6,
    refine: int = 4,
    max_step: float | None = None,
    initial_step: float | None = None,
    equations: str = "derived",
) -> ODE45Result:
    """:func:`twolink_pin.simulation.matlab.ode45` on the two-link arm of ``packed``, compiled.

    ``equations`` is ``"derived"`` (``packed`` from :func:`~.two_link.packed_parameters`)
    or ``"printed"`` (the paper's eqs. 14-15, ``packed`` from :func:`~.two_link.packed_printed`).

    Raises:
        SolverError: bad arguments (as :func:`~twolink_pin.simulation.matlab.ode45`), or a state
            that became non-finite.
    """
    o, y = odearguments(tspan, y0, rtol, atol, refine, max_step, initial_step, False, 0)
    if o.tspan.size != 2 or o.neq != 4:
        raise SolverError(f"ode45_two_link: needs tspan = [t0, tfinal] and y0 = [q1, q2, q1', q2'], got "
                          f"{o.tspan.size} times and {o.neq} values", name="tspan", value=o.tspan)
    if equations not in FORMS:
        raise SolverError(f"ode45_two_link: equations must be one of {', '.join(FORMS)}, got {equations!r}",
                          name="equations", value=equations)
    settings = ODE45Settings(t0=float(o.t0), tfinal=float(o.tfinal), rtol=float(o.rtol), refine=int(o.refine),
                             hmax=float(o.hmax), htry=-1.0 if o.htry is None else float(o.htry))
    t, ys, h_steps, nsteps, nfailed, nfevals, status = ode45_kernel(
        FORMS[equations], np.asarray(packed, dtype=np.float64), y,
        np.broadcast_to(np.asarray(o.threshold, dtype=float), (4,)).copy(), settings, _TABLEAU)
    if status == NON_FINITE:
        raise SolverError(f"ode45_two_link: the state became non-finite after t = {t[-1]!r}", name="fun",
                          time=float(t[-1]))
    message = "reached tfinal" if status == FINISHED else (
        f"unable to meet integration tolerances without reducing the step size below the smallest value allowed "
        f"at time t = {t[-1]:e}")
    stats = ODE45Stats(nsteps=int(nsteps), nfailed=int(nfailed), nfevals=int(nfevals),
                       success=status == FINISHED, message=message)
    return ODE45Result(t=t, y=ys, stats=stats, t_steps=np.asarray(t[:: o.refine]), h_steps=h_steps)
