r"""Choosing torsion springs that minimise the RMS motor torque over a motion.

The motor torque of joint ``i`` along a motion is
:math:`\tau_i(t) = b_i(t) + k_i\,q_i(t) - c_i` with :math:`b = M\ddot q + C\dot q + G + D\dot q`
(everything but the spring) and :math:`c_i = k_i q_{0,i}` the spring's preload.  It is
linear in :math:`(k_i, c_i)`, so the design

.. math::

    \min_{k, q_0} \sum_i \overline{\tau_i(t)^2}
    \quad \text{s.t.} \quad k^{lo}_i \le k_i \le k^{hi}_i,\ k_i \ge 0,\
    q_{0}^{lo} \le q_{0,i} \le q_{0}^{hi}

is a bounded linear least-squares problem, and it separates into one per joint
(a spring acts only on its own joint).  Each is solved by ``scipy.optimize.lsq_linear``
in :math:`(k_i, c_i)` with the stiffness bounds; if the recovered rest angle
:math:`q_{0,i} = c_i / k_i` breaks its bounds, the convex problem's optimum lies on a
face :math:`c_i = q_0^{lo} k_i` or :math:`c_i = q_0^{hi} k_i`, each a one-variable
bounded least-squares problem, and the better face is the answer.  The rest-angle
bounds also keep the problem well posed: without them a constant torque would be
approached by an ever softer spring wound ever further (:math:`k \to 0`,
:math:`q_0 \to \infty`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from ..checks import FloatArray
from ..errors import ParameterError
from ..model.arm import Arm
from ..model.parameters import Spring
from ..model.passive import spring_torque
from ._checks import BoundsArg, interval_bounds
from .motions import Motion
from .torques import TorqueProfile, passive_free_torque, profile_from_torque

#: Default rest-angle bounds [rad]: one full turn of preload either way.
DEFAULT_REST_BOUNDS = (-2.0 * math.pi, 2.0 * math.pi)




@dataclass(frozen=True)
class SpringDesign:
    """The springs that minimise the RMS motor torque over a motion.

    Attributes:
        springs: The optimal :class:`Spring` per joint (``stiffness == 0``: no spring).
        optimal: Torque profile with the optimal springs.
        references: Torque profiles to compare with, by label: ``"no springs"`` always, then the
            ``references`` given, then ``"arm's springs"`` when the arm has others.
        stiffness_bounds: ``(nv, 2)`` [N m/rad] used.
        rest_angle_bounds: ``(nv, 2)`` [rad] used.
        at_bound: Per joint, which bounds are active (``"k_lo"``, ``"k_hi"``, ``"q0_lo"``, ``"q0_hi"``).
    """

    springs: tuple[Spring, ...]
    optimal: TorqueProfile
    references: dict[str, TorqueProfile]
    stiffness_bounds: FloatArray
    rest_angle_bounds: FloatArray
    at_bound: tuple[tuple[str, ...], ...]

    @property
    def stiffness(self) -> FloatArray:
        """The optimal stiffness per joint [N m/rad], ``(nv,)``."""
        return np.array([s.stiffness for s in self.springs])

    @property
    def rest_angles(self) -> FloatArray:
        """The optimal rest angle per joint [rad], ``(nv,)``."""
        return np.array([s.rest_angle for s in self.springs])

    def saving(self, reference: str = "no springs") -> float:
        """``1 - rms_total(optimal) / rms_total(reference)`` (fraction of the RMS torque saved)."""
        ref = self.references[reference].rms_total
        return 1.0 - self.optimal.rms_total / ref if ref > 0 else 0.0

    def saving_per_joint(self, reference: str = "no springs") -> FloatArray:
        """``1 - rms_i(optimal) / rms_i(reference)`` per joint, ``(nv,)`` (0 where the reference is 0)."""
        ref = self.references[reference].rms
        return np.where(ref > 0, 1.0 - self.optimal.rms / np.where(ref > 0, ref, 1.0), 0.0)

    def to_dict(self) -> dict:
        """The design as JSON-ready values: springs, profiles, savings, bounds [N m/rad, rad]."""
        return {
            "springs": [{"stiffness": s.stiffness, "rest_angle": s.rest_angle} for s in self.springs],
            "optimal": self.optimal.to_dict(),
            "references": {k: v.to_dict() for k, v in self.references.items()},
            "saving": {k: self.saving(k) for k in self.references},
            "saving_per_joint": {k: self.saving_per_joint(k).tolist() for k in self.references},
            "stiffness_bounds": self.stiffness_bounds.tolist(),
            "rest_angle_bounds": self.rest_angle_bounds.tolist(),
            "at_bound": [list(b) for b in self.at_bound],
            "motion": self.optimal.motion.description,
        }


def _lsq(columns: FloatArray, rhs: FloatArray, lower: FloatArray, upper: FloatArray) -> tuple[FloatArray, float]:
    # A tiny ridge on the stiffness makes a rank-deficient problem (e.g. one pose) pick
    # the softest optimal spring; it moves a well-posed optimum by ~1e-16 relative.
    scale = float(np.linalg.norm(columns)) or 1.0
    ridge = np.zeros((1, columns.shape[1]))
    ridge[0, 0] = 1e-9 * scale
    a = np.vstack([columns, ridge])
    b = np.concatenate([rhs, [0.0]])
    sol = scipy.optimize.lsq_linear(a, b, bounds=(lower, upper), method="bvls", tol=1e-14)
    x = np.clip(sol.x, lower, upper)
    return x, float(np.sum((columns @ x - rhs) ** 2))


def _design_joint(b: FloatArray, q: FloatArray, sw: FloatArray, k_bounds: FloatArray,
                  q0_bounds: FloatArray) -> tuple[float, float]:
    """Optimal (k, q0) of one joint: min sum w (b + k q - c)^2, c = k q0."""
    rhs = -sw * b
    klo, khi = k_bounds
    qlo, qhi = q0_bounds
    x, _ = _lsq(np.column_stack([sw * q, -sw]), rhs, np.array([klo, -np.inf]), np.array([khi, np.inf]))
    k, c = float(x[0]), float(x[1])
    tiny = 1e-12 * max(1.0, abs(c))
    if k > 0 and qlo <= c / k <= qhi:
        return k, c / k
    if k <= 0 and abs(c) <= tiny and qlo <= 0.0 <= qhi:
        return 0.0, 0.0
    best: tuple[float, float, float] | None = None
    for face in (qlo, qhi):
        if not np.isfinite(face):
            continue
        xk, cost = _lsq((sw * (q - face))[:, np.newaxis], rhs, np.array([klo]), np.array([khi]))
        if best is None or cost < best[0]:
            best = (cost, float(xk[0]), float(face))
    if best is None:  # both rest bounds infinite and k = 0 with a preload: not attainable
        return max(klo, 0.0), 0.0
    return best[1], best[2]


def design_springs(
    arm: Arm,
    motion: Motion,
    *,
    stiffness_bounds: BoundsArg = None,
    rest_angle_bounds: BoundsArg = DEFAULT_REST_BOUNDS,
    references: Mapping[str, Sequence[Spring]] | None = None,
) -> SpringDesign:
    """The springs (stiffness [N m/rad], rest angle [rad]) minimising the RMS motor torque.

    Args:
        arm: The arm; its own springs are replaced, its damping kept.
        motion: The :class:`Motion` to perform (or poses to hold), ``nv`` columns.
        stiffness_bounds: ``(lo, hi)`` [N m/rad] for every joint, one pair per joint, or
            a mapping joint -> pair; ``None`` entries are unbounded. Default ``[0, inf)``.
        rest_angle_bounds: ``(lo, hi)`` [rad], same forms; default ``(-2 pi, 2 pi)``.
        references: Spring sets to compare with, by label (e.g. the paper's, which the
            reproduction and ``twolink design-springs`` pass as ``"paper springs"``).
            ``"no springs"`` comes first, and ``"arm's springs"`` last when the arm has
            springs other than these.

    Raises:
        StateError: the motion's joint count differs from the arm's.
        ParameterError: a lower bound above its upper bound, or a negative stiffness bound.
    """
    motion.check_arm(arm)
    kb = interval_bounds(arm, stiffness_bounds, "stiffness_bounds", lower_limit=0.0, unit=" N m/rad")
    qb = interval_bounds(arm, rest_angle_bounds, "rest_angle_bounds", unit=" rad")
    base = passive_free_torque(arm, motion)
    sw = np.sqrt(motion.weights)
    springs = []
    flags = []
    for i in range(arm.nv):
        k, q0 = _design_joint(base[:, i], motion.q[:, i], sw, kb[i], qb[i])
        springs.append(Spring(k, q0))
        tol_k = 1e-9 * max(1.0, abs(k))
        active = [name for name, hit in (
            ("k_lo", kb[i, 0] > 0 and abs(k - kb[i, 0]) <= tol_k), ("k_hi", abs(k - kb[i, 1]) <= tol_k),
            ("q0_lo", k > 0 and abs(q0 - qb[i, 0]) <= 1e-9 * max(1.0, abs(q0))),
            ("q0_hi", k > 0 and abs(q0 - qb[i, 1]) <= 1e-9 * max(1.0, abs(q0))),
        ) if hit]
        flags.append(tuple(active))

    def with_springs(set_: Sequence[Spring], label: str) -> TorqueProfile:
        k = np.array([s.stiffness for s in set_])
        q0 = np.array([s.rest_angle for s in set_])
        return profile_from_torque(motion, base - spring_torque(k, q0, motion.q), label)

    refs: dict[str, TorqueProfile] = {"no springs": profile_from_torque(motion, base, "no springs")}
    given = dict(references or {})
    for label, set_ in given.items():
        if len(set_) != arm.nv:
            raise ParameterError(f"reference springs {label!r} give {len(set_)} springs for {arm.nv} joints",
                                 name="references", value=label)
        refs[label] = with_springs(set_, label)
    if np.any(arm.stiffness > 0) and all(tuple(arm.springs) != tuple(s) for s in given.values()):
        refs["arm's springs"] = with_springs(arm.springs, "arm's springs")
    return SpringDesign(springs=tuple(springs), optimal=with_springs(springs, "optimal springs"), references=refs,
                        stiffness_bounds=kb, rest_angle_bounds=qb, at_bound=tuple(flags))
