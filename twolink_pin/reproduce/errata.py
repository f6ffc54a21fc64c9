"""The paper's errata (docs/model.md §3), each with the evidence this code produced:
the sympy Euler-Lagrange derivation (:mod:`twolink_pin.reference.symbolic`) for the printed
equations, a simulation of the printed-sign spring for the energy it would inject, and
the numbers of the table and chaos sections for the inertia and the final angles.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.parameters import InertiaReading, Spring
from ..model.passive import spring_torque
from ..reference.symbolic import errata_evidence
from ..simulation.motion import simulate
from .figures import legend, new_figure, save_figure, time_axis
from .paper import final_angles_text
from .runs import PAPER_Q0, PAPER_V0, ZERO_REST_SPRINGS, Context, SectionResult, paper_arm

WRONG_SIGN_T_FINAL = 0.5  # [s]: the printed-sign arm runs away within a second
WRONG_SIGN_SAMPLES = 201


def printed_sign_spring(reading: InertiaReading, springs: tuple[Spring, Spring] = ZERO_REST_SPRINGS) -> dict[str, Any]:
    """Simulate the paper's printed spring sign, ``M q'' + C q' + G - K q = 0``.

    :class:`Spring` refuses a negative stiffness, so the arm carries the correct springs
    and an input torque ``tau = 2 K (q - q0)`` turns their net torque into ``+K (q - q0)``.
    The ledger's input work is then exactly the energy the wrong sign injects into the
    physical energy ``E = T + V + U``; the wrong model's own conserved quantity
    ``T + V - U`` is checked alongside as independent evidence that it was simulated.
    """
    arm = paper_arm(reading, springs=list(springs))
    k, q0 = arm.stiffness.copy(), arm.rest_angles.copy()
    wrong = simulate(arm, PAPER_Q0, PAPER_V0, WRONG_SIGN_T_FINAL, samples=WRONG_SIGN_SAMPLES,
                     torque=lambda t, q, v: -2.0 * spring_torque(k, q0, q))
    right = simulate(arm, PAPER_Q0, PAPER_V0, WRONG_SIGN_T_FINAL, samples=WRONG_SIGN_SAMPLES)
    e = wrong.energy
    wrong_invariant = np.asarray(e.kinetic) + np.asarray(e.gravity) - np.asarray(e.spring)
    total = np.asarray(e.total)
    injected = total - float(total[0])
    marks = [0.1, 0.25, 0.5]
    at = {f"{t:g}": float(np.interp(t, wrong.t, injected)) for t in marks}
    return {
        "reading": reading,
        "springs": [{"stiffness": s.stiffness, "rest_angle": s.rest_angle} for s in springs],
        "t_final_s": WRONG_SIGN_T_FINAL,
        "E0_J": float(total[0]),
        "injected_J_at": at,
        "input_work_J": float(wrong.input_work[-1]),
        "ledger_drift": wrong.energy_drift(),
        "wrong_invariant_spread_J": float(np.ptp(wrong_invariant)),
        "correct_energy_spread_J": float(np.ptp(np.asarray(right.energy.total))),
        "q_final_wrong": wrong.q[-1].tolist(),
        "q_final_right": right.q[-1].tolist(),
        "_trajectories": (wrong, right),
    }


def section(ctx: Context) -> SectionResult:
    """Errata 1-5 with evidence."""
    reading = ctx.reading_for_extensions
    symbolic = errata_evidence()
    spring = printed_sign_spring(reading)
    wrong, right = spring.pop("_trajectories")
    fig, (ax,) = new_figure(height=4.0)
    ax.semilogy(wrong.t, np.maximum(np.asarray(wrong.energy.total), 1e-3), color="tab:red", lw=1.4,
                label="printed sign -k q: physical energy E = T + V + U")
    ax.semilogy(right.t, np.asarray(right.energy.total), color="black", lw=1.4, ls="--",
                label="derived sign +k (q - q0): E (constant)")
    time_axis(ax, wrong)
    ax.set_ylabel("total energy E [J] (log scale)")
    legend(ax, ncol=1)
    k_text = ", ".join(f"{s['stiffness']:g}" for s in spring["springs"])
    fig.suptitle(f"Energy injected by the printed spring sign (k = {k_text} N m/rad, q0 = 0, {reading})",
                 fontsize="medium")
    path = save_figure(fig, ctx.out_dir / "errata_spring_sign.png")

    table = ctx.result("paper_table") or {}
    chaos = ctx.result("chaos") or {}
    lines = ["## Errata of the paper, with the evidence", "",
             "Numbered as in `docs/model.md` §3 of the twolink-pin repository, which derives the equations "
             "(§2) and says what each erratum changes.", ""]
    for item in symbolic:
        lines += [f"**{item['erratum']}. Eqs. {item['equations']}: {item['what']}.** "
                  f"Derived by sympy from L = T - V - U; printed minus derived = `{item['difference']}` "
                  f"(wrong in general: {item['paper_wrong']}; harmless when {item['vanishes_when']}; "
                  f"at the paper's values and q = (pi/3, pi/4), q' = (1, 1): {item['at_paper_values']}).", ""]
        if item["erratum"] == 3:
            inj = spring["injected_J_at"]
            lines += [f"Simulated with the printed sign (k = {k_text} N m/rad, q0 = 0, {reading} reading, from the "
                      f"paper's initial state, E(0) = {spring['E0_J']:.4f} J), the spring pushes the arm away from "
                      f"rest and injects {inj['0.1']:.3g} J by t = 0.1 s, {inj['0.25']:.3g} J by 0.25 s and "
                      f"{inj['0.5']:.4g} J by 0.5 s into E = T + V + U; the ledger balances to "
                      f"{spring['ledger_drift']:.1e} and the wrong model's own invariant T + V - U stays within "
                      f"{spring['wrong_invariant_spread_J']:.1e} J, so this is the printed equation integrated "
                      f"accurately. With the derived sign E stays within {spring['correct_energy_spread_J']:.1e} J. "
                      f"Figure: [{path.name}]({path.name}).", ""]
    lines += [erratum_4(table), "", erratum_5(ctx.result("forensics"), chaos, table), ""]
    data = {"symbolic": symbolic, "printed_sign_spring": spring, "figure": path.name}
    return SectionResult("\n".join(lines), data, [path])


def erratum_4(table: dict[str, Any]) -> str:
    """Erratum 4 (the inertia), from the table section's decision and its evidence."""
    chosen = table.get("chosen_reading")
    medians = table.get("median_velocity_error", {})
    text = ("**4. Section 5: 'all other parameters are 1.0', so I1 = I2 = 1.0 kg m^2.** Median error of the four "
            "velocity-range ends of the accurate solution: "
            + ", ".join(f"{r} {100 * m:.3g} %" for r, m in medians.items()) + ". ")
    if chosen is None:
        return text + "No reading reproduces the paper."
    how = ("its ode45 setting reproduces every published number to the printed digits"
           if table.get("reading_by_paper_solver") == chosen else "its velocity ranges match")
    return text + f"The {chosen} reading reproduces the paper ({how}); the printed one does not."


def erratum_5(forensics: dict[str, Any] | None, chaos: dict[str, Any], table: dict[str, Any]) -> str:
    """Erratum 5 (the final angles), from the forensics and chaos sections' numbers."""
    found = None if forensics is None else forensics["found"]
    lams = "; ".join(f"{r}: lambda = {d['lyapunov_exponent_per_s']:.2f} 1/s"
                     for r, d in chaos.get("readings", {}).items())
    if forensics is not None and found is not None:
        c = forensics["comparison"]
        acc, err, en, inc = c["accurate_values"], c["final_angle_error_rad"], c["energy"], c["inconsistency"]
        return (f"**5. The final angles after 10 s {final_angles_text()} are the solver's, not the arm's.** ode45 at "
                f"RelTol {found['rtol']:.0e}, AbsTol {found['atol']:.0e} gives them to the printed digits; the "
                f"accurate solution ends at ({acc['q1(10 s)']:.4f}, {acc['q2(10 s)']:.4f}) rad, "
                f"({err[0]:+.2f}, {err[1]:+.2f}) rad away, because the motion is chaotic ({lams}). The same run "
                f"drifts the 'constant' energy by up to {en['max_drift_J']:.4f} J, and its max T - (E(0) - min V) = "
                f"{inc['run_J']:.4f} J against the paper's {inc['paper_J']:.4f} J"
                + (" explains the paper's energy inconsistency." if inc["explained"] else "."))
    sweep_notes = []
    for r, d in chaos.get("readings", {}).items():
        first = d["sweep"][0]
        sweep_notes.append(f"{r}: ode45 at its defaults drifts E by {first['energy_drift_J']:.2g} J and ends at "
                           f"q = ({first['q1_final']:.2f}, {first['q2_final']:.2f}) rad against "
                           f"({d['reference']['q1_final']:.2f}, {d['reference']['q2_final']:.2f}) accurately")
    closest = "" if forensics is None else (
        f" No ode45 setting searched reproduced them (closest: RelTol {forensics['closest']['rtol']:.0e}, AbsTol "
        f"{forensics['closest']['atol']:.0e}, worst miss {forensics['closest']['worst_miss_printed_units']:.3g} "
        "printed units).")
    return ("**5. The final angles after 10 s depend on the solver.** " + "; ".join(sweep_notes) + f" ({lams})."
            + closest + f" The paper's own energies are inconsistent by "
            f"{table.get('paper_energy_inconsistency_J', float('nan')):.4f} J.")
