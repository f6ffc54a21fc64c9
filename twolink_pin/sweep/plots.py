"""Pictures of a study: any kept quantity over two swept variables, as PNG.

For a grid the quantity is drawn as an image over the two axes (other axes held at
given values); for a list or random samples as a scatter of the points.  ``flip_time``
is drawn on a log colour scale with the motions that never flip in white, as in the
well-known map of the double pendulum.
"""

from __future__ import annotations

import os
import textwrap
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .._atomic import check_output_name
from .._figures import new_figure, save_figure
from ..errors import OutputPathError, ParameterError
from .quantities import stored_arrays
from .store import SweepStore

#: Values of ``component`` besides a 1-based joint/link number.
ANY_LINK = "any"


def _component(store: SweepStore, name: str, component: int | str | None) -> tuple[np.ndarray, str]:
    """The stored array reduced to one value per point, and a label for it."""
    data = store.read(name)  # refuses a name the store does not have
    spec = next(a for a in stored_arrays(store.study.keep) if a.name == name)
    if spec.trailing is None:
        if component not in (None, ANY_LINK):
            raise ParameterError(
                f"{name} has one value per motion; give no component", name="component", value=component
            )
        return data, f"{name} [{spec.unit}]"
    nv = data.shape[-1]
    if component is None:
        component = ANY_LINK if name == "flip_time" else nv
    if component == ANY_LINK:
        if name != "flip_time":
            raise ParameterError(f"component 'any' is for flip_time; give a {spec.trailing} 1..{nv} for {name}",
                                 name="component", value=component)
        with np.errstate(all="ignore"):
            finite = np.where(np.isnan(data), np.inf, data).min(axis=-1)
        return np.where(np.isinf(finite), np.nan, finite), "first flip of either link [s]"
    try:
        i = int(component)
    except (TypeError, ValueError) as err:
        raise ParameterError(f"component must be a {spec.trailing} number 1..{nv} or 'any', got {component!r}",
                             name="component", value=component) from err
    if not 1 <= i <= nv:
        raise ParameterError(f"component must be a {spec.trailing} number 1..{nv}, got {i}", name="component", value=i)
    label = f"first flip of link {i} [s]" if name == "flip_time" else f"{name} of {spec.trailing} {i} [{spec.unit}]"
    return data[..., i - 1], label


def _grid_index(name: str, axis: np.ndarray, value: float) -> int:
    """The index of the grid value of ``axis`` nearest to ``value``, which must lie within
    half a grid step of it (the cell that value falls in); anything farther is refused."""
    j = int(np.argmin(np.abs(axis - value)))
    if axis.size > 1:
        steps = np.abs(np.diff(axis))
        half = 0.5 * float(steps[min(j, steps.size - 1)] if j in (0, axis.size - 1) else max(steps[j - 1], steps[j]))
    else:
        half = 1e-9 * max(1.0, abs(float(axis[0])))
    if abs(float(axis[j]) - value) > half * (1 + 1e-9):
        raise ParameterError(
            f"--at {name}={value:g} is not on the grid: {name} has {axis.size} values from {axis[0]:g} to "
            f"{axis[-1]:g} (a value is taken within half a grid step of a grid value)", name=name, value=value,
        )
    return j


def _grid_slice(store: SweepStore, values: np.ndarray, x: str, y: str,
                fixed: Mapping[str, float]) -> tuple[np.ndarray, list[str]]:
    """``values`` (grid shape) restricted to the (y, x) plane: ``(ny, nx)``."""
    names = list(store.study.space.names)
    for name in fixed:
        if name not in names:
            raise ParameterError(f"--at {name}: not a grid axis; the grid sweeps {', '.join(names)}", name=name)
        if name in (x, y):
            raise ParameterError(f"--at {name}: {name} is on the map's {'x' if name == x else 'y'} axis; "
                                 "give --at only for the other axes", name=name)
    index: list[int | slice] = []
    notes = []
    for name in names:
        if name in (x, y):
            index.append(slice(None))
            continue
        axis = store.variable(name)
        if name in fixed:
            j = _grid_index(name, axis, float(fixed[name]))
        elif axis.size == 1:
            j = 0
        else:
            raise ParameterError(
                f"the grid also sweeps {name} ({axis.size} values from {axis[0]:g} to {axis[-1]:g}); "
                f"give its value to plot at (--at {name}=VALUE)", name=name,
            )
        index.append(j)
        notes.append(f"{name} = {axis[j]:.4g}")
    plane = values[tuple(index)]
    if names.index(x) < names.index(y):
        plane = plane.T
    return plane, notes


def plot_map(
    store: SweepStore | str | os.PathLike,
    path: str | os.PathLike,
    *,
    quantity: str = "flip_time",
    x: str | None = None,
    y: str | None = None,
    component: int | str | None = None,
    fixed: Mapping[str, float] | None = None,
    log: bool | None = None,
    title: str | None = None,
    dpi: int = 150,
) -> Path:
    """Draw ``quantity`` over swept variables ``x`` and ``y`` into the PNG ``path``.

    Args:
        store: A :class:`SweepStore` or its path.
        path: The PNG to write (written to a temporary file, then moved into place).
        quantity: A stored array name (``flip_time``, ``final_q``, ``peak_velocity``, ...).
        x, y: Swept variables for the horizontal and vertical axes (default: the first two).
        component: For per-link/joint arrays, which one (1-based), or ``"any"`` (flip_time:
            the first flip of either link, the default).
        fixed: Value of each other grid axis to plot at: the nearest grid value, which
            must be within half a grid step (a value off the grid is refused).
        log: Log colour scale (default: on for flip_time).
        title: Figure title (default: the study's arm and duration).

    Returns:
        The path written.

    Raises:
        StoreError: no such store or array, or a damaged chunk.  ParameterError: unknown
        axes or component, or an ``--at`` value off the grid.  OutputPathError: the
        folder of ``path`` is missing, or ``path`` is not a ``.png`` name.
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import LogNorm, Normalize

    path = check_output_name(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise OutputPathError(f"{path}: the folder {folder} does not exist", path=str(path))
    if path.suffix.lower() != ".png":
        raise OutputPathError(f"{path}: a map is written as PNG; give a name ending in .png", path=str(path))
    if not isinstance(store, SweepStore):
        store = SweepStore.open(store)
    names = list(store.study.space.names)
    if len(names) < 2:
        raise ParameterError(f"a map needs two swept variables; the study sweeps only {', '.join(names)}", name="x")
    x = x or names[0]
    y = y or (names[1] if names[1] != x else names[0])
    for axis_name, value in (("x", x), ("y", y)):
        if value not in names:
            raise ParameterError(
                f"{axis_name} = {value!r} is not swept; swept: {', '.join(names)}", name=axis_name, value=value
            )
    if x == y:
        raise ParameterError(f"x and y must be two different variables, got {x} twice", name="y", value=y)
    values, label = _component(store, quantity, component)
    study = store.study
    log = (quantity == "flip_time") if log is None else log
    finite = values[np.isfinite(values)]
    norm: Normalize
    if log:
        positive = finite[finite > 0]
        low = float(positive.min()) if positive.size else study.dt
        high = float(positive.max()) if positive.size else study.t_final
        norm = LogNorm(vmin=low, vmax=max(high, low * 1.0001))
        shown = np.where(values > 0, values, np.nan)
    else:
        low = float(finite.min()) if finite.size else 0.0
        high = float(finite.max()) if finite.size else 1.0
        norm = Normalize(vmin=low, vmax=high if high > low else low + 1.0)
        shown = values
    fig = new_figure(figsize=(7.0, 5.6))
    ax = fig.add_subplot()
    cmap = "viridis_r" if quantity == "flip_time" else "viridis"
    notes: list[str] = []
    image: ScalarMappable
    if study.space.kind == "grid":
        plane, notes = _grid_slice(store, shown, x, y, fixed or {})
        xs, ys = store.variable(x), store.variable(y)
        def edges(a: np.ndarray) -> np.ndarray:
            if a.size == 1:
                return np.array([a[0] - 0.5, a[0] + 0.5])
            mid = 0.5 * (a[1:] + a[:-1])
            return np.concatenate([[a[0] - (mid[0] - a[0])], mid, [a[-1] + (a[-1] - mid[-1])]])
        image = ax.pcolormesh(edges(xs), edges(ys), np.ma.masked_invalid(plane), norm=norm, cmap=cmap,
                              shading="flat", rasterized=True)
        ax.set_facecolor("white")
    else:
        if fixed:
            raise ParameterError(f"--at is for a grid; this study's points are a {study.space.kind}",
                                 name="fixed", value=dict(fixed))
        image = ax.scatter(store.variable(x), store.variable(y), c=np.ma.masked_invalid(shown), s=6, norm=norm,
                           cmap=cmap)
    bar = fig.colorbar(image, ax=ax)
    bar.set_label(label)
    ax.set_xlabel(_axis_label(x))
    ax.set_ylabel(_axis_label(y))
    if quantity == "flip_time":
        notes.append(f"white: no flip within {study.t_final:g} s")
    if title is None:
        source = "paper arm" if "parameters" in study.arm else study.arm.get("source", "arm")
        springs = [k for k, _ in study.arm["springs"] if k]
        with_springs = " with springs" if springs else ""
        title = f"{quantity} of the {source}{with_springs}, {study.t_final:g} s, dt = {study.dt:g} s"
    ax.set_title(textwrap.fill(title, 80), fontsize=10)
    if notes:
        ax.text(0.01, -0.12, "; ".join(notes), transform=ax.transAxes, fontsize=8, va="top")
    fig.tight_layout()
    return save_figure(fig, path, dpi=dpi)


def _axis_label(name: str) -> str:
    from .grid import VARIABLE_HELP, parse_variable

    kind, joint = parse_variable(name)
    if joint is None:
        return f"{name} (TwoLinkParameters)"
    return f"{name}: joint {joint + 1} {VARIABLE_HELP[kind]}"
