"""The paper's arm swung up with the least effort, without and with springs: what the
springs save or cost the motors (Crocoddyl, the ``optimal`` extra; skipped without it).

The task is the swing-up from hanging (q = (-pi/2, 0)) to upright (q = (pi/2, 0)) at
rest in :data:`SWING_UP_SECONDS`, on the arm of the reading the report chose, solved by
FDDP with the springs in the model (:mod:`twolink_pin.control.optimal`) for no springs,
the paper's preloaded springs and the springs ``design_springs`` recommends for the
task's quintic reference.  Every sentence of the section is made from those numbers:
a ratio of efforts is quoted only between solved motions (converged, ending at the goal),
and each motion's replays on the arm, with the solver's feedback gains and open loop, are
said with their final errors.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..control.optimal import INSTALL, compare_springs, comparison_figure, swing_up
from ..errors import DependencyError
from .runs import Context, SectionResult, paper_arm
from .shipped import PAPER_SPRINGS

SWING_UP_SECONDS = 2.0  # [s]
KNOTS = 100  # RK4 steps of 20 ms
CHOICES = ("none", "paper", "designed")  # the spring sets compared
#: FDDP's iteration cap here: the slender-rod arm with the paper's springs takes 229.
MAX_ITERATIONS = 400


def verdict(saving: float) -> str:
    """``"they save 66 % of the effort"`` or ``"they cost 2.8 times the effort"`` of the arm without
    springs, from ``saving = 1 - effort / effort without springs``."""
    if saving >= 0:
        return f"they save {100 * saving:.0f} % of the effort"
    return f"they cost {1 - saving:.2g} times the effort"


def compared(row: Any, none: Any, saving: float) -> str:
    """:func:`verdict` when both motions are solved; else which is not, and no number."""
    unsolved = [r for r in (row, none) if r.status != "solved"]
    if not unsolved:
        return verdict(saving)
    return ("no ratio of efforts is quoted: " +
            ", ".join(f"the {r.label} solve {r.status} ({r.result.iterations} iterations)" for r in unsolved))


def replay_sentence(rows: Sequence[Any], step_ms: float) -> str:
    """What the replays on the arm say: with the solver's feedback gains each motion ends at
    its goal; open loop, a solved motion ends away from its solution by the RK4 error of the
    solver's step and from the goal by that error grown along the motion."""
    closed = ", ".join(f"{r.label} {r.closed_loop}" for r in rows)
    opened = ", ".join(f"{r.label} {r.open_loop}" for r in rows)
    worst = max(rows, key=lambda r: r.closed_loop.angle)
    tol = worst.result.tolerance
    reached = all(r.closed_loop.within(tol) for r in rows)
    return (f"Replayed on the arm by the accurate integrator, each step's torque set at its knot by the solver's "
            f"own Riccati gains (u = u_k - K_k (x - x_k)), the motions end {closed} from upright at rest (the "
            f"largest joint error), {'all' if reached else 'not all'} within the goal tolerance of {tol[0]:g} rad "
            f"and {tol[1]:g} rad/s. Played open loop, the same torques end {opened}: the error of the solver's "
            f"RK4 at {step_ms:g} ms steps, grown along the motion.")


def section(ctx: Context) -> SectionResult:
    """The swing-up comparison table, its figure and what it says."""
    reading = ctx.reading_for_extensions
    title = "## Optimal swing-up of the paper's arm, without and with springs"
    try:
        comparison = compare_springs(paper_arm(reading), swing_up(SWING_UP_SECONDS), choices=CHOICES,
                                     named={"paper": PAPER_SPRINGS}, codesign=False, knots=KNOTS,
                                     max_iterations=MAX_ITERATIONS)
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
        f"`twolink optimal paper:{reading} --task swing-up:{SWING_UP_SECONDS:g} --knots {KNOTS} --max-iterations "
        f"{MAX_ITERATIONS} --out swing_up.npz`<!-- long: minutes, three Crocoddyl solves -->; end errors are the "
        "largest joint's, angle [rad] / velocity "
        "[rad/s]):", "",
        comparison.table(), "",
        f"Without springs the motors spend {none.result.effort:.4g} N^2 m^2 s "
        f"(peak {none.result.peak_torque:.3g} N m). "
        f"With the paper's springs, which hold the arm upright at no cost, {compared(paper, none, paper_saving)}: "
        f"at the hanging start spring 1 is wound by {wound:.3g} rad and pushes {push:.3g} N m, {why}. "
        f"With the springs design_springs recommends for this move "
        f"(k = {designed.springs[0].stiffness:.3g}, {designed.springs[1].stiffness:.3g} N m/rad), "
        f"{compared(designed, none, comparison.saving('designed'))}, and the motor energy (positive work) goes from "
        f"{none.positive_work:.3g} J to {designed.positive_work:.3g} J. "
        + replay_sentence(comparison.rows, 1000 * SWING_UP_SECONDS / KNOTS), "",
        "Figure: [optimal_swing_up.png](optimal_swing_up.png).", "",
    ]
    data = {"reading": reading, **comparison.to_dict(), "spring1_push_at_start_N_m": push,
            "files": ["optimal_swing_up.png"]}
    return SectionResult("\n".join(lines), data, [ctx.out_dir / "optimal_swing_up.png"])
