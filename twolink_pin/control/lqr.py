r"""LQR about an equilibrium, or about any pose held by a constant torque.

About the state :math:`\bar x = (\bar q, 0)` held by :math:`\bar\tau = G(\bar q) + K(\bar q - q_0)`
the arm is :math:`\delta\dot x = A\,\delta x + B\,\delta\tau`
(:func:`twolink_pin.model.linearisation.linearise`: ABA derivatives, springs and dampers
included).  The continuous-time LQR minimises
:math:`\int_0^\infty \delta x^T Q\,\delta x + \delta\tau^T R\,\delta\tau\,dt`:

.. math::

    A^T P + P A - P B R^{-1} B^T P + Q = 0, \qquad
    \tau = \bar\tau - R^{-1} B^T P\,(x - \bar x)

(the Riccati equation by ``scipy.linalg.solve_continuous_are``).  Near :math:`\bar x`
a small perturbation decays as :math:`e^{\lambda t}` with :math:`\lambda` the
eigenvalues of :math:`A - B K_{lqr}` (:attr:`LQR.closed_loop_eigenvalues`); far from
it the nonlinear arm, and saturation, decide: :func:`~twolink_pin.control.batch.region_of_attraction`
estimates how far.  ``Q`` weighs [rad^-2] and [(rad/s)^-2], ``R`` [(N m)^-2].
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from ..checks import FloatArray, joint_vector
from ..errors import ParameterError
from ..model.arm import Arm
from ..model.linearisation import LinearModel, linearise
from .base import Controller
from .gains import check_holdable, gain_matrix


class LQR(Controller):
    """``tau = tau_hold - K_lqr (x - x_ref)`` from the Riccati equation of the linearised arm.

    Args:
        arm: The arm.
        q_ref: Pose to stabilise [rad], ``(nv,)``; held by ``tau_ref``.
        Q: State weight, ``(2 nv, 2 nv)`` (a number or ``2 nv`` numbers give a diagonal),
            positive semidefinite; state order ``(q, v)``.  Default identity.
        R: Torque weight, ``(nv, nv)``, positive definite.  Default ``0.01 I``.
        tau_ref: Constant torque [N m] that holds ``q_ref``; default the holding torque
            ``G(q_ref) + K (q_ref - q0)`` (zero at a free equilibrium).
        torque_limit: Per-joint limit [N m], or ``None``.

    Raises:
        ParameterError: bad weights, ``tau_ref`` that does not hold ``q_ref``, a pose the
            linearised arm cannot stabilise (Riccati has no stabilising solution), or a
            limit below ``tau_ref``.
    """

    name = "lqr"

    def __init__(self, arm: Arm, q_ref: ArrayLike, *, Q: ArrayLike = 1.0, R: ArrayLike = 0.01,
                 tau_ref: ArrayLike | None = None, torque_limit: ArrayLike | None = None) -> None:
        super().__init__(arm, torque_limit)
        nv = arm.nv
        state_names = [f"q[{n}]" for n in arm.joint_names] + [f"v[{n}]" for n in arm.joint_names]
        self.Q = gain_matrix(Q, "Q", state_names, definite=False, unit="weight per state^2")
        self.R = gain_matrix(R, "R", arm.joint_names, definite=True, unit="(N m)^-2")
        self.q_ref = joint_vector(q_ref, "q_ref", arm.joint_names)
        tau = None if tau_ref is None else joint_vector(tau_ref, "tau_ref", arm.joint_names)
        self.linear: LinearModel = linearise(arm, self.q_ref, np.zeros(nv), tau)
        if not self.linear.is_equilibrium:
            raise ParameterError(f"tau_ref = {np.asarray(tau).tolist()} N m does not hold q_ref = "
                                 f"{self.q_ref.tolist()} rad (acceleration {self.linear.drift[nv:].tolist()} rad/s^2)",
                                 name="tau_ref", value=np.asarray(tau).tolist())
        self.tau_ref = np.asarray(self.linear.tau, dtype=float)
        self.x_ref = np.concatenate([self.q_ref, np.zeros(nv)])
        a, b = self.linear.A, self.linear.B
        try:
            p = scipy.linalg.solve_continuous_are(a, b, self.Q, self.R)
        except (ValueError, np.linalg.LinAlgError) as err:
            raise ParameterError(f"no stabilising LQR about q_ref = {self.q_ref.tolist()} rad with these Q, R "
                                 f"({err})", name="Q", value=np.diag(self.Q).tolist()) from err
        self.P = 0.5 * (p + p.T)
        self.K = np.linalg.solve(self.R, b.T @ self.P)
        self.closed_loop = a - b @ self.K
        self.closed_loop_eigenvalues = np.linalg.eigvals(self.closed_loop)
        if not np.all(self.closed_loop_eigenvalues.real < 0):
            raise ParameterError(f"the LQR about q_ref = {self.q_ref.tolist()} rad is not stabilising (closed-loop "
                                 f"eigenvalues {np.round(self.closed_loop_eigenvalues, 4).tolist()}): is (A, B) "
                                 "stabilisable and (A, Q) detectable?", name="Q", value=np.diag(self.Q).tolist())
        check_holdable(self.torque_limit, self.tau_ref, arm.joint_names, f"q_ref = {self.q_ref.tolist()} rad")

    @property
    def decay_rate(self) -> float:
        """``-max Re(lambda)`` [1/s]: the slowest closed-loop decay rate near ``x_ref``."""
        return float(-np.max(self.closed_loop_eigenvalues.real))

    def target(self, t: float) -> FloatArray:
        """``q_ref`` [rad], at every time."""
        return self.q_ref

    def law_batch(self, t: float, q: FloatArray, v: FloatArray) -> FloatArray:
        """``tau_ref - K (x - x_ref)`` [N m] of ``B`` states ``(B, nv)`` (linear: no per-row loop)."""
        dx = np.concatenate([q - self.q_ref, v], axis=1)
        return self.tau_ref - dx @ self.K.T

    def describe(self) -> str:
        """One line: the pose, its holding torque, the decay rate and the limit."""
        return (f"LQR about q_ref = {np.round(self.q_ref, 4).tolist()} rad held by "
                f"{np.round(self.tau_ref, 4).tolist()} N m, slowest closed-loop decay {self.decay_rate:.4g} 1/s"
                + ("" if self.torque_limit is None else f", torque limit {self.torque_limit.tolist()} N m"))
