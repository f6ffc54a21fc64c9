r"""The joint-torque regressor: the arm's dynamics as a linear map of its parameters.

.. math::

    \tau = Y(q, \dot q, \ddot q)\,\theta
         = Y_I(q, \dot q, \ddot q)\,\pi + \operatorname{diag}(q)\,k - (k q_0)
           + \operatorname{diag}(\dot q)\,d + \operatorname{diag}(\operatorname{sign}\dot q)\,f_c

from :math:`M \ddot q + C \dot q + G = \tau - K (q - q_0) - D \dot q - F_c\operatorname{sign}(\dot q)`.
:math:`Y_I` is Pinocchio's ``computeJointTorqueRegressor`` (gravity included, from the
model's gravity vector) and :math:`\pi` the ten inertial parameters of each moving
body in its joint frame, in Pinocchio's order ``m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy,
I_xz, I_yz, I_zz`` (the inertia about the joint-frame origin, not about the centre of
mass; fixed children merged into their parent body).  Per joint the passive columns
follow: spring stiffness ``k`` (column ``q_j``), the spring's ``k q0`` (column ``-1``:
the rest angle enters linearly only through this product), viscous damping ``d``
(column ``v_j``) and, when asked for, Coulomb friction ``fc`` (column ``sign v_j``).

Parameter names are ``KIND[JOINT]``: ``m[joint2]``, ``mx[joint2]``, ``Izz[joint1]``,
``k[joint1]``, ``kq0[joint1]``, ``d[joint1]``, ``fc[joint1]``.  Rows of a stacked
regressor are sample-major: row ``n nv + j`` is joint ``j`` at sample ``n``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..checks import FloatArray
from ..errors import IdentificationError
from ..model.arm import Arm

#: The ten inertial parameters of one body, Pinocchio's order, with units.
INERTIAL_KINDS: tuple[tuple[str, str], ...] = (
    ("m", "kg"), ("mx", "kg m"), ("my", "kg m"), ("mz", "kg m"),
    ("Ixx", "kg m^2"), ("Ixy", "kg m^2"), ("Iyy", "kg m^2"), ("Ixz", "kg m^2"), ("Iyz", "kg m^2"), ("Izz", "kg m^2"),
)
#: The passive parameters of one joint, with units (``fc`` only when friction is asked for).
PASSIVE_KINDS: tuple[tuple[str, str], ...] = (("k", "N m/rad"), ("kq0", "N m"), ("d", "N m s/rad"), ("fc", "N m"))


@dataclass(frozen=True)
class Parameter:
    """One column of the regressor.

    Attributes:
        name: ``KIND[JOINT]``, e.g. ``"mx[joint2]"``.
        kind: ``"m"``, ``"mx"``, ..., ``"Izz"``, ``"k"``, ``"kq0"``, ``"d"`` or ``"fc"``.
        joint: Index of the joint (Pinocchio's order).
        joint_name: Name of the joint.
        unit: SI unit of the parameter.
    """

    name: str
    kind: str
    joint: int
    joint_name: str
    unit: str

    @property
    def inertial(self) -> bool:
        """True for the ten inertial parameters of a body, False for spring, damping, friction."""
        return self.kind not in {k for k, _ in PASSIVE_KINDS}


def standard_parameters(arm: Arm, *, friction: bool = False) -> tuple[Parameter, ...]:
    """Every column of :func:`regressor`: 10 inertial parameters per body, then per joint
    ``k``, ``kq0``, ``d`` (and ``fc`` with ``friction``)."""
    out = []
    for j, joint in enumerate(arm.joint_names):
        out += [Parameter(f"{kind}[{joint}]", kind, j, joint, unit) for kind, unit in INERTIAL_KINDS]
    passive = PASSIVE_KINDS if friction else PASSIVE_KINDS[:3]
    for j, joint in enumerate(arm.joint_names):
        out += [Parameter(f"{kind}[{joint}]", kind, j, joint, unit) for kind, unit in passive]
    return tuple(out)


def parameter_values(arm: Arm, *, friction: bool = False, coulomb: ArrayLike | None = None) -> FloatArray:
    """The arm's own values of :func:`standard_parameters` (``coulomb`` [N m] per joint, default 0)."""
    model = arm.model
    inertial = [np.asarray(model.inertias[model.getJointId(j)].toDynamicParameters()) for j in arm.joint_names]
    k, rest, d = arm.stiffness, arm.rest_angles, arm.damping
    fc = np.zeros(arm.nv) if coulomb is None else np.asarray(coulomb, dtype=float)
    passive = [np.array([k[j], k[j] * rest[j], d[j], fc[j]][: 4 if friction else 3]) for j in range(arm.nv)]
    return np.concatenate(inertial + passive)


def regressor(arm: Arm, q: ArrayLike, v: ArrayLike, a: ArrayLike, *, friction: bool = False) -> FloatArray:
    """The stacked regressor ``Y``, shape ``(N nv, p)``, at N samples of angles ``q``
    [rad], velocities ``v`` [rad/s] and accelerations ``a`` [rad/s^2], each ``(N, nv)``.

    ``Y @ parameter_values(arm)`` is the motor torque [N m] :meth:`Arm.inverse_dynamics`
    gives (plus friction), stacked sample-major.
    """
    q, v, a = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, v, a))
    n, nv = q.shape
    model = arm.model
    data = model.createData()
    ids = [model.getJointId(j) for j in arm.joint_names]
    if ids != list(range(1, nv + 1)):  # Pinocchio numbers the joints depth-first, as joint_names
        raise IdentificationError(f"{arm.source}: joints are not numbered 1..{nv} in Pinocchio's model",
                                  name="arm")
    n_passive = 4 if friction else 3
    out = np.zeros((n * nv, 10 * nv + n_passive * nv))
    for i in range(n):
        out[i * nv:(i + 1) * nv, :10 * nv] = pin.computeJointTorqueRegressor(model, data, q[i], v[i], a[i])
    rows = np.arange(n)[:, np.newaxis] * nv + np.arange(nv)[np.newaxis, :]  # (N, nv)
    cols = 10 * nv + np.arange(nv)[np.newaxis, :] * n_passive
    for col_offset, values in enumerate((q, -np.ones_like(q), v, np.sign(v))[:n_passive]):
        out[rows.ravel(), np.broadcast_to(cols + col_offset, (n, nv)).ravel()] = values.ravel()
    return out


def parameter_index(name: str, parameters: Sequence[Parameter], *, what: str = "parameter") -> int:
    """Index of ``name`` in ``parameters``: ``KIND[JOINT]`` (``mx[joint2]``) or the short
    form ``KIND<n>`` with the joint's 1-based position (``mx2``, ``k1``, ``kq01``)."""
    names = [p.name for p in parameters]
    if name in names:
        return names.index(name)
    kinds = sorted({p.kind for p in parameters}, key=[p.kind for p in parameters].index)
    joints = ", ".join(sorted({p.joint_name for p in parameters}))
    for kind in sorted(kinds, key=len, reverse=True):  # "kq0" before "k": kq01 is kq0 of joint 1
        rest = name[len(kind):]
        if name.startswith(kind) and rest.isdigit():
            for i, p in enumerate(parameters):
                if p.kind == kind and p.joint == int(rest) - 1:
                    return i
    raise IdentificationError(
        f"{what} {name!r} is not a parameter of this arm; expected KIND[JOINT] or KIND<n> (n = 1 for the first "
        f"joint) with KIND one of {', '.join(kinds)} and JOINT one of {joints}",
        name=what, value=name)
