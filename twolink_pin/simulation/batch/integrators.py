r"""Fixed-step explicit integrators for a batch of second-order systems.

Every method advances the state ``(q, v, w)`` of ``b`` motions by one step ``h`` [s]:

.. math::

    \dot q = v, \quad \dot v = a(q, v), \quad \dot w = p(q, v)

where ``a`` is the joint acceleration [rad/s^2] and ``w`` an optional scalar ledger per
motion (the batch integrator carries the energy dissipated by damping [J] in it, with
``p = v^T D v`` [W]).  ``q`` and ``v`` have shape ``(b, nv)``, ``w`` shape ``(b,)`` or
``None`` (no ledger).  A rate function ``rates(q, v) -> (a, p)`` gives the right-hand
side; ``p`` is ``None`` when there is no ledger.

Methods (global order of accuracy in brackets), each a
:class:`~twolink_pin.simulation.tableaus.NystromRule` of
:data:`~twolink_pin.simulation.tableaus.FIXED_STEP` (the compiled kernels take the same
rules) stepped by :func:`nystrom_step`:

- ``"rk4"``: the classical fourth-order Runge-Kutta method [4], 4 evaluations a step
  (what MuJoCo's ``RK4`` integrator does).
- ``"midpoint"``: the explicit midpoint rule [2], 2 evaluations.
- ``"euler"``: explicit (forward) Euler [1], 1 evaluation.
- ``"semi-implicit-euler"``: symplectic Euler [1], 1 evaluation: ``v`` is updated first
  and ``q`` moves with the new ``v`` (what MuJoCo's ``Euler`` does for an undamped arm;
  MuJoCo in addition treats joint damping implicitly, this method does not).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from ..tableaus import FIXED_STEP, NystromRule

Array = np.ndarray
Rates = Callable[..., "tuple[Array, Array | None]"]  # (q, v) or, with a time, (q, v, t)
State = tuple[Array, Array, "Array | None"]


def _combine(base: Array, terms: Iterable[tuple[float, Array | None]]) -> Array:
    """``base + sum w x`` in order, over the terms whose weight is not zero."""
    for weight, x in terms:
        if weight != 0.0 and x is not None:
            base = base + weight * x
    return base


def nystrom_step(rule: NystromRule, rates: Rates, q: Array, v: Array, w: Array | None, h: float,
                 t: float | None = None) -> State:
    """One step ``h`` [s] of ``rule`` (the equations of
    :class:`~twolink_pin.simulation.tableaus.NystromRule`), sums in stage order.  With a
    start time ``t`` [s] the rates depend on time: ``rates(q, v, t_s)``, ``t_s = t + c_s h``
    the stage's time."""
    r = rule.scaled(h)
    acc: list[Array] = []
    power: list[Array | None] = []
    for s in range(r.b.size):
        q_s = _combine(q, [(r.c[s], v), *zip(r.a_bar[s, :s], acc)])
        v_s = _combine(v, zip(r.a[s, :s], acc))
        a_s, p_s = rates(q_s, v_s) if t is None else rates(q_s, v_s, t + r.c[s])
        acc.append(a_s)
        power.append(p_s)
    q_new = _combine(q + h * v, zip(r.b_bar, acc))
    v_new = _combine(v, zip(r.b, acc))
    w_new = None if w is None else _combine(w, zip(r.b, power))
    return q_new, v_new, w_new


@dataclass(frozen=True)
class Integrator:
    """A fixed-step method: its name, rule, global order and evaluations per step."""

    name: str
    rule: NystromRule

    @property
    def order(self) -> int:
        """Global order of accuracy."""
        return self.rule.order

    @property
    def evaluations(self) -> int:
        """Evaluations of the rates per step (the rule's stages)."""
        return int(self.rule.b.size)

    def step(self, rates: Rates, q: Array, v: Array, w: Array | None, h: float) -> State:
        """One step ``h`` [s] from ``(q, v, w)`` (:func:`nystrom_step`)."""
        return nystrom_step(self.rule, rates, q, v, w, h)


INTEGRATORS: dict[str, Integrator] = {name: Integrator(name, rule) for name, rule in FIXED_STEP.items()}
