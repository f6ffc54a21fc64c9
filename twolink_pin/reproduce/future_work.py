"""The paper's future work (its Section 6), done: the same run with torsion springs, its
angle, velocity and energy plots, and one comparison figure per quantity with the free arm.

Two spring sets, on the arm of the reading that reproduces the paper:

* preloaded (eq. 26): :data:`twolink_pin.reproduce.shipped.PAPER_SPRINGS`, k = (40, 15) N m/rad with
  rest angles (pi/2, 0): link 1 is held upright;
* relaxed at zero: :data:`~twolink_pin.reproduce.runs.ZERO_REST_SPRINGS`, k = (20, 10) N m/rad with q0 = 0 (the
  paper's eqs. 24-25 with the sign corrected), stiff enough to matter: each k exceeds the
  largest gravity torque on its joint, and the spring energy at the start is of the order
  of the free arm's total energy.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .figures import comparison_figure, paper_figures
from .runs import FINE_SAMPLES, PAPER_T_FINAL, ZERO_REST_SPRINGS, Context, Run, SectionResult, describe_springs
from .shipped import PAPER_SPRINGS


def run_summary(run: Run) -> dict[str, Any]:
    """Ranges, energies and turns of one run, read from its samples every 0.5 ms (its
    ``fine`` copy; the 921 samples of the paper's run miss a peak by up to 1 %)."""
    tr = run.fine if run.fine is not None else run.trajectory
    e = tr.energy
    mech = np.asarray(e.kinetic) + np.asarray(e.gravity)
    return {
        "name": run.name,
        "stiffness": run.arm.stiffness.tolist(),
        "rest_angles": run.arm.rest_angles.tolist(),
        "q1_range": [float(tr.q[:, 0].min()), float(tr.q[:, 0].max())],
        "q2_range": [float(tr.q[:, 1].min()), float(tr.q[:, 1].max())],
        "v1_range": [float(tr.v[:, 0].min()), float(tr.v[:, 0].max())],
        "v2_range": [float(tr.v[:, 1].min()), float(tr.v[:, 1].max())],
        "kinetic_max": float(np.max(e.kinetic)),
        "spring_max": float(np.max(e.spring)),
        "E0": float(np.asarray(e.total)[0]),
        "energy_drift": tr.energy_drift(),
        "T_plus_V_spread_J": float(np.ptp(mech)),
        "turns": [float(np.ptp(tr.q[:, i]) / (2.0 * math.pi)) for i in range(2)],
    }


def section(ctx: Context) -> SectionResult:
    """Figures and table of the spring-attached runs against the free arm."""
    reading = ctx.reading_for_extensions
    free = ctx.run(f"free-{reading}")
    spring_runs = ctx.spring_runs()
    files: list[Path] = []
    per_run: dict[str, list[str]] = {}
    for run in spring_runs:
        written = paper_figures(run, ctx.out_dir, paper_marks=False)
        files += written
        per_run[run.name] = [p.name for p in written]
    compared = [free] + spring_runs
    for quantity in ("angles", "velocities", "energies"):
        files.append(comparison_figure(compared, quantity, ctx.out_dir / f"compare_{quantity}.png",
                                       f"Free arm against spring-attached arms: {quantity} ({reading} reading)"))
    summaries = [run_summary(r) for r in compared]
    p = free.parameters
    g1 = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g  # [N m], largest gravity torque on joint 1
    g2 = p.m2 * p.lc2 * p.g
    zero = ctx.run("springs-zero-rest")
    u0 = float(np.asarray(zero.trajectory.energy.spring)[0])
    e_free = float(np.asarray(free.trajectory.energy.total)[0])
    why = (f"q0 = 0 pair: k = ({ZERO_REST_SPRINGS[0].stiffness:g}, {ZERO_REST_SPRINGS[1].stiffness:g}) N m/rad, "
           f"chosen to matter: k1 exceeds the largest gravity torque on joint 1, (m1 lc1 + m2 l1) g = {g1:.3g} N m, "
           f"and k2 the {g2:.3g} N m on joint 2, so over a radian the springs outpull gravity; the spring energy at "
           f"the start, U(0) = {u0:.4g} J, is of the order of the free arm's E = {e_free:.4g} J.")
    lines = ["## Future work of the paper: the arm with springs attached", "",
             f"The paper's run (same initial state, 10 s) on the {reading} arm with two spring sets:", "",
             f"- preloaded (eq. 26): {describe_springs(PAPER_SPRINGS)} (twolink_pin.reproduce.shipped.PAPER_SPRINGS);",
             f"- {why}", "",
             "| run | q1 range [rad] | q2 range [rad] | q1' range [rad/s] | q2' range [rad/s] | max T [J] | "
             "E(0) [J] | E drift | spread of T + V [J] | turns of link 1, 2 |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]

    def rng(x: list[float]) -> str:
        return f"{x[0]:.3f} .. {x[1]:.3f}"

    for s in summaries:
        lines.append(f"| {s['name']} | {rng(s['q1_range'])} | {rng(s['q2_range'])} | {rng(s['v1_range'])} | "
                     f"{rng(s['v2_range'])} | {s['kinetic_max']:.3f} | {s['E0']:.4f} | {s['energy_drift']:.1e} | "
                     f"{s['T_plus_V_spread_J']:.3f} | {s['turns'][0]:.2f}, {s['turns'][1]:.2f} |")
    lines += ["", f"Ranges and max T are read from samples every {1000 * PAPER_T_FINAL / (FINE_SAMPLES - 1):g} ms, "
              "as the accurate values of the tables above (the paper's 921 samples miss a peak by up to 1 %).", "",
              "The paper expected that 'the total energy of the spring-attached two-link manipulator will not "
              "remain constant'. It does, once the spring energy U is counted (E drift above); only T + V exchanges "
              "energy with the springs (its spread above).", "",
              "Figures: " + "; ".join(f"{name}: " + ", ".join(f"[{n}]({n})" for n in names)
                                      for name, names in per_run.items())
              + "; comparison with the free arm: "
              + ", ".join(f"[compare_{q}.png](compare_{q}.png)" for q in ("angles", "velocities", "energies")), ""]
    data = {"reading": reading, "choice": why, "runs": summaries, "files": [f.name for f in files]}
    return SectionResult("\n".join(lines), data, files)
