"""Figures 2, 3 and 4 of the paper (angles, velocities, energies against time), redone
for each inertia reading, and the plotting helpers the other sections share.

Figures are drawn on :class:`matplotlib.figure.Figure` objects with the Agg canvas (no
pyplot global state, no display needed) and saved atomically as PNG.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .. import _figures
from ..errors import ParameterError
from ..simulation.trajectory import Trajectory
from .paper import PAPER_VALUES
from .runs import (
    Context,
    Run,
    SectionResult,
    departure_time,
)

DPI = 110
JOINT_COLOURS = ("tab:blue", "tab:orange")
ENERGY_COLOURS = {"kinetic": "tab:red", "potential": "tab:green", "spring": "tab:purple", "total": "black"}


def new_figure(rows: int = 1, *, height: float = 4.2, width: float = 8.0) -> tuple[Figure, list[Axes]]:
    """A figure with ``rows`` stacked axes sharing the time axis, constrained layout."""
    fig = _figures.new_figure(figsize=(width, height * rows if rows > 1 else height), layout="constrained")
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return fig, list(axes)


def save_figure(fig: Figure, path: Path) -> Path:
    """Save ``fig`` as PNG at ``path`` atomically."""
    return _figures.save_figure(fig, path, dpi=DPI)


def time_axis(ax: Axes, trajectory: Trajectory) -> None:
    """Label the x axis as time [s] and fit it to the trajectory's span."""
    ax.set_xlabel("time t [s]")
    ax.set_xlim(float(trajectory.t[0]), float(trajectory.t[-1]))


def legend(ax: Axes, **kwargs: object) -> None:
    """A legend outside the data, above the axes, so that it never hides a curve."""
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.01), ncol=kwargs.pop("ncol", 3), frameon=False,
              fontsize="small", **kwargs)


def plot_angles(ax: Axes, trajectory: Trajectory, *, prefix: str = "", style: str = "-") -> None:
    """One line per joint angle q_i [rad] against time, labelled ``{prefix}q{i}``."""
    for i in range(trajectory.nv):
        ax.plot(trajectory.t, trajectory.q[:, i], style, color=JOINT_COLOURS[i % 2], lw=1.2,
                label=f"{prefix}q{i + 1}")
    ax.set_ylabel("joint angle q [rad]")


def plot_velocities(ax: Axes, trajectory: Trajectory, *, prefix: str = "", style: str = "-") -> None:
    """One line per joint velocity q_i' [rad/s] against time, labelled ``{prefix}q{i}'``."""
    for i in range(trajectory.nv):
        ax.plot(trajectory.t, trajectory.v[:, i], style, color=JOINT_COLOURS[i % 2], lw=1.0,
                label=f"{prefix}q{i + 1}'")
    ax.set_ylabel("joint velocity q' [rad/s]")


def plot_energies(ax: Axes, trajectory: Trajectory, *, springs: bool = False) -> None:
    """Kinetic, gravitational and total energy [J] against time (and the spring energy with ``springs``)."""
    e = trajectory.energy
    ax.plot(trajectory.t, e.kinetic, color=ENERGY_COLOURS["kinetic"], lw=1.0, label="kinetic T")
    ax.plot(trajectory.t, e.gravity, color=ENERGY_COLOURS["potential"], lw=1.0, label="gravitational V")
    if springs:
        ax.plot(trajectory.t, e.spring, color=ENERGY_COLOURS["spring"], lw=1.0, label="spring U")
    ax.plot(trajectory.t, e.total, color=ENERGY_COLOURS["total"], lw=1.6,
            label="total E = T + V + U" if springs else "total E = T + V")
    ax.set_ylabel("energy [J]")


def _beside(ax: Axes, beside: Trajectory | None, parted_at: float | None, what: str) -> None:
    """Draw the accurate solution thin and dashed behind a run, and when the two part."""
    if beside is None:
        return
    for i in range(beside.nv):
        y = beside.q[:, i] if what == "angles" else beside.v[:, i]
        ax.plot(beside.t, y, "--", color=JOINT_COLOURS[i % 2], lw=0.8, alpha=0.7,
                label=f"accurate q{i + 1}{'' if what == 'angles' else chr(39)}")
    if parted_at is not None:
        ax.axvline(parted_at, color="grey", lw=1.0, ls="-.", label=f"parted by 0.1 rad, t = {parted_at:.2f} s")


def paper_figures(run: Run, out_dir: Path, *, paper_marks: bool = True, beside: Trajectory | None = None,
                  parted_at: float | None = None) -> list[Path]:
    """Figures 2, 3 and 4 of the paper for one run; the paper's reported values dotted.

    ``beside``: another solution of the same motion (the accurate one) drawn dashed on
    Figs. 2 and 3 (and its total energy on Fig. 4); ``parted_at`` [s] marks when the two part.
    """
    tr = run.trajectory
    files = []
    springs = run.kind == "springs"
    tag = "as the paper's Fig. {}, springs attached" if springs else "paper's Fig. {}"

    fig, (ax,) = new_figure()
    _beside(ax, beside, parted_at, "angles")
    plot_angles(ax, tr)
    if paper_marks:
        ax.plot([tr.t[-1]] * 2, PAPER_VALUES["q_final"], "kx", ms=9, mew=2, label="paper's final q1, q2",
                clip_on=False)
    time_axis(ax, tr)
    fig.suptitle(f"Angular positions of link 1 and link 2 ({tag.format(2)})\n{run.label}", fontsize="medium")
    legend(ax)
    files.append(save_figure(fig, out_dir / f"fig2_angles_{run.name}.png"))

    fig, (ax,) = new_figure()
    _beside(ax, beside, parted_at, "velocities")
    plot_velocities(ax, tr)
    if paper_marks:
        for i, key in enumerate(("v1_range", "v2_range")):
            for j, value in enumerate(PAPER_VALUES[key]):  # [rad/s]
                ax.axhline(value, color=JOINT_COLOURS[i], ls=":", lw=1.2,
                           label=f"paper's q{i + 1}' range" if j == 0 else None)
    time_axis(ax, tr)
    fig.suptitle(f"Velocities of link 1 and link 2 ({tag.format(3)})\n{run.label}", fontsize="medium")
    legend(ax, ncol=4)
    files.append(save_figure(fig, out_dir / f"fig3_velocities_{run.name}.png"))

    fig = _figures.new_figure(figsize=(8.0, 6.4), layout="constrained")
    ax, drift_ax = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1.0))
    for a in (ax, drift_ax):
        a.grid(True, alpha=0.3)
    plot_energies(ax, tr, springs=springs)
    if beside is not None:
        ax.plot(beside.t, beside.energy.total, "--", color="grey", lw=1.2, label="accurate total E")
    if paper_marks:
        ax.axhline(PAPER_VALUES["kinetic_range"][1], color=ENERGY_COLOURS["kinetic"], ls=":", lw=1.2,
                   label="paper's max T")
        ax.axhline(PAPER_VALUES["gravity_range"][0], color=ENERGY_COLOURS["potential"], ls=":", lw=1.2,
                   label="paper's min V")
    plot_energy_drift(drift_ax, tr, beside)
    time_axis(drift_ax, tr)
    fig.suptitle(f"Total, kinetic and potential energy ({tag.format(4)})\n{run.label}", fontsize="medium")
    legend(ax, ncol=3)
    files.append(save_figure(fig, out_dir / f"fig4_energies_{run.name}.png"))
    return files


def plot_energy_drift(ax: Axes, trajectory: Trajectory, beside: Trajectory | None = None) -> None:
    """The energy ledger's error against time [J]: E(t) - E(0), plus the energy damping took
    out and minus the input's work when there are any (:meth:`Trajectory.energy_balance`);
    zero for an exact solution.  Its own axis, so that a drift of 0.1 J shows beside 60 J."""
    ledger = bool(np.any(trajectory.dissipated) or np.any(trajectory.input_work))
    label = "E(t) - E(0) + dissipated - input work" if ledger else "E(t) - E(0)"
    ax.plot(trajectory.t, trajectory.energy_balance(), color=ENERGY_COLOURS["total"], lw=1.2, label=label)
    if beside is not None:
        ax.plot(beside.t, beside.energy_balance(), "--", color="grey", lw=1.2, label="accurate solution")
    ax.axhline(0.0, color="grey", lw=0.6)
    ax.set_ylabel("energy drift [J]")
    ax.legend(loc="best", frameon=False, fontsize="small")


def comparison_figure(runs: Sequence[Run], quantity: str, path: Path, title: str) -> Path:
    """One figure comparing ``runs`` for ``quantity`` in {"angles", "velocities", "energies"}."""
    styles = ("-", "--", "-.", ":")
    colours = ("black", "tab:blue", "tab:red", "tab:green")
    if quantity in ("angles", "velocities"):
        fig, axes = new_figure(2, height=3.2)
        for i, ax in enumerate(axes):
            for k, run in enumerate(runs):
                tr = run.trajectory
                y = tr.q[:, i] if quantity == "angles" else tr.v[:, i]
                ax.plot(tr.t, y, styles[k % 4], color=colours[k % 4], lw=1.0, label=run.label)
            unit = "rad" if quantity == "angles" else "rad/s"
            ax.set_ylabel(f"q{i + 1}{'' if quantity == 'angles' else chr(39)} [{unit}]")
    elif quantity == "energies":
        fig, axes = new_figure(3, height=2.6)
        parts = (("kinetic T [J]", lambda e: e.kinetic), ("potential V + U [J]", lambda e: e.gravity + e.spring),
                 ("total E [J]", lambda e: e.total))
        for ax, (ylabel, get) in zip(axes, parts):
            for k, run in enumerate(runs):
                tr = run.trajectory
                ax.plot(tr.t, get(tr.energy), styles[k % 4], color=colours[k % 4], lw=1.0, label=run.label)
            ax.set_ylabel(ylabel)
    else:
        raise ParameterError(f"quantity must be angles, velocities or energies, got {quantity!r}", name="quantity",
                             value=quantity)
    time_axis(axes[-1], runs[0].trajectory)
    axes[0].legend(loc="lower left", bbox_to_anchor=(0.0, 1.02), ncol=1, frameon=False, fontsize="small")
    fig.suptitle(title, fontsize="medium")
    return save_figure(fig, path)


def section(ctx: Context) -> SectionResult:
    """Figures 2-4 from the paper's solver (with the accurate solution beside), then for
    the accurate free run under every inertia reading."""
    files: list[Path] = []
    lines = ["## Figures 2, 3 and 4", "",
             "Each figure redraws the paper's, on its axes (time 0-10 s); the paper's reported values are "
             "dotted (ranges) or crosses (final angles).", ""]
    data: dict[str, Any] = {}
    solver_run = ctx.paper_solver_run()
    if solver_run is not None:
        accurate = solver_run.reference
        parted = None if accurate is None else departure_time(solver_run.trajectory, accurate)
        written = paper_figures(solver_run, ctx.out_dir, beside=accurate, parted_at=parted)
        files += written
        data["paper_solver"] = {"files": [p.name for p in written], "parted_at_s": parted}
        reproduces = bool(ctx.paper_setting and ctx.paper_setting["reproduces"])
        lines += [f"**The paper's run, with {'its' if reproduces else 'the closest'} solver setting** "
                  f"({solver_run.label}), solid; the accurate solution (DOP853, rtol 1e-10) dashed"
                  + ("" if parted is None else f"; they part by 0.1 rad at t = {parted:.2f} s") + ": "
                  + ", ".join(f"[{p.name}]({p.name})" for p in written) + ".", ""]
    lines += ["The accurate solution under each inertia reading:", "",
              "| reading | angles (Fig. 2) | velocities (Fig. 3) | energies (Fig. 4) |", "| --- | --- | --- | --- |"]
    for run in ctx.free_runs():
        written = paper_figures(run, ctx.out_dir)
        files += written
        data.setdefault("readings", {})[run.reading] = [p.name for p in written]
        lines.append(f"| {run.reading} | " + " | ".join(f"[{p.name}]({p.name})" for p in written) + " |")
    return SectionResult("\n".join(lines) + "\n", {"files": data}, files)


def log_axis_values(values: Sequence[float]) -> np.ndarray:
    """``values`` as an array with zeros lifted to the smallest positive value (for log axes)."""
    arr = np.abs(np.asarray(values, dtype=float))
    positive = arr[arr > 0]
    floor = positive.min() if positive.size else 1e-300
    return np.where(arr > 0, arr, floor)
