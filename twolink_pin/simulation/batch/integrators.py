r"""Fixed-step explicit integrators for a batch of second-order systems.

Every method advances the state ``(q, v, w)`` of ``b`` motions by one step ``h`` [s]:

.. math::

    \dot q = v, \quad \dot v = a(q, v), \quad \dot w = p(q, v)

where ``a`` is the joint acceleration [rad/s^2] and ``w`` an optional scalar ledger per
motion (the batch integrator carries the energy dissipated by damping [J] in it, with
``p = v^T D v`` [W]).  ``q`` and ``v`` have shape ``(b, nv)``, ``w`` shape ``(b,)`` or
``None`` (no ledger).  A rate function ``rates(q, v) -> (a, p)`` gives the right-hand
side; ``p`` is ``None`` when there is no ledger.

Methods (global order of accuracy in brackets):

- ``"rk4"``: the classical fourth-order Runge-Kutta method [4], 4 evaluations a step
  (what MuJoCo's ``RK4`` integrator does).
- ``"midpoint"``: the explicit midpoint rule [2], 2 evaluations.
- ``"euler"``: explicit (forward) Euler [1], 1 evaluation.
- ``"semi-implicit-euler"``: symplectic Euler [1], 1 evaluation: ``v`` is updated first
  and ``q`` moves with the new ``v`` (what MuJoCo's ``Euler`` does for an undamped arm;
  MuJoCo in addition treats joint damping implicitly, this method does not).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

Array = np.ndarray
Rates = Callable[[Array, Array], "tuple[Array, Array | None]"]
State = tuple[Array, Array, "Array | None"]


def _add(w: Array | None, h: float, p: Array | None) -> Array | None:
    """``w + h p``: the ledger carried along (``None`` when there is none: then ``p`` is too)."""
    return None if w is None or p is None else w + h * p


def rk4_step(rates: Rates, q: Array, v: Array, w: Array | None, h: float) -> State:
    """One classical Runge-Kutta step (order 4)."""
    a1, p1 = rates(q, v)
    q2 = q + (0.5 * h) * v
    v2 = v + (0.5 * h) * a1
    a2, p2 = rates(q2, v2)
    q3 = q + (0.5 * h) * v2
    v3 = v + (0.5 * h) * a2
    a3, p3 = rates(q3, v3)
    q4 = q + h * v3
    v4 = v + h * a3
    a4, p4 = rates(q4, v4)
    sixth = h / 6.0
    q_new = q + sixth * (v + 2.0 * (v2 + v3) + v4)
    v_new = v + sixth * (a1 + 2.0 * (a2 + a3) + a4)
    if w is None or p1 is None or p2 is None or p3 is None or p4 is None:  # rates give p whenever w is carried
        w_new = None
    else:
        w_new = w + sixth * (p1 + 2.0 * (p2 + p3) + p4)
    return q_new, v_new, w_new


def midpoint_step(rates: Rates, q: Array, v: Array, w: Array | None, h: float) -> State:
    """One explicit midpoint step (order 2)."""
    a1, _ = rates(q, v)
    qm = q + (0.5 * h) * v
    vm = v + (0.5 * h) * a1
    am, pm = rates(qm, vm)
    return q + h * vm, v + h * am, _add(w, h, pm)


def euler_step(rates: Rates, q: Array, v: Array, w: Array | None, h: float) -> State:
    """One explicit Euler step (order 1)."""
    a, p = rates(q, v)
    return q + h * v, v + h * a, _add(w, h, p)


def semi_implicit_euler_step(rates: Rates, q: Array, v: Array, w: Array | None, h: float) -> State:
    """One symplectic Euler step (order 1): ``v+ = v + h a(q, v)``, ``q+ = q + h v+``."""
    a, p = rates(q, v)
    v_new = v + h * a
    return q + h * v_new, v_new, _add(w, h, p)


@dataclass(frozen=True)
class Integrator:
    """A fixed-step method: its name, global order, evaluations per step and step function."""

    name: str
    order: int
    evaluations: int
    step: Callable[[Rates, Array, Array, Array | None, float], State]


INTEGRATORS: dict[str, Integrator] = {
    "rk4": Integrator("rk4", 4, 4, rk4_step),
    "midpoint": Integrator("midpoint", 2, 2, midpoint_step),
    "euler": Integrator("euler", 1, 1, euler_step),
    "semi-implicit-euler": Integrator("semi-implicit-euler", 1, 1, semi_implicit_euler_step),
}
