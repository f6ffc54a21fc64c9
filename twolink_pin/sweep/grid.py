"""The points of a study: a grid over named variables, an explicit list, or random samples.

A *variable* is anything one motion can differ in (see :data:`VARIABLE_HELP`):

========  ==============================================  ===========
name      meaning                                          unit
========  ==============================================  ===========
``qI``    initial angle of joint I (1-based)              [rad]
``vI``    initial velocity of joint I                     [rad/s]
``kI``    spring stiffness of joint I                     [N m/rad]
``q0I``   spring rest angle of joint I (eq. 26)           [rad]
``dI``    viscous damping of joint I                      [N m s/rad]
``l1`` .. ``g``  a field of :class:`TwoLinkParameters`    SI
========  ==============================================  ===========

A grid axis is written ``NAME=START:STOP:N`` (``N`` evenly spaced values from START to
STOP, both included, like :func:`numpy.linspace`) or ``NAME=A,B,C`` (a list).  Random
samples draw every variable uniformly from ``NAME=LOW:HIGH`` with a seeded generator.

The points of a grid are the Cartesian product of its axes in C order (the last axis
varies fastest); a study is cut into rectangular *chunks* of that grid, one task each.
"""

from __future__ import annotations

import math
import re
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..numbers import parse_number as _number  # the same parser and messages as the CLI

#: Fields of :class:`~twolink_pin.TwoLinkParameters` that can be swept.
PARAMETER_VARIABLES: tuple[str, ...] = ("l1", "l2", "m1", "m2", "lc1", "lc2", "I1", "I2", "g")

_JOINT_VARIABLE = re.compile(r"^(q0|q|v|k|d)([1-9][0-9]*)$")

#: Default largest number of points (motions) of a study: a 2048 x 2048 map.  Every point
#: is one simulated motion and each axis value is kept in the store's JSON description;
#: ``max_points=`` (``--max-points``) raises it.
MAX_POINTS = 2048 * 2048

#: What each kind of variable means, for messages and ``--help``.
VARIABLE_HELP: dict[str, str] = {
    "q": "initial angle [rad]",
    "v": "initial velocity [rad/s]",
    "k": "spring stiffness [N m/rad]",
    "q0": "spring rest angle [rad]",
    "d": "viscous damping [N m s/rad]",
}


def parse_variable(name: str) -> tuple[str, int | None]:
    """``"q2"`` -> ``("q", 1)`` (kind, 0-based joint); ``"m1"`` -> ``("m1", None)``.

    Raises:
        ParameterError: the name is not a sweepable variable.
    """
    match = _JOINT_VARIABLE.match(name)
    if match:
        return match.group(1), int(match.group(2)) - 1
    if name in PARAMETER_VARIABLES:
        return name, None
    raise ParameterError(
        f"{name!r} is not a sweepable variable; expected qI, vI, kI, q0I, dI (joint I = 1, 2, ...) "
        f"or one of {', '.join(PARAMETER_VARIABLES)}",
        name=name,
        value=name,
    )


@dataclass(frozen=True)
class Axis:
    """One axis of a grid: a variable and its values (1-D, float64, at least one)."""

    name: str
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        parse_variable(self.name)
        if len(self.values) == 0:
            raise ParameterError(f"grid axis {self.name}: has no values", name=self.name)
        for value in self.values:
            if not math.isfinite(value):
                raise ParameterError(
                    f"grid axis {self.name}: value {value!r} is not finite", name=self.name, value=value
                )

    @classmethod
    def linspace(cls, name: str, start: float, stop: float, num: int) -> Axis:
        """``num`` evenly spaced values from ``start`` to ``stop``, both included."""
        return cls(name, tuple(float(x) for x in np.linspace(start, stop, num)))

    @property
    def array(self) -> np.ndarray:
        """The values as a float64 array ``(len(values),)``."""
        return np.asarray(self.values, dtype=float)

    def __len__(self) -> int:
        return len(self.values)


def check_points(count: int, what: str, max_points: int = MAX_POINTS) -> int:
    """``count`` (points of a study or values of an axis) if at most ``max_points``.

    Raises:
        ParameterError: over the limit, naming ``what`` and how to raise it.
    """
    limit = int(max_points)
    if count > limit:
        raise ParameterError(f"{what}: {count} points, over the limit of {limit} (max_points= or --max-points "
                             "raises it)", name="max_points", value=count)
    return count


def parse_axis(text: str, *, max_points: int = MAX_POINTS) -> Axis:
    """``"q1=-3.14:3.14:512"`` (range) or ``"k1=0,10,20"`` (list) -> :class:`Axis`.

    Raises:
        ParameterError: unknown variable, malformed text, a non-finite bound, STOP <= START,
            N not an integer >= 2, or more than ``max_points`` values (checked before
            they are made).
    """
    name, sep, body = text.partition("=")
    name = name.strip()
    what = f"--grid {text!r}"
    if not sep or not name or not body.strip():
        raise ParameterError(f"{what}: expected NAME=START:STOP:N or NAME=A,B,...", name=name or text, value=text)
    parse_variable(name)
    body = body.strip()
    if ":" in body:
        parts = body.split(":")
        if len(parts) != 3:
            raise ParameterError(
                f"{what}: a range is START:STOP:N (three fields), got {len(parts)}", name=name, value=text
            )
        start = _number(parts[0], f"{what} START")
        stop = _number(parts[1], f"{what} STOP")
        try:
            num = int(parts[2])
        except ValueError as err:
            raise ParameterError(f"{what}: N must be an integer >= 2, got {parts[2]!r}", name=name, value=text) from err
        if num < 2:
            raise ParameterError(f"{what}: N must be an integer >= 2, got {num}", name=name, value=text)
        check_points(num, what, max_points)
        if not stop > start:
            raise ParameterError(f"{what}: expected START < STOP, got {start!r} >= {stop!r}", name=name, value=text)
        return Axis.linspace(name, start, stop, num)
    check_points(body.count(",") + 1, what, max_points)
    values = [_number(part, f"{what} value") for part in body.split(",") if part.strip() != ""]
    if len(set(values)) != len(values):
        raise ParameterError(f"{what}: the list repeats a value", name=name, value=text)
    return Axis(name, tuple(values))


def parse_bounds(text: str) -> tuple[str, float, float]:
    """``"q1=-3.14:3.14"`` -> ``("q1", -3.14, 3.14)``, the bounds of a random variable."""
    name, sep, body = text.partition("=")
    name = name.strip()
    what = f"--random {text!r}"
    parts = body.split(":")
    if not sep or not name or len(parts) != 2:
        raise ParameterError(f"{what}: expected NAME=LOW:HIGH", name=name or text, value=text)
    parse_variable(name)
    low = _number(parts[0], f"{what} LOW")
    high = _number(parts[1], f"{what} HIGH")
    if not high > low:
        raise ParameterError(f"{what}: expected LOW < HIGH, got {low!r} >= {high!r}", name=name, value=text)
    return name, low, high


def _check_unique(names: Sequence[str], what: str) -> None:
    seen: set[str] = set()
    for name in names:
        if name in seen:
            raise ParameterError(f"{what}: variable {name} is given twice", name=name)
        seen.add(name)


Region = tuple[slice, ...]


class Space(ABC):
    """Base of the three kinds of point sets. ``shape`` is the shape of every stored
    array's leading axes; :meth:`values` gives each variable's value at the points of a
    rectangular region of that shape."""

    kind: str = ""

    @property
    @abstractmethod
    def names(self) -> tuple[str, ...]:
        """The variables, in the order of the point set's columns."""

    @property
    @abstractmethod
    def shape(self) -> tuple[int, ...]:
        """The shape of the stored arrays' leading axes."""

    @property
    @abstractmethod
    def dims(self) -> tuple[str, ...]:
        """Name of each leading axis of the stored arrays."""

    @property
    def size(self) -> int:
        """Number of points: the product of :attr:`shape`."""
        return int(np.prod(self.shape, dtype=np.int64))

    @abstractmethod
    def values(self, region: Region) -> dict[str, np.ndarray]:
        """Each variable at the points of ``region``, flattened in C order: ``(n,)``."""

    @abstractmethod
    def to_dict(self) -> dict:
        """A JSON-compatible description from which the space can be rebuilt."""


@dataclass(frozen=True)
class Grid(Space):
    """The Cartesian product of :class:`Axis` values; shape ``(len(a) for a in axes)``."""

    axes: tuple[Axis, ...]
    kind = "grid"

    def __post_init__(self) -> None:
        if not self.axes:
            raise ParameterError("a grid needs at least one axis (--grid NAME=START:STOP:N)", name="grid")
        _check_unique([a.name for a in self.axes], "grid")

    @property
    def names(self) -> tuple[str, ...]:
        """The axes' variables, in axis order."""
        return tuple(a.name for a in self.axes)

    @property
    def dims(self) -> tuple[str, ...]:
        """One leading axis per grid axis, named after its variable."""
        return self.names

    @property
    def shape(self) -> tuple[int, ...]:
        """The number of values of each axis."""
        return tuple(len(a) for a in self.axes)

    def values(self, region: Region) -> dict[str, np.ndarray]:
        """Each variable over the mesh of ``region``, flattened in C order: ``(n,)``."""
        pieces = [a.array[s] for a, s in zip(self.axes, region)]
        meshes = np.meshgrid(*pieces, indexing="ij")
        return {a.name: m.reshape(-1) for a, m in zip(self.axes, meshes)}

    def to_dict(self) -> dict:
        """``{"kind": "grid", "axes": [{"name", "values"}, ...]}``."""
        return {"kind": self.kind, "axes": [{"name": a.name, "values": list(a.values)} for a in self.axes]}


@dataclass(frozen=True)
class PointList(Space):
    """Explicit points: ``table[i, j]`` is variable ``names[j]`` at point i; shape ``(P,)``."""

    names_: tuple[str, ...]
    table: tuple[tuple[float, ...], ...]
    kind = "list"

    def __post_init__(self) -> None:
        for name in self.names_:
            parse_variable(name)
        _check_unique(self.names_, "point list")
        if not self.table:
            raise ParameterError("the point list is empty", name="points")
        for i, row in enumerate(self.table):
            if len(row) != len(self.names_):
                raise ParameterError(
                    f"point {i} has {len(row)} values, expected {len(self.names_)} ({', '.join(self.names_)})",
                    name="points",
                )
            if not all(math.isfinite(x) for x in row):
                raise ParameterError(f"point {i} has a non-finite value: {row}", name="points", value=row)

    @classmethod
    def from_array(cls, names: Sequence[str], table: np.ndarray) -> PointList:
        """A point list from an array ``(P, len(names))`` (one row is taken as one point)."""
        table = np.atleast_2d(np.asarray(table, dtype=float))
        return cls(tuple(names), tuple(tuple(float(x) for x in row) for row in table))

    @property
    def names(self) -> tuple[str, ...]:
        """The variables, in column order of :attr:`table`."""
        return self.names_

    @property
    def dims(self) -> tuple[str, ...]:
        """``("point",)``: the one leading axis runs over the points."""
        return ("point",)

    @property
    def shape(self) -> tuple[int, ...]:
        """``(P,)``: one leading axis over the points."""
        return (len(self.table),)

    def values(self, region: Region) -> dict[str, np.ndarray]:
        """Each variable at the points in ``region[0]``: ``(n,)``."""
        rows = np.asarray(self.table, dtype=float)[region[0]]
        return {name: rows[:, j].copy() for j, name in enumerate(self.names_)}

    def to_dict(self) -> dict:
        """``{"kind": "list", "names": [...], "table": [[...], ...]}``."""
        return {"kind": self.kind, "names": list(self.names_), "table": [list(r) for r in self.table]}


@dataclass(frozen=True)
class RandomSamples(Space):
    """``count`` points, each variable uniform in its ``[low, high)``, from
    ``numpy.random.default_rng(seed)`` (variables drawn in the order given); shape ``(count,)``."""

    bounds: tuple[tuple[str, float, float], ...]
    count: int
    seed: int = 0
    kind = "random"

    def __post_init__(self) -> None:
        if not self.bounds:
            raise ParameterError("random samples need at least one variable (NAME=LOW:HIGH)", name="random")
        _check_unique([b[0] for b in self.bounds], "random samples")
        for name, low, high in self.bounds:
            parse_variable(name)
            if not (math.isfinite(low) and math.isfinite(high) and high > low):
                raise ParameterError(f"random {name}: expected finite LOW < HIGH, got {low!r}, {high!r}", name=name)
        if isinstance(self.count, bool) or not isinstance(self.count, (int, np.integer)) or self.count < 1:
            raise ParameterError(f"random samples: count must be an integer >= 1, got {self.count!r}", name="count")

    def table(self) -> np.ndarray:
        """All points, ``(count, len(bounds))``; the same for the same seed everywhere."""
        rng = np.random.default_rng(int(self.seed))
        return np.stack([rng.uniform(low, high, int(self.count)) for _, low, high in self.bounds], axis=1)

    @property
    def names(self) -> tuple[str, ...]:
        """The variables, in the order they are drawn."""
        return tuple(b[0] for b in self.bounds)

    @property
    def dims(self) -> tuple[str, ...]:
        """``("point",)``: the one leading axis runs over the points."""
        return ("point",)

    @property
    def shape(self) -> tuple[int, ...]:
        """``(count,)``: one leading axis over the points."""
        return (int(self.count),)

    def values(self, region: Region) -> dict[str, np.ndarray]:
        """Each variable at the points in ``region[0]``: ``(n,)``."""
        rows = self.table()[region[0]]
        return {name: rows[:, j].copy() for j, name in enumerate(self.names)}

    def to_dict(self) -> dict:
        """``{"kind": "random", "bounds": [[name, low, high], ...], "count", "seed"}``."""
        return {"kind": self.kind, "bounds": [list(b) for b in self.bounds], "count": int(self.count),
                "seed": int(self.seed)}


def space_from_dict(data: dict) -> Space:
    """Inverse of ``Space.to_dict``."""
    kind = data.get("kind")
    if kind == "grid":
        return Grid(tuple(Axis(a["name"], tuple(float(x) for x in a["values"])) for a in data["axes"]))
    if kind == "list":
        return PointList(tuple(data["names"]), tuple(tuple(float(x) for x in r) for r in data["table"]))
    if kind == "random":
        return RandomSamples(tuple((b[0], float(b[1]), float(b[2])) for b in data["bounds"]),
                             int(data["count"]), int(data["seed"]))
    raise ParameterError(f"unknown kind of point set {kind!r}; expected grid, list or random", name="kind", value=kind)


# ---------------------------------------------------------------------- chunking
def chunk_shape(shape: Sequence[int], target: int) -> tuple[int, ...]:
    """A chunk of about ``target`` points: trailing axes whole, then a part of one axis.

    For ``shape = (512, 512)`` and ``target = 4096`` this is ``(8, 512)``: eight rows of
    the grid per chunk, so a chunk is one contiguous block of the C-ordered points.
    """
    if isinstance(target, bool) or int(target) < 1:
        raise ParameterError(
            f"chunk size must be an integer >= 1 point, got {target!r}", name="chunk_size", value=target
        )
    target = int(target)
    out = [1] * len(shape)
    size = 1
    for axis in range(len(shape) - 1, -1, -1):
        n = int(shape[axis])
        if size * n <= target:
            out[axis] = n
            size *= n
        else:
            out[axis] = max(1, target // size)
            break
    return tuple(out)


def chunk_grid(shape: Sequence[int], chunks: Sequence[int]) -> tuple[int, ...]:
    """Number of chunks along each axis."""
    return tuple(-(-int(n) // int(c)) for n, c in zip(shape, chunks))


def chunk_region(index: Sequence[int], shape: Sequence[int], chunks: Sequence[int]) -> Region:
    """The slices of the chunk at ``index`` of the chunk grid (the last one may be short)."""
    return tuple(slice(i * c, min((i + 1) * c, n)) for i, c, n in zip(index, chunks, shape))


def region_shape(region: Region) -> tuple[int, ...]:
    """The number of points along each axis of ``region`` (slices with start and stop set)."""
    return tuple(s.stop - s.start for s in region)
