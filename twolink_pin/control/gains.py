"""Feedback gains and torque limits: checked once, in one place, for every controller.

A gain is given as a scalar (the same on every joint), one value per joint (a diagonal
matrix) or a full ``(nv, nv)`` matrix; it comes back as a symmetric ``(nv, nv)`` float
array.  Units: stiffness gains ``kp`` [N m/rad], damping gains ``kd`` [N m s/rad]
(computed torque: [1/s^2] and [1/s], its gains multiply accelerations).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..checks import FloatArray, finite_array
from ..errors import ParameterError


def gain_matrix(value: ArrayLike, name: str, joint_names: Sequence[str], *, definite: bool, unit: str) -> FloatArray:
    """``value`` as a symmetric ``(nv, nv)`` gain matrix.

    Args:
        value: A number, ``nv`` numbers (the diagonal) or an ``(nv, nv)`` matrix.
        name: The gain's name for the message (``"kp"``, ``"Q"`` ...).
        joint_names: The arm's joints (their number sets ``nv``).
        definite: Require positive definite (else positive semidefinite).
        unit: Its unit for the message.

    Raises:
        ParameterError: wrong shape, non-finite, not symmetric, negative (or zero when
            ``definite``); it names the gain and carries the value.
    """
    nv = len(joint_names)
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise ParameterError(f"{name} must be a number, {nv} numbers or an ({nv}, {nv}) matrix [{unit}], got "
                             f"{value!r}", name=name, value=value) from err
    if arr.ndim == 0:
        arr = np.full(nv, float(arr))
    if arr.ndim == 1:
        if arr.shape != (nv,):
            raise ParameterError(f"{name} must have {nv} entries (joints {', '.join(joint_names)}), got shape "
                                 f"{arr.shape}", name=name, value=arr.tolist())
        arr = np.diag(arr)
    if arr.shape != (nv, nv):
        raise ParameterError(f"{name} must be a number, {nv} numbers or an ({nv}, {nv}) matrix [{unit}], got "
                             f"shape {arr.shape}", name=name, value=arr.tolist())
    arr = finite_array(arr, name, error=ParameterError)
    if not np.allclose(arr, arr.T, rtol=1e-12, atol=1e-12 * max(1.0, float(np.max(np.abs(arr))))):
        raise ParameterError(f"{name} must be symmetric, got {arr.tolist()}", name=name, value=arr.tolist())
    arr = 0.5 * (arr + arr.T)
    smallest = float(np.min(np.linalg.eigvalsh(arr)))
    scale = max(1.0, float(np.max(np.abs(arr))))
    if definite and 0.0 < smallest <= 1e-12 * scale:
        largest = float(np.max(np.linalg.eigvalsh(arr)))
        raise ParameterError(f"{name}'s eigenvalues span {smallest:.4g} to {largest:.4g} [{unit}], more than 1e12 "
                             "apart: no float arithmetic resolves the smaller ones beside the larger", name=name,
                             value=np.diag(arr).tolist())
    if smallest < -1e-12 * scale or (definite and smallest <= 1e-12 * scale):
        what = "positive definite (every gain > 0)" if definite else "positive semidefinite (no gain < 0)"
        shown = np.diag(arr).tolist() if np.count_nonzero(arr - np.diag(np.diag(arr))) == 0 else arr.tolist()
        raise ParameterError(f"{name} must be {what} [{unit}], got {shown} (smallest eigenvalue {smallest:.4g})",
                             name=name, value=shown)
    return arr


def torque_limits(value: ArrayLike | None, joint_names: Sequence[str]) -> FloatArray | None:
    """Per-joint torque limits [N m] as an ``(nv,)`` array of positive numbers, or ``None``.

    ``value`` is ``None`` (no limit), a number (every joint) or one number per joint;
    ``inf`` leaves a joint unlimited.

    Raises:
        ParameterError: a limit that is not > 0, NaN, or the wrong count.
    """
    if value is None:
        return None
    nv = len(joint_names)
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise ParameterError(f"torque_limit must be a number or {nv} numbers [N m], got {value!r}",
                             name="torque_limit", value=value) from err
    if arr.ndim == 0:
        arr = np.full(nv, float(arr))
    if arr.shape != (nv,):
        raise ParameterError(f"torque_limit must have {nv} entries (joints {', '.join(joint_names)}), got shape "
                             f"{arr.shape}", name="torque_limit", value=arr.tolist())
    if np.any(np.isnan(arr)) or np.any(arr <= 0):
        raise ParameterError(f"torque_limit must be > 0 N m on every joint, got {arr.tolist()}",
                             name="torque_limit", value=arr.tolist())
    return arr


def check_holdable(limit: FloatArray | None, tau_hold: FloatArray, joint_names: Sequence[str], what: str) -> None:
    """Raise :class:`ParameterError` when ``limit`` [N m] cannot supply ``tau_hold`` [N m]:
    the controller could never hold ``what`` (an infeasible torque limit)."""
    if limit is None:
        return
    short = np.flatnonzero(np.abs(tau_hold) > limit)
    if short.size:
        j = int(short[0])
        raise ParameterError(
            f"torque_limit {limit[j]:g} N m on joint {joint_names[j]} cannot hold {what}: it needs "
            f"{tau_hold[j]:.4g} N m there (an infeasible limit)",
            name="torque_limit", value=float(limit[j]),
        )
