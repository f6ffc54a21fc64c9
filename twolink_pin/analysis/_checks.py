"""Argument checks of the analysis modules' design variables (not public); the checks
every module shares are in :mod:`twolink_pin.checks`."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..checks import finite_array
from ..errors import ParameterError, StateError
from ..model.arm import Arm

#: Bounds of a design variable: one (lo, hi) for every joint, a (lo, hi) or None per
#: joint, or a mapping joint -> (lo, hi); ``None`` in a pair or for all is unbounded.
BoundsArg = (
    Sequence[float | None] | Sequence[Sequence[float | None] | None] | Mapping[str, Sequence[float | None]] | None
)


def angle_box(arm: Arm, bounds: Sequence[Sequence[float]] | ArrayLike | None,
              default: tuple[float, float] = (-np.pi, np.pi), name: str = "bounds") -> np.ndarray:
    """A per-joint interval ``[lo, hi]`` as an array of shape ``(nv, 2)``.

    ``None`` gives ``default`` for every joint; one pair is repeated for every joint.
    An interval with ``lo >= hi`` (empty or a single point) is refused.
    """
    if bounds is None:
        box = np.tile(np.asarray(default, dtype=float), (arm.nv, 1))
    else:
        try:
            box = np.asarray(bounds, dtype=float)
        except (TypeError, ValueError) as err:
            raise StateError(f"{name} must be (lo, hi) pairs [rad], got {bounds!r}", name=name, value=bounds) from err
        if box.shape == (2,):
            box = np.tile(box, (arm.nv, 1))
        if box.shape != (arm.nv, 2):
            raise StateError(
                f"{name} must give one (lo, hi) pair per joint ({arm.nv}: {', '.join(arm.joint_names)}), "
                f"got shape {box.shape}",
                name=name, expected=f"shape ({arm.nv}, 2)", value=box.shape,
            )
    box = finite_array(box, name)
    for i, (lo, hi) in enumerate(box):
        if not lo < hi:
            raise StateError(
                f"{name} for joint '{arm.joint_names[i]}' is empty: [{lo:g}, {hi:g}] rad (need lo < hi)",
                name=name, expected="lo < hi", value=(float(lo), float(hi)),
            )
    return box


def interval_bounds(arm: Arm, bounds: BoundsArg, name: str, *, lower_limit: float = -np.inf,
                    unit: str = "") -> np.ndarray:
    """Per-joint ``[lo, hi]`` bounds for a design variable, shape ``(nv, 2)``.

    ``bounds`` is ``None`` (no bounds), one ``(lo, hi)`` pair for all joints, a sequence
    of pairs (``None`` entries mean unbounded) or a mapping joint name -> pair.
    ``lo > hi`` or ``lo < lower_limit`` is refused with :class:`ParameterError`.
    """
    out = np.tile([lower_limit, np.inf], (arm.nv, 1)).astype(float)
    if bounds is None:
        return out
    if isinstance(bounds, dict):
        unknown = set(bounds) - set(arm.joint_names)
        if unknown:
            raise ParameterError(
                f"{name}: unknown joint(s) {', '.join(sorted(unknown))}; the arm's joints are "
                f"{', '.join(arm.joint_names)}", name=name, value=sorted(unknown))
        items = [bounds.get(j) for j in arm.joint_names]
    else:
        seq = list(bounds)
        if len(seq) == 2 and all(x is None or np.isscalar(x) for x in seq):
            items = [tuple(seq)] * arm.nv
        elif len(seq) == arm.nv:
            items = seq
        else:
            raise ParameterError(
                f"{name} must be one (lo, hi) pair or one per joint ({arm.nv}), got {bounds!r}",
                name=name, value=bounds)
    for i, item in enumerate(items):
        if item is None:
            continue
        try:
            lo, hi = (np.nan if x is None else float(x) for x in item)
        except (TypeError, ValueError) as err:
            raise ParameterError(f"{name} for joint '{arm.joint_names[i]}' must be (lo, hi), got {item!r}",
                                 name=name, value=item) from err
        lo = lower_limit if np.isnan(lo) else lo
        hi = np.inf if np.isnan(hi) else hi
        if lo > hi:
            raise ParameterError(
                f"{name} for joint '{arm.joint_names[i]}': lower bound {lo:g}{unit} > upper bound {hi:g}{unit}",
                name=name, value=(lo, hi))
        if lo < lower_limit:
            raise ParameterError(
                f"{name} for joint '{arm.joint_names[i]}': lower bound {lo:g}{unit} is below {lower_limit:g}{unit}",
                name=name, value=(lo, hi))
        out[i] = (lo, hi)
    return out
