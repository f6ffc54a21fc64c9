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


def plot_torques(profiles: Sequence[TorqueProfile], path: str | os.PathLike, joint_names: Sequence[str],
                 title: str) -> Path:
    """Motor torque of each joint along the motion, one line per profile."""
    nv = profiles[0].tau.shape[1]
    fig = new_figure(figsize=(8, 2.6 * nv + 0.6))
    axes = fig.subplots(nv, 1, sharex=True, squeeze=False)
    motion = profiles[0].motion
    x = motion.t
    for i, ax in enumerate(axes[:, 0]):
        for p in profiles:
            ax.plot(x, p.tau[:, i], ".-" if not motion.timed else "-", ms=3,
                    label=f"{p.label} (RMS {p.rms[i]:.3g} N m)")
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_ylabel(f"{joint_names[i]} torque [N m]")
        ax.legend(loc="best", fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]" if motion.timed else "pose index")
    fig.suptitle(f"{title}\n{motion.description}", fontsize=10)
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
