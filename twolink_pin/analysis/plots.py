"""Figures of the analysis results (a matplotlib ``Figure`` on the Agg canvas, written atomically)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .. import _figures
from .._figures import new_figure
from ..model.arm import Arm
from ..model.statics import potential_energy
from .equilibria import Equilibrium
from .modes import ModalAnalysis
from .torques import TorqueProfile

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def save_figure(fig: Figure, path: str | os.PathLike) -> Path:
    """Save ``fig`` to ``path`` (120 dpi, tight box) through a temporary file and a rename.

    Raises:
        OutputPathError: the folder of ``path`` does not exist (it is not created).
    """
    return _figures.save_figure(fig, path, dpi=120, bbox_inches="tight")


def plot_potential(arm: Arm, box: np.ndarray, equilibria: Sequence[Equilibrium], path: str | os.PathLike,
                   resolution: int = 121) -> Path | None:
    """Gravity + spring potential over the box with the equilibria marked (1 or 2 joints; else ``None``)."""
    if arm.nv not in (1, 2):
        return None
    fig = new_figure(figsize=(7, 5.5))
    ax = fig.subplots()
    if arm.nv == 1:
        qs = np.linspace(box[0, 0], box[0, 1], 4 * resolution)
        ax.plot(qs, [potential_energy(arm, [x]) for x in qs], color="0.2")
        ax.set_xlabel(f"{arm.joint_names[0]} angle [rad]")
        ax.set_ylabel("potential energy (gravity + springs) [J]")
        for e in equilibria:
            ax.plot(e.q[0], e.potential_energy, "o" if e.stable else "x", color="tab:green" if e.stable else "tab:red",
                    ms=9, mew=2)
    else:
        q1 = np.linspace(box[0, 0], box[0, 1], resolution)
        q2 = np.linspace(box[1, 0], box[1, 1], resolution)
        v = np.array([[potential_energy(arm, [a, b]) for a in q1] for b in q2])
        cs = ax.contourf(q1, q2, v, levels=30, cmap="viridis")
        fig.colorbar(cs, ax=ax, label="potential energy (gravity + springs) [J]")
        ax.set_xlabel(f"{arm.joint_names[0]} angle [rad]")
        ax.set_ylabel(f"{arm.joint_names[1]} angle [rad]")
        for kind, marker, colour in (("stable", "o", "white"), ("unstable", "x", "red"), ("degenerate", "s", "orange")):
            pts = np.array([e.q for e in equilibria if e.kind == kind]).reshape(-1, 2)
            if len(pts):
                ax.plot(pts[:, 0], pts[:, 1], marker, color=colour, ms=9, mew=2, ls="none",
                        label=f"{kind} ({len(pts)})")
        if equilibria:
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, frameon=False)
    ax.set_title(f"Equilibria of {arm.source}")
    return save_figure(fig, path)


def grid_axes(q: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The two joint axes [rad] of a two-joint pose grid (rows in ``meshgrid(..., indexing="ij")``
    order, as :func:`~twolink_pin.analysis.motions.pose_grid` makes them), else ``None``."""
    if q.ndim != 2 or q.shape[1] != 2:
        return None
    a, b = np.unique(q[:, 0]), np.unique(q[:, 1])
    if a.size < 2 or b.size < 2 or a.size * b.size != q.shape[0]:
        return None
    grid = np.stack(np.meshgrid(a, b, indexing="ij"), axis=-1).reshape(-1, 2)
    return (a, b) if np.array_equal(grid, q) else None


def plot_torques(profiles: Sequence[TorqueProfile], path: str | os.PathLike, joint_names: Sequence[str],
                 title: str) -> Path:
    """Motor torque of each joint along the motion, one line per profile; for a grid of
    poses of two joints, a map over the two angles per joint and profile instead.  The
    labels give each joint's RMS torque and, as the tables do, the RMS over both joints."""
    motion = profiles[0].motion
    axes_of_grid = None if motion.timed else grid_axes(np.asarray(motion.q))
    if axes_of_grid is not None:
        return _plot_torque_maps(profiles, path, joint_names, title, axes_of_grid)
    nv = profiles[0].tau.shape[1]
    fig = new_figure(figsize=(8, 2.6 * nv + 0.6))
    axes = fig.subplots(nv, 1, sharex=True, squeeze=False)
    x = motion.t if motion.timed else np.arange(1, len(motion) + 1)
    for i, ax in enumerate(axes[:, 0]):
        for p in profiles:
            ax.plot(x, p.tau[:, i], ".-" if not motion.timed else "-", ms=3,
                    label=f"{p.label} (RMS {joint_names[i]} {p.rms[i]:.3g} N m, both joints {p.rms_total:.3g} N m)")
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_ylabel(f"{joint_names[i]} torque [N m]")
        ax.legend(loc="best", fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]" if motion.timed else "pose (in the order given)")
    fig.suptitle(f"{title}\n{motion.description}", fontsize=10)
    return save_figure(fig, path)


def _plot_torque_maps(profiles: Sequence[TorqueProfile], path: str | os.PathLike, joint_names: Sequence[str],
                      title: str, grid: tuple[np.ndarray, np.ndarray]) -> Path:
    """One map per joint (rows) and profile (columns) of the torque holding each pose of a grid."""
    a, b = grid
    fig = new_figure(figsize=(3.6 * len(profiles) + 1.2, 6.6), layout="constrained")
    axes = fig.subplots(2, len(profiles), sharex=True, sharey=True, squeeze=False)
    da, db = (a[-1] - a[0]) / (a.size - 1), (b[-1] - b[0]) / (b.size - 1)
    extent = (a[0] - da / 2, a[-1] + da / 2, b[0] - db / 2, b[-1] + db / 2)  # a cell centred on each pose
    for i in range(2):
        scale = max(float(np.max(np.abs(p.tau[:, i]))) for p in profiles) or 1.0
        images = []
        for j, p in enumerate(profiles):
            ax = axes[i, j]
            images.append(ax.imshow(p.tau[:, i].reshape(a.size, b.size).T, origin="lower", extent=extent, aspect="auto",
                                    cmap="RdBu_r", vmin=-scale, vmax=scale, interpolation="nearest"))
            ax.set_title((f"{p.label}: RMS {p.rms_total:.3g} N m (both joints)\n" if i == 0 else "")
                         + f"{joint_names[i]}: RMS {p.rms[i]:.3g} N m", fontsize=9)
            if i == 1:
                ax.set_xlabel(f"{joint_names[0]} angle [rad]")
            if j == 0:
                ax.set_ylabel(f"{joint_names[1]} angle [rad]")
        fig.colorbar(images[-1], ax=list(axes[i]), label=f"{joint_names[i]} torque [N m]")
    fig.suptitle(f"{title}\n{profiles[0].motion.description}", fontsize=10)
    return save_figure(fig, path)


def plot_modes(arm: Arm, analysis: ModalAnalysis, path: str | os.PathLike, amplitude: float = 0.35) -> Path:
    """Each mode shape drawn as the arm at ``q +- amplitude * shape`` (x-z plane of the world)."""
    n = len(analysis.modes)
    fig = new_figure(figsize=(4.2 * n, 4.4))
    axes = fig.subplots(1, n, squeeze=False)
    drawn = [[(sign, arm.joint_positions(analysis.q + sign * amplitude * mode.shape)) for sign in (0.0, 1.0, -1.0)]
             for mode in analysis.modes]
    every = np.vstack([pts for mode_pts in drawn for _, pts in mode_pts])
    centre = 0.5 * (every.min(axis=0) + every.max(axis=0))
    half = 0.55 * max(float(np.max(every.max(axis=0) - every.min(axis=0))), 1e-3)
    styles = {0.0: {"color": "0.2", "lw": 3}, 1.0: {"color": "tab:blue", "lw": 2, "alpha": 0.8},
              -1.0: {"color": "tab:orange", "lw": 2, "alpha": 0.8}}
    for ax, mode, mode_pts in zip(axes[0], analysis.modes, drawn):
        for sign, pts in mode_pts:
            ax.plot(pts[:, 0], pts[:, 2], "-o", ms=4, **styles[sign])
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[2] - half, centre[2] + half)
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("z [m]")
        what = (f"{mode.frequency_hz:.4g} Hz, zeta {mode.damping_ratio:.3g}" if mode.stable
                else f"unstable, growth {mode.growth_rate:.4g} 1/s" if mode.kind == "diverging" else "neutral")
        shape = ", ".join(f"{s:+.3f}" for s in mode.shape)
        ax.set_title(f"mode {analysis.modes.index(mode) + 1}: {what}\nshape ({shape})", fontsize=9)
    pose = ", ".join(f"{0.0 if abs(x) < 1e-12 else x:.4g}" for x in analysis.q)
    fig.suptitle(f"Modes of {arm.source} about q = ({pose}) rad\n(black: rest; blue, orange: "
                 f"q +- {amplitude} rad x shape)", fontsize=10)
    return save_figure(fig, path)
