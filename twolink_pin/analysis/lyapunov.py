r"""The largest Lyapunov exponent of an arm's motion, and the predictability horizon it implies.

Estimated from the variational equations along the motion (Benettin's method): a tangent
vector :math:`\delta x = (\delta q, \delta v)` obeys

.. math::

    \dot{\delta q} = \delta v, \qquad
    \dot{\delta v} = \frac{\partial a}{\partial q}\,\delta q + \frac{\partial a}{\partial v}\,\delta v

with the Jacobians of :meth:`Arm.forward_dynamics_derivatives` (Pinocchio's ABA
derivatives, see :func:`variational_rhs`); it is renormalised every :data:`RENORMALISE` seconds and
:math:`\lambda = \frac{1}{T}\sum_k \ln\|\delta x(t_k)\|`.  An error :math:`\delta_0`
grows to :math:`\Delta` in about :math:`t_h = \ln(\Delta/\delta_0)/\lambda`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import scipy.integrate

from ..errors import SimulationError
from ..model.arm import Arm
from ..model.passive import passive_torque

RENORMALISE = 0.5  # [s] between renormalisations of the tangent vector
HORIZON_ERROR = 0.1  # [rad] error at which a prediction is considered lost


def largest_lyapunov_exponent(
    arm: Arm, q0: Any, v0: Any, t_final: float, *, renormalise: float = RENORMALISE,
    rtol: float = 1e-9, atol: float = 1e-11, seed: int = 0,
) -> tuple[float, np.ndarray, np.ndarray]:
    """Largest Lyapunov exponent [1/s] over [0, t_final] from the variational equations.

    Returns ``(lambda, times, running)``: the estimate at ``t_final`` and the running
    estimate ``(1/t_k) sum ln ||dx||`` at each renormalisation time ``t_k`` [s].
    """
    nv = arm.nv
    rhs = variational_rhs(arm)
    rng = np.random.default_rng(seed)
    d = rng.normal(size=2 * nv)
    d /= np.linalg.norm(d)
    x = np.concatenate([np.asarray(q0, float), np.asarray(v0, float)])
    edges = np.arange(0.0, t_final + 0.5 * renormalise, renormalise)
    edges[-1] = t_final
    log_sum = 0.0
    running = []
    for t0, t1 in zip(edges[:-1], edges[1:]):
        sol = scipy.integrate.solve_ivp(rhs, (t0, t1), np.concatenate([x, d]), method="DOP853",
                                        rtol=rtol, atol=atol)
        if not sol.success:
            raise SimulationError(f"variational integration failed at t = {t0:.3g} s: {sol.message}", time=t0)
        y = sol.y[:, -1]
        x, d = y[:2 * nv], y[2 * nv:]
        norm = float(np.linalg.norm(d))
        log_sum += math.log(norm)
        d = d / norm
        running.append(log_sum / t1)
    return running[-1], edges[1:], np.array(running)


def variational_rhs(arm: Arm) -> Callable[[float, np.ndarray], np.ndarray]:
    """Right-hand side of the state and one tangent vector, ``y = [q, v, dq, dv]``, shape ``(4 nv,)``.

    The same quantities as :meth:`Arm.forward_dynamics` and
    :meth:`Arm.forward_dynamics_derivatives` (ABA and its derivatives at the total joint
    torque ``-K (q - q0) - D v``, then the passive terms' chain rule), from one Pinocchio
    call per evaluation and without the per-call argument checks, which would dominate
    the cost of this inner loop.
    """
    nv = arm.nv
    model, data = arm.model, arm.model.createData()
    k, rest, d = arm.stiffness, arm.rest_angles, arm.damping

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        q, v, dq, dv = y[:nv], y[nv:2 * nv], y[2 * nv:3 * nv], y[3 * nv:]
        a_q, a_v, m_inv = pin.computeABADerivatives(model, data, q, v, passive_torque(k, rest, d, q, v))
        m_inv = np.triu(m_inv) + np.triu(m_inv, 1).T
        jac_q = a_q - m_inv * k[np.newaxis, :]
        jac_v = a_v - m_inv * d[np.newaxis, :]
        return np.concatenate([v, data.ddq, dv, jac_q @ dq + jac_v @ dv])

    return rhs


def horizon(lam: float, initial_error: float, tolerated: float = HORIZON_ERROR) -> float:
    """Time [s] for an error ``initial_error`` to grow to ``tolerated`` at rate ``lam`` [1/s]:
    ``inf`` when ``lam <= 0`` (errors do not grow), 0 when ``initial_error`` is already
    ``tolerated`` or more (never negative)."""
    if lam <= 0:
        return math.inf
    return max(math.log(tolerated / initial_error) / lam, 0.0)
