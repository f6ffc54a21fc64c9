"""Argument checks and value conversions that every module shares (one home for each).

Each check returns the value converted (a ``float``, an ``int``, a float array) or
raises the library's error naming the argument, what was expected and what came.  The
error class defaults to :class:`~twolink_pin.errors.StateError` (states, times, sample
counts); pass ``error=ParameterError`` for physical parameters.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from pathlib import PurePath
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import StateError, TwoLinkError

FloatArray = NDArray[np.float64]


class _ValueErrorClass(Protocol):
    """An error class that takes the argument's name and value (ParameterError, StateError, SolverError)."""

    def __call__(self, message: str, *, name: str | None = ..., value: Any = ...) -> TwoLinkError: ...


class _ShapeErrorClass(Protocol):
    """An error class that also takes what was expected (StateError)."""

    def __call__(
        self, message: str, *, name: str | None = ..., expected: str | None = ..., value: Any = ...
    ) -> TwoLinkError: ...


def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""


def real(value: object, name: str, unit: str = "", *, error: _ValueErrorClass = StateError) -> float:
    """A finite real number as a ``float``: an ``int``, a ``float`` or a NumPy number
    (or a 0-d array of one).  A bool, a string (``"10"``) or anything else is refused,
    so every entry point reads the same values the same way."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise error(f"{name} must be a number{f' [{unit}]' if unit else ''}, got {value!r:.60}", name=name,
                    value=value)
    x = float(value)
    if not math.isfinite(x):
        raise error(f"{name} must be finite{_unit(unit)}, got {value!r}", name=name, value=value)
    return x


def positive(value: object, name: str, unit: str = "", *, error: _ValueErrorClass = StateError) -> float:
    """A finite number > 0 (``unit`` names its unit in the message), read as :func:`real` reads it."""
    x = real(value, name, unit, error=error)
    if x <= 0.0:
        raise error(f"{name} must be finite and > 0{_unit(unit)}, got {value!r}", name=name, value=value)
    return x


def nonnegative(value: object, name: str, unit: str = "", *, error: _ValueErrorClass = StateError) -> float:
    """A finite number >= 0, read as :func:`real` reads it."""
    x = real(value, name, unit, error=error)
    if x < 0.0:
        raise error(f"{name} must be finite and >= 0{_unit(unit)}, got {value!r}", name=name, value=value)
    return x


def resolvable(values: FloatArray, name: str, joint_names: Sequence[str], resolution: float, *,
               error: _ShapeErrorClass = StateError) -> FloatArray:
    """``values`` unchanged when every entry can still carry a change of ``resolution``.

    The rule: a float ``x`` is rounded to multiples of its spacing ``np.spacing(x)``
    (2^-52 |x|); when that spacing exceeds ``resolution`` (the tolerance a run asks its
    integrator to hold), the motion has no bits left (an angle of 1e16 rad moves in
    steps of 2 rad).  Refused naming the joints, the value and the largest magnitude
    that holds ``resolution``: ``resolution x 2^52``.
    """
    bad = np.flatnonzero(np.spacing(np.abs(values)) > resolution)
    if bad.size:
        joints = ", ".join(f"{joint_names[int(i)]} = {values[int(i)]:g}" for i in bad)
        top = resolution / np.finfo(float).eps
        raise error(f"{name} cannot be represented finely enough for the motion: {joints}; a float of that size "
                    f"is rounded to steps over the {resolution:g} the run resolves (at most |{name}| < {top:.3g})",
                    name=name, expected=f"|{name}| < {top:.3g}", value=values.tolist())
    return values


def integer(value: object, name: str, *, minimum: int, error: _ValueErrorClass = StateError) -> int:
    """An integer (not a bool, not a float) >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise error(f"{name} must be an integer >= {minimum}, got {value!r}", name=name, value=value)
    return int(value)


def finite_array(value: ArrayLike, name: str, shape: tuple[int, ...] | None = None, *,
                 error: _ValueErrorClass = StateError) -> FloatArray:
    """A float array of finite numbers (of ``shape`` when given); the message shows the values."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise error(f"{name} must be an array of numbers, got {value!r:.60}", name=name, value=value) from err
    if shape is not None and arr.shape != shape:
        raise error(f"{name} must have shape {shape}, got shape {arr.shape}", name=name, value=arr.shape)
    if not np.all(np.isfinite(arr)):
        raise error(f"{name} must be finite, got {arr.tolist()}", name=name, value=arr.tolist())
    return arr


def vector(value: ArrayLike, name: str, n: int | None = None, *, error: _ShapeErrorClass = StateError) -> FloatArray:
    """:func:`joint_vector` where no arm names the joints: ``n`` finite numbers (or as
    many as given; a number is one), the joints named q1, q2, ... in the message."""
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError) as err:
        raise error(f"{name} must be a vector of numbers, got {value!r:.60}", name=name, value=value) from err
    return joint_vector(arr, name, tuple(f"q{i + 1}" for i in range(arr.size if n is None else n)), error=error)


def joint_vector(value: ArrayLike, name: str, joint_names: Sequence[str], *,
                 error: _ShapeErrorClass = StateError) -> FloatArray:
    """One finite number per joint, as a float array of shape ``(len(joint_names),)``;
    the message names the joints (and which are not finite)."""
    nv = len(joint_names)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise error(f"{name} must be a vector of {nv} numbers, got {value!r}",
                    name=name, expected=f"shape ({nv},)", value=value) from err
    if arr.shape != (nv,):
        raise error(f"{name} must have shape ({nv},) (joints {', '.join(joint_names)}), got shape {arr.shape}",
                    name=name, expected=f"shape ({nv},)", value=arr.shape)
    if not np.all(np.isfinite(arr)):
        bad = [joint_names[int(i)] for i in np.flatnonzero(~np.isfinite(arr))]
        raise error(f"{name} has non-finite entries at joint(s) {', '.join(bad)}: {arr.tolist()}",
                    name=name, expected="finite values", value=arr.tolist())
    return arr


def poses(value: ArrayLike, name: str, joint_names: Sequence[str]) -> tuple[FloatArray, bool]:
    """One joint vector ``(nv,)`` (:func:`joint_vector`) or a stack of them ``(P, nv)``, as
    finite poses ``(P, nv)``, and whether a stack was given."""
    try:
        stacked = np.ndim(value) == 2
    except ValueError:  # ragged
        stacked = False
    if not stacked:
        return joint_vector(value, name, joint_names)[np.newaxis], False
    nv = len(joint_names)
    arr = finite_array(value, name)
    if arr.shape[1] != nv or arr.shape[0] == 0:
        raise StateError(f"{name} must have shape ({nv},) or (P, {nv}) with P >= 1 (joints {', '.join(joint_names)}), "
                         f"got shape {arr.shape}", name=name, expected=f"shape (P, {nv})", value=arr.shape)
    return arr, True


def initial_states(q0: ArrayLike, v0: ArrayLike, joint_names: Sequence[str]) -> tuple[FloatArray, FloatArray]:
    """A batch's initial angles ``q0`` [rad] and velocities ``v0`` [rad/s], checked: finite
    ``(B, nv)`` arrays of the same B (a single row, or a vector ``(nv,)``, is repeated to
    the other's B)."""
    nv = len(joint_names)
    arrays = []
    for name, x in (("q0", q0), ("v0", v0)):
        try:
            arr = np.asarray(x, dtype=float)
        except (TypeError, ValueError) as err:
            raise StateError(f"{name} must be an array of numbers of shape (B, {nv}), got {type(x).__name__}",
                             name=name, expected=f"shape (B, {nv})") from err
        if arr.ndim == 1:
            arr = arr[np.newaxis, :]
        if arr.ndim != 2 or arr.shape[1] != nv or arr.shape[0] == 0:
            raise StateError(
                f"{name} must have shape (B, {nv}) with B >= 1 (joints {', '.join(joint_names)}), "
                f"got shape {np.shape(x)}", name=name, expected=f"shape (B, {nv})", value=np.shape(x),
            )
        arrays.append(arr)
    q, v = arrays
    if q.shape[0] != v.shape[0]:
        if q.shape[0] == 1:
            q = np.broadcast_to(q, v.shape)
        elif v.shape[0] == 1:
            v = np.broadcast_to(v, q.shape)
        else:
            raise StateError(f"q0 has {q.shape[0]} rows but v0 has {v.shape[0]}; expected the same B",
                             name="v0", expected=f"shape ({q.shape[0]}, {nv})", value=v.shape)
    for name, arr in (("q0", q), ("v0", v)):
        bad = ~np.all(np.isfinite(arr), axis=1)
        if np.any(bad):
            row = int(np.flatnonzero(bad)[0])
            raise StateError(f"{name} has non-finite entries in {int(bad.sum())} row(s), first row {row}: "
                             f"{arr[row].tolist()}", name=name, expected="finite values", value=row)
    return q, v


def json_compatible(x: Any) -> Any:
    """``x`` with every value JSON can hold: NumPy arrays and scalars as lists and
    Python numbers, tuples as lists, complex numbers as ``[re, im]``, paths as strings.

    JSON has no infinity and no NaN: NaN becomes ``null`` and an infinity the string
    ``"inf"`` or ``"-inf"`` (which ``float()`` reads back), so ``json.dumps(...,
    allow_nan=False)`` accepts the result.
    """
    if isinstance(x, dict):
        return {str(k): json_compatible(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_compatible(v) for v in x]
    if isinstance(x, np.ndarray):
        return json_compatible(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        v = float(x)
        if math.isfinite(v):
            return v
        return None if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(x, (complex, np.complexfloating)):
        return [json_compatible(x.real), json_compatible(x.imag)]
    if isinstance(x, PurePath):
        return str(x)
    return x
