"""The passive joint terms of an arm, per joint: springs, damping, and gravity's size.

Resolving what a caller passes (a mapping joint name -> value that changes only the
joints it names, or a sequence that gives every joint) against an arm's own values,
with every value checked.  Used by :func:`twolink_pin.load_arm` and
:meth:`twolink_pin.Arm.replace`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..checks import FloatArray
from ..errors import ParameterError
from .parameters import Spring

SpringsArg = Mapping[str, Spring] | Sequence[Spring | None] | None
DampingArg = Mapping[str, float] | Sequence[float] | None


def resolve_gravity(gravity: float) -> float:
    """Check a gravity magnitude [m/s^2]."""
    try:
        g = float(gravity)
    except (TypeError, ValueError) as err:
        raise ParameterError(f"gravity must be a number, got {gravity!r}", name="gravity", value=gravity) from err
    if not math.isfinite(g) or g < 0.0:
        raise ParameterError(f"gravity must be finite and >= 0 m/s^2, got {gravity!r}", name="gravity", value=gravity)
    return g


def resolve_springs(joint_names: Sequence[str], base: Sequence[Spring], override: SpringsArg) -> list[Spring]:
    """Per-joint springs: ``base`` with ``override`` applied (mapping or full sequence)."""
    out = list(base)
    if override is None:
        return out
    if isinstance(override, Mapping):
        for name, spring in override.items():
            if name not in joint_names:
                raise ParameterError(
                    f"springs names unknown joint {name!r}; joints are {', '.join(joint_names)}", name=str(name)
                )
            out[list(joint_names).index(name)] = _as_spring(name, spring)
        return out
    items = list(override)
    if len(items) != len(joint_names):
        raise ParameterError(
            f"springs must give {len(joint_names)} values (joints {', '.join(joint_names)}), got {len(items)}",
            name="springs",
        )
    return [_as_spring(n, s) for n, s in zip(joint_names, items)]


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
    """Per-joint damping [N m s/rad]: ``base`` with ``override`` applied."""
    out = np.array(base, dtype=float)
    if override is None:
        return out
    if isinstance(override, Mapping):
        pairs = list(override.items())
        for name, _ in pairs:
            if name not in joint_names:
                raise ParameterError(
                    f"damping names unknown joint {name!r}; joints are {', '.join(joint_names)}", name=str(name)
                )
    else:
        values = list(np.atleast_1d(np.asarray(override, dtype=object)))
        if len(values) != len(joint_names):
            raise ParameterError(
                f"damping must give {len(joint_names)} values (joints {', '.join(joint_names)}), got {len(values)}",
                name="damping",
            )
        pairs = list(zip(joint_names, values))
    for name, value in pairs:
        try:
            d = float(value)
        except (TypeError, ValueError) as err:
            raise ParameterError(f"damping[{name}] must be a number, got {value!r}", name=f"damping[{name}]") from err
        if not math.isfinite(d) or d < 0.0:
            raise ParameterError(
                f"damping[{name}] must be finite and >= 0 N m s/rad, got {value!r}",
                name=f"damping[{name}]", value=value,
            )
        out[list(joint_names).index(name)] = d
    return out
