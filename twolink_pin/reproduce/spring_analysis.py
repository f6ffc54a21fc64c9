"""The ``spring_analysis`` section of ``twolink reproduce``: the spring-attached paper arm's
equilibria, its modes, and the springs that would best balance it, on the reading the
table section chose.

:func:`spring_arm_section` computes everything from the library (nothing is hard-coded),
writes its figures into a folder, and returns ``(markdown, data, files)`` for the report.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.equilibria import Equilibrium, find_equilibria
from ..analysis.modes import ModalAnalysis, modal_analysis
from ..analysis.motions import pose_grid, quintic
from ..analysis.spring_design import SpringDesign, design_springs
from ..model.arm import Arm
from ..model.parameters import PAPER_READING, InertiaReading, TwoLinkParameters
from ..simulation.time_step import TimeStepAdvice, time_step_advice
from ..urdf_io.loading import load_arm
from .runs import Context, SectionResult
from .shipped import PAPER_SPRINGS

#: The CLI source and overrides that give the same arm as this section.
CLI_SPRINGS = "--spring joint1=40:1.5707963267948966 --spring joint2=15:0"
SEARCH_BOX = ((-2 * math.pi, 2 * math.pi), (-2 * math.pi, 2 * math.pi))
POSES = ((0.0, math.pi, 13), (-math.pi / 2, math.pi / 2, 13))
MOVE = ((math.pi / 3, math.pi / 4), (math.pi / 2, 0.0), 2.0)


def _v(x: Any, spec: str = ".4g") -> str:
    return "(" + ", ".join(format(0.0 if abs(float(v)) < 1e-12 else float(v), spec) for v in np.atleast_1d(x)) + ")"


def _verdict(designs: dict) -> str:
    """What the numbers say about the paper's springs against none and the optimum."""
    worse = [n for n, d in designs.items()
             if d.references["paper springs"].rms_total > d.references["no springs"].rms_total]
    paper_k = np.array([s.stiffness for s in PAPER_SPRINGS])
    softer = all(np.all(d.stiffness < paper_k) for d in designs.values())
    out = []
    if len(worse) == len(designs):
        out.append("On both tasks the paper's springs (chosen to make the upright pose stable) make the motors "
                   "work harder than no springs at all.")
    elif worse:
        out.append(f"The paper's springs cost more motor torque than no springs on: {', '.join(worse)}.")
    if softer:
        out.append("The optimal springs are softer than the paper's on every joint.")
    return " ".join(out)


def spring_arm_section(
    out_dir: str | os.PathLike, reading: InertiaReading = PAPER_READING
) -> tuple[str, dict, list[Path]]:
    """Equilibria, modes and optimal springs of the paper's arm with :data:`PAPER_SPRINGS`.

    Args:
        out_dir: Folder for the figures (created if needed).
        reading: Inertia reading of :meth:`TwoLinkParameters.paper` (default: the one the
            paper's results came from, :data:`~twolink_pin.model.parameters.PAPER_READING`).

    Returns:
        ``(markdown, data, files)``: a markdown section (level-2 heading), a JSON-ready
        dict of every number in it, and the paths of the figures written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    arm = load_arm(TwoLinkParameters.paper(reading), springs=PAPER_SPRINGS)
    free = load_arm(TwoLinkParameters.paper(reading))
    commands = _commands(f"paper:{reading} {CLI_SPRINGS}")
    found = _findings(arm, free)
    files = _figures(arm, found, out)
    md = [
        *_intro_markdown(reading),
        *_equilibria_markdown(found, commands),
        *_modes_markdown(found, commands),
        *_designs_markdown(found.designs, commands),
        *[f"![{p.stem}]({p.name})" for p in files],
        "",
    ]
    return "\n".join(md), _data(reading, found, commands), files


#: What each spring design balances, by its name in :attr:`_Findings.designs`.
MOTIONS = {
    "poses": "holding a grid of poses (gravity balancing): q1 in [0, pi], q2 in [-pi/2, pi/2], 13 x 13",
    "move": "a 2 s quintic move from the paper's initial pose (pi/3, pi/4) to upright (pi/2, 0)",
}


def _commands(src: str) -> dict[str, str]:
    """The ``twolink`` command that gives each part of the section, for the CLI arm ``src``."""
    return {
        "equilibria": f"twolink equilibria {src} '--range=-2*pi:2*pi'",
        "modes": f"twolink modes {src}",
        "design_poses": f"twolink design-springs {src} --motion poses:0:pi:13,-pi/2:pi/2:13",
        "design_move": f"twolink design-springs {src} --motion quintic:pi/3,pi/4:pi/2,0:2",
    }


@dataclass(frozen=True)
class _Findings:
    """Everything the section reports about the spring arm and, for comparison, the free arm.

    Attributes:
        box: The search box of the equilibria [rad], :data:`SEARCH_BOX`.
        equilibria: The spring arm's equilibria in the box.
        equilibria_free: The free arm's.
        rest: The pose the modes are taken about [rad]: the first stable equilibrium
            (the first equilibrium when none is stable).
        modes: The spring arm's modes about ``rest``.
        advice: Fixed-step RK4 advice about ``rest`` (steps in [s]).
        hanging: The free arm's stable equilibrium nearest zero [rad].
        modes_free: The free arm's modes about ``hanging``.
        designs: The optimal springs for holding :data:`POSES` (``"poses"``) and for
            the quintic :data:`MOVE` (``"move"``).
    """

    box: np.ndarray
    equilibria: list[Equilibrium]
    equilibria_free: list[Equilibrium]
    rest: np.ndarray
    modes: ModalAnalysis
    advice: TimeStepAdvice
    hanging: np.ndarray
    modes_free: ModalAnalysis
    designs: dict[str, SpringDesign]

    @property
    def stable(self) -> list[Equilibrium]:
        """The stable equilibria of the spring arm."""
        return [e for e in self.equilibria if e.stable]


def _findings(arm: Arm, free: Arm) -> _Findings:
    """Compute the equilibria, modes and spring designs of ``arm`` (and of the ``free`` arm)."""
    box = np.array(SEARCH_BOX)
    equilibria = find_equilibria(arm, box)
    eq_free = find_equilibria(free, box)
    stable = [e for e in equilibria if e.stable]
    rest = stable[0].q if stable else equilibria[0].q
    hanging = min((e.q for e in eq_free if e.stable), key=lambda q: float(np.linalg.norm(q)))
    poses = pose_grid([p[:2] for p in POSES], [p[2] for p in POSES])
    move = quintic(MOVE[0], MOVE[1], MOVE[2], samples=401)
    return _Findings(
        box=box, equilibria=equilibria, equilibria_free=eq_free, rest=rest, modes=modal_analysis(arm, rest),
        advice=time_step_advice(arm, rest), hanging=hanging, modes_free=modal_analysis(free, hanging),
        designs={name: design_springs(arm, m, references={"paper springs": PAPER_SPRINGS})
                 for name, m in (("poses", poses), ("move", move))},
    )


def _figures(arm: Arm, found: _Findings, out: Path) -> list[Path]:
    """Write the potential with its equilibria, the mode shapes and the torques of each design into ``out``."""
    from ..analysis.plots import plot_modes, plot_potential, plot_torques

    files: list[Path] = []
    potential = plot_potential(arm, found.box, found.equilibria, out / "spring_arm_equilibria.png")
    if potential is not None:  # None only for an arm of more than two joints; the paper's has two
        files.append(potential)
    files.append(plot_modes(arm, found.modes, out / "spring_arm_modes.png"))
    for name, d in found.designs.items():
        profiles = list(d.references.values())[:2] + [d.optimal]
        files.append(plot_torques(profiles, out / f"spring_design_{name}.png", arm.joint_names,
                                  "Motor torque: no springs, the paper's springs, optimal springs"))
    return files


def _intro_markdown(reading: str) -> list[str]:
    """The heading and the arm: its inertia reading and springs (k [N m/rad], rest angles [rad])."""
    k = ", ".join(f"{s.stiffness:g}" for s in PAPER_SPRINGS)
    q0 = ", ".join(f"{s.rest_angle:.4g}" for s in PAPER_SPRINGS)
    return [
        "## The spring-attached arm: equilibria, modes, and the springs that balance it best",
        "",
        (f"The paper's arm ({reading} inertia) with the springs of the spring-attached runs: k = ({k}) N m/rad, "
         f"rest angles ({q0}) rad."),
        "",
    ]


def _equilibria_markdown(found: _Findings, commands: dict[str, str]) -> list[str]:
    """The table of equilibria and how they compare with the free arm's."""
    equilibria, stable, eq_free = found.equilibria, found.stable, found.equilibria_free
    md = [
        f"### Equilibria in [-2 pi, 2 pi]^2: {len(equilibria)} ({len(stable)} stable)",
        "",
        f"`{commands['equilibria']}`",
        "",
        "| q [rad] | q [deg] | kind | Hessian eigenvalues [N m/rad] | residual [N m] |",
        "| --- | --- | --- | --- | --- |",
    ]
    for e in equilibria:
        md.append(f"| {_v(e.q, '.6f')} | {_v(np.degrees(e.q), '.2f')} | {e.kind} | {_v(e.eigenvalues)} | "
                  f"{e.residual:.1e} |")
    return md + [
        "",
        f"Without springs the same box holds {len(eq_free)} equilibria, {sum(e.stable for e in eq_free)} of them "
        "stable (hanging straight down, 2 pi apart); with the springs "
        + ("the upright pose is the only one, and it is stable." if len(equilibria) == 1 and stable else
           f"there are {len(equilibria)}, {len(stable)} stable."),
        "",
    ]


def _modes_markdown(found: _Findings, commands: dict[str, str]) -> list[str]:
    """The table of modes (frequencies [Hz]), the free arm's for comparison, and the RK4 step advice [s]."""
    advice = found.advice
    md = [
        f"### Modes about q = {_v(found.rest)} rad",
        "",
        f"`{commands['modes']}`",
        "",
        "| mode | natural frequency [Hz] | damping ratio | shape (joint1, joint2) |",
        "| --- | --- | --- | --- |",
    ]
    for i, m in enumerate(found.modes.modes):
        md.append(f"| {i + 1} | {m.frequency_hz:.5g} | {m.damping_ratio:.3g} | {_v(m.shape, '+.4f')} |")
    return md + [
        "",
        f"For comparison, the free arm hanging at {_v(found.hanging)} rad: "
        + ", ".join(f"{m.frequency_hz:.4g} Hz" for m in found.modes_free.modes) + ". "
        f"Fixed-step RK4 on the spring arm is stable up to dt = {advice.max_stable_step:.4g} s and errs by "
        f"{advice.accuracy:g} per period at dt = {advice.accurate_step:.4g} s.",
        "",
    ]


def _designs_markdown(designs: dict[str, SpringDesign], commands: dict[str, str]) -> list[str]:
    """The table of optimal springs (k [N m/rad], q0 [rad]) and RMS torques [N m], the commands, the verdict."""
    md = [
        "### The springs that minimise the RMS motor torque",
        "",
        ("| motion | optimal k [N m/rad] | optimal q0 [rad] | RMS torque [N m]: none / paper / optimal | "
         "saving vs none | saving vs paper |"),
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for name, d in designs.items():
        none, paper = d.references["no springs"].rms_total, d.references["paper springs"].rms_total
        md.append(f"| {MOTIONS[name]} | {_v(d.stiffness)} | {_v(d.rest_angles)} | {none:.4g} / {paper:.4g} / "
                  f"{d.optimal.rms_total:.4g} | {100 * d.saving('no springs'):.1f} % | "
                  f"{100 * d.saving('paper springs'):.1f} % |")
    return md + [""] + [f"- {MOTIONS[n]}: `{commands[f'design_{n}']}`" for n in designs] + [
        "",
        "RMS torque is over both joints (square root of the summed mean squares). " + _verdict(designs),
        "",
    ]


def _data(reading: str, found: _Findings, commands: dict[str, str]) -> dict:
    """Every number of the section, JSON-ready."""
    return {
        "arm": {"reading": reading, "springs": [{"stiffness": s.stiffness, "rest_angle": s.rest_angle}
                                                for s in PAPER_SPRINGS]},
        "equilibria": {"box": found.box.tolist(), "found": [e.to_dict() for e in found.equilibria],
                       "without_springs": len(found.equilibria_free)},
        "modes": found.modes.to_dict(), "modes_free_hanging": found.modes_free.to_dict(),
        "time_step": found.advice.to_dict(),
        "spring_design": {name: dict(d.to_dict(), motion=MOTIONS[name], command=f"`{commands[f'design_{name}']}`")
                          for name, d in found.designs.items()},
        "commands": dict(commands),
    }


def section(ctx: Context) -> SectionResult:
    """:func:`spring_arm_section` into the report folder, on the reading the table section chose."""
    markdown, data, files = spring_arm_section(ctx.out_dir, ctx.reading_for_extensions)
    return SectionResult(markdown, data, list(files))
