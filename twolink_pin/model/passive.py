"""The passive joint terms of an arm, per joint: springs, damping, and gravity's size.

The one home of the passive torques outside the compiled kernels and the independent
references: a linear torsion spring's torque ``-k (q - q0)`` and energy
``1/2 k (q - q0)^2``, a viscous damper's torque ``-d q'``.  The functions take per-joint
arrays (or floats) and broadcast over leading axes, so a batch ``(B, nv)`` of states
passes as one.

It also resolves what a caller passes (a mapping joint name -> value that changes only
the joints it names, or a sequence that gives every joint) against an arm's own values,
with every value checked.  Used by :func:`twolink_pin.load_arm` and
:meth:`twolink_pin.Arm.replace`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike

from ..checks import FloatArray, nonnegative, real
from ..errors import ParameterError

#: A per-joint value: a float for one joint, an array ``(..., nv)`` for several.
Value = TypeVar("Value", float, FloatArray)


def spring_torque(stiffness: Value, rest_angle: Value, q: Value) -> Value:
    """The springs' torque ``-k (q - q0)`` [N m] at the angles ``q`` [rad].

    Computed as ``k (q0 - q)``: the same bits (IEEE subtraction and multiplication are
    symmetric in sign), one array operation fewer."""
    return stiffness * (rest_angle - q)


def damping_torque(damping: Value, v: Value) -> Value:
    """The dampers' torque ``-d q'`` [N m] at the rates ``v`` [rad/s]."""
    return -damping * v


def passive_torque(stiffness: Value, rest_angle: Value, damping: Value, q: Value, v: Value) -> Value:
    """Spring plus damping torque ``-k (q - q0) - d q'`` [N m]: the bits of
    ``spring_torque + damping_torque``."""
    return stiffness * (rest_angle - q) - damping * v


def spring_energy(stiffness: Value, rest_angle: Value, q: Value) -> Value:
    """Elastic energy ``1/2 k (q - q0)^2`` [J] per joint (sum the last axis for an arm's)."""
    return 0.5 * stiffness * (q - rest_angle) ** 2


@dataclass(frozen=True)
class Spring:
    """A linear torsion spring on one joint: torque = -stiffness (q - rest_angle).

    Attributes:
        stiffness: Spring constant k [N m/rad], >= 0.
        rest_angle: Joint angle q0 at which the spring is relaxed [rad] (eq. 26).
    """

    stiffness: float
    rest_angle: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "stiffness", nonnegative(self.stiffness, "stiffness", "N m/rad", error=ParameterError))
        object.__setattr__(self, "rest_angle", real(self.rest_angle, "rest_angle", "rad", error=ParameterError))

    def torque(self, q: float) -> float:
        """Spring torque on the joint at angle ``q`` [rad], in [N m]."""
        return spring_torque(self.stiffness, self.rest_angle, float(q))

    def energy(self, q: float) -> float:
        """Elastic energy stored at angle ``q`` [rad], in [J]."""
        return spring_energy(self.stiffness, self.rest_angle, float(q))


SpringsArg = Mapping[str, Spring] | Sequence[Spring | None] | None
DampingArg = Mapping[str, float] | Sequence[float] | None


def resolve_gravity(gravity: float) -> float:
    """Check a gravity magnitude [m/s^2]."""
    return nonnegative(gravity, "gravity", "m/s^2", error=ParameterError)


def per_joint(what: str, joint_names: Sequence[str], base: Sequence[object],
              override: Mapping[str, object] | Sequence[object] | None) -> list[object]:
    """``base`` (one value per joint) with ``override`` applied: a mapping joint name ->
    value changes only the joints it names, a sequence gives every joint."""
    out = list(base)
    if override is None:
        return out
    if isinstance(override, Mapping):
        for name in override:
            if name not in joint_names:
                raise ParameterError(
                    f"{what} names unknown joint {name!r}; joints are {', '.join(joint_names)}", name=str(name)
                )
        for name, value in override.items():
            out[list(joint_names).index(name)] = value
        return out
    items = list(np.atleast_1d(np.asarray(override, dtype=object)))
    if len(items) != len(joint_names):
        raise ParameterError(
            f"{what} must give {len(joint_names)} values (joints {', '.join(joint_names)}), got {len(items)}",
            name=what,
        )
    return items


def resolve_springs(joint_names: Sequence[str], base: Sequence[Spring], override: SpringsArg) -> list[Spring]:
    """Per-joint springs: ``base`` with ``override`` applied (mapping or full sequence)."""
    return [_as_spring(n, s) for n, s in zip(joint_names, per_joint("springs", joint_names, base, override))]


def _as_spring(joint: str, spring: object) -> Spring:
    if spring is None:
        return Spring(0.0)
    if isinstance(spring, Spring):
        return spring
    if isinstance(spring, (int, float)):
        return Spring(float(spring))
    raise ParameterError(
        f"springs[{joint}] must be a Spring, a stiffness [N m/rad] or None, got {spring!r}",
        name=f"springs[{joint}]", value=spring,
    )


def resolve_damping(joint_names: Sequence[str], base: ArrayLike, override: DampingArg) -> FloatArray:
    """Per-joint damping [N m s/rad]: ``base`` with ``override`` applied (mapping or full sequence)."""
    values = per_joint("damping", joint_names, list(np.asarray(base, dtype=float)), override)
    return np.array([nonnegative(d, f"damping[{n}]", "N m s/rad", error=ParameterError)
                     for n, d in zip(joint_names, values)], dtype=float)
