"""The paper's arm swung up with the least effort, without and with springs: what the
springs save or cost the motors (Crocoddyl, the ``optimal`` extra; skipped without it).

The task is the swing-up from hanging (q = (-pi/2, 0)) to upright (q = (pi/2, 0)) at
rest in :data:`SWING_UP_SECONDS`, on the arm of the reading the report chose, solved by
FDDP with the springs in the model (:mod:`twolink_pin.control.optimal`) for no springs,
the paper's preloaded springs and the springs ``design_springs`` recommends for the
task's quintic reference.  Every sentence of the section is made from those numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..control.optimal import INSTALL, compare_springs, comparison_figure, swing_up
from ..errors import DependencyError
from .runs import Context, SectionResult, paper_arm

SWING_UP_SECONDS = 2.0  # [s]
KNOTS = 100  # RK4 steps of 20 ms


def verdict(saving: float) -> str:
    """``"they save 66 % of the effort"`` or ``"they cost 2.8 times the effort"`` of the arm without
    springs, from ``saving = 1 - effort / effort without springs``."""
    if saving >= 0:
        return f"they save {100 * saving:.0f} % of the effort"
    return f"they cost {1 - saving:.2g} times the effort"


def replay_sentence(rows: Sequence[Any], step_ms: float) -> str:
    """What the open-loop replays say: a converged solution follows the solver's own RK4
    exactly, so its replay by the accurate integrator differs by that RK4's error; an
    unconverged one is not yet a motion of the arm, and its distance is said apart."""
    done = [r for r in rows if r.result.converged]
    rest = [r for r in rows if not r.result.converged]
    parts = []
    if done:
        parts.append(f"Replayed open loop by the accurate integrator, the converged solutions ("
                     f"{', '.join(r.label for r in done)}) end within {max(r.replay_error for r in done):.2g} of the "
                     f"solver's final state (|x(T) - x_N|, angles in rad and velocities in rad/s in one norm): the "
                     f"error of its RK4 at {step_ms:g} ms steps, which they follow exactly.")
    for r in rest:
        parts.append(f"The {r.label} solution did not converge in {r.result.iterations} iterations: its knots are "
                     f"not yet a motion of the arm, and its replay ends {r.replay_error:.2g} away (the same norm).")
    return " ".join(parts)


def section(ctx: Context) -> SectionResult:
    """The swing-up comparison table, its figure and what it says."""
    reading = ctx.reading_for_extensions
    title = "## Optimal swing-up of the paper's arm, without and with springs"
    try:
        comparison = compare_springs(paper_arm(reading), swing_up(SWING_UP_SECONDS), codesign=False, knots=KNOTS)
    except DependencyError:
        text = f"{title}\n\nSkipped: Crocoddyl is not installed ({INSTALL}).\n"
        return SectionResult(text, {"skipped": "crocoddyl is not installed"}, [])
    comparison_figure([comparison], str(ctx.out_dir / "optimal_swing_up.png"))
    paper, designed = comparison.row("paper"), comparison.row("designed")
    none = comparison.row("none")
    k1, q01 = paper.springs[0].stiffness, paper.springs[0].rest_angle
    wound = q01 - comparison.task.x_start[0]  # [rad] spring 1's wind-up at the hanging start
    push = k1 * wound  # [N m] what it pushes there
    paper_saving = comparison.saving("paper")
    why = ("more than the swing needs: the motors spend their effort braking it" if paper_saving < 0
           else "which the swing puts to use")
    lines = [
        title, "",
        f"Minimum effort (integral of |tau|^2 dt) swing-up from hanging to upright at rest in {SWING_UP_SECONDS:g} s "
        f"on the {reading} arm, springs and dampers in the dynamics (Crocoddyl FDDP, {KNOTS} RK4 knots; "
        f"`twolink optimal paper:{reading} --task swing-up:{SWING_UP_SECONDS:g} --knots {KNOTS} --out swing-up.npz`"
        "<!-- long: minutes, three Crocoddyl solves -->):", "",
        comparison.table(), "",
        f"Without springs the motors spend {none.result.effort:.4g} N^2 m^2 s "
        f"(peak {none.result.peak_torque:.3g} N m). "
        f"With the paper's springs, which hold the arm upright at no cost, {verdict(paper_saving)}: "
        f"at the hanging start spring 1 is wound by {wound:.3g} rad and pushes {push:.3g} N m, {why}. "
        f"With the springs design_springs recommends for this move "
        f"(k = {designed.springs[0].stiffness:.3g}, {designed.springs[1].stiffness:.3g} N m/rad), "
        f"{verdict(comparison.saving('designed'))}, and the motor energy (positive work) goes from "
        f"{none.positive_work:.3g} J to {designed.positive_work:.3g} J. "
        + replay_sentence(comparison.rows, 1000 * SWING_UP_SECONDS / KNOTS), "",
        "Figure: [optimal_swing_up.png](optimal_swing_up.png).", "",
    ]
    data = {"reading": reading, **comparison.to_dict(), "spring1_push_at_start_N_m": push,
            "files": ["optimal_swing_up.png"]}
    return SectionResult("\n".join(lines), data, [ctx.out_dir / "optimal_swing_up.png"])
