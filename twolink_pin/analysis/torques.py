r"""Motor torques along a prescribed motion, with and without the arm's springs.

At every sample the motor torque is the inverse dynamics (RNEA) of the motion,

.. math::

    \tau(t) = M(q)\ddot q + C(q, \dot q)\dot q + G(q) + D\dot q + K (q - q_0),

and without springs the last term is dropped.  Per joint ``i`` the profile reports the
peak :math:`\max_t |\tau_i|`, the RMS :math:`\sqrt{\overline{\tau_i^2}}` (time average by
the trapezoidal rule, or the plain mean over a set of poses), and from the power
:math:`P_i = \tau_i \dot q_i`: the net work :math:`\int P_i\,dt`, the positive work
:math:`\int \max(P_i, 0)\,dt` (what a motor that cannot regenerate spends) and the
absolute work :math:`\int |P_i|\,dt`, each exact for a power linear between samples.
Torques [N m], power [W], work [J].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..checks import FloatArray
from ..model.arm import Arm
from ..model.passive import spring_torque
from .motions import Motion


def positive_part_integral(p: FloatArray, t: FloatArray) -> FloatArray:
    """``int max(p, 0) dt`` of ``p`` linear between samples; ``p`` ``(N, ...)``, ``t`` ``(N,)``."""
    p0, p1 = p[:-1], p[1:]
    dt = np.diff(t).reshape((-1,) + (1,) * (p.ndim - 1))
    both = np.maximum(p0, 0) + np.maximum(p1, 0)
    same_sign = (p0 >= 0) == (p1 >= 0)
    span = np.abs(p0) + np.abs(p1)
    crossing = 0.5 * np.maximum(p0, p1) ** 2 / np.where(span > 0, span, 1.0)
    area = np.where(same_sign, 0.5 * both, crossing) * dt
    return area.sum(axis=0)


@dataclass(frozen=True)
class TorqueProfile:
    """Motor torque along a motion and its statistics (``nv`` joints, ``N`` samples).

    Attributes:
        motion: The :class:`Motion`.
        tau: Motor torque [N m], ``(N, nv)``.
        power: Motor power ``tau * v`` [W], ``(N, nv)``.
        peak: ``max |tau|`` per joint [N m].
        rms: RMS torque per joint [N m].
        net_work: ``int tau v dt`` per joint [J].
        positive_work: ``int max(tau v, 0) dt`` per joint [J].
        absolute_work: ``int |tau v| dt`` per joint [J].
        label: What springs the torque is for (``"no springs"``, ``"arm's springs"``...).
    """

    motion: Motion
    tau: FloatArray
    power: FloatArray
    peak: FloatArray
    rms: FloatArray
    net_work: FloatArray
    positive_work: FloatArray
    absolute_work: FloatArray
    label: str

    @property
    def rms_total(self) -> float:
        """``sqrt(sum_i rms_i^2)`` [N m]: the RMS of the torque vector's norm."""
        return float(np.sqrt(np.sum(self.rms**2)))

    def to_dict(self, samples: bool = False) -> dict:
        """The statistics as JSON-ready values [N m, J]; with ``samples``, also the torque history."""
        out = {
            "label": self.label, "peak": self.peak.tolist(), "rms": self.rms.tolist(), "rms_total": self.rms_total,
            "net_work": self.net_work.tolist(), "positive_work": self.positive_work.tolist(),
            "absolute_work": self.absolute_work.tolist(),
        }
        if samples:
            out["tau"] = self.tau.tolist()
        return out


def profile_from_torque(motion: Motion, tau: FloatArray, label: str) -> TorqueProfile:
    """Statistics of a given torque history ``tau`` ``(N, nv)`` [N m] along ``motion``."""
    tau = np.asarray(tau, dtype=float)
    power = tau * motion.v
    rms = np.sqrt(motion.weights @ tau**2)
    if motion.timed and len(motion) > 1:
        net = np.asarray(np.trapezoid(power, motion.t, axis=0), dtype=float)  # (nv,): one per joint
        pos = positive_part_integral(power, motion.t)
        absolute = pos + positive_part_integral(-power, motion.t)
    else:
        net = pos = absolute = np.zeros(motion.nv)
    return TorqueProfile(motion=motion, tau=tau, power=power, peak=np.max(np.abs(tau), axis=0), rms=rms,
                         net_work=net, positive_work=pos, absolute_work=absolute, label=label)


def passive_free_torque(arm: Arm, motion: Motion) -> FloatArray:
    """``M a + C v + G + D v`` [N m] along ``motion``, ``(N, nv)``: the motor torque without springs."""
    motion.check_arm(arm)
    out = np.empty_like(motion.q)
    for i in range(len(motion)):
        out[i] = arm.inverse_dynamics(motion.q[i], motion.v[i], motion.a[i])
    return out + spring_torque(arm.stiffness, arm.rest_angles, motion.q)


@dataclass(frozen=True)
class TorqueComparison:
    """The motor torque along one motion with the arm's springs and without any."""

    with_springs: TorqueProfile
    without_springs: TorqueProfile

    @property
    def rms_saving(self) -> FloatArray:
        """``1 - rms_with / rms_without`` per joint (0 where both are zero)."""
        a, b = self.with_springs.rms, self.without_springs.rms
        return np.where(b > 0, 1.0 - a / np.where(b > 0, b, 1.0), 0.0)

    def to_dict(self, samples: bool = False) -> dict:
        """Both profiles and the RMS saving as JSON-ready values (``samples`` as in :meth:`TorqueProfile.to_dict`)."""
        return {"with_springs": self.with_springs.to_dict(samples),
                "without_springs": self.without_springs.to_dict(samples),
                "rms_saving": self.rms_saving.tolist()}


def torque_profile(arm: Arm, motion: Motion, *, springs: bool = True) -> TorqueProfile:
    """The motor torque profile of ``arm`` along ``motion`` (with its springs unless ``springs=False``)."""
    base = passive_free_torque(arm, motion)
    if not springs:
        return profile_from_torque(motion, base, "no springs")
    tau = base - spring_torque(arm.stiffness, arm.rest_angles, motion.q)
    return profile_from_torque(motion, tau, "arm's springs")


def compare_torques(arm: Arm, motion: Motion) -> TorqueComparison:
    """:func:`torque_profile` with the arm's springs and without any springs."""
    base = passive_free_torque(arm, motion)
    with_springs = base - spring_torque(arm.stiffness, arm.rest_angles, motion.q)
    return TorqueComparison(profile_from_torque(motion, with_springs, "arm's springs"),
                            profile_from_torque(motion, base, "no springs"))
