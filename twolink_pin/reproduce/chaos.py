r"""Why the final angles depend on the solver: ode45's tolerance, a 1e-9 change of q1(0),
and the largest Lyapunov exponent with the predictability horizon it implies.

The exponent comes from :mod:`twolink_pin.analysis.lyapunov` (Benettin's method on the
variational equations).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.lyapunov import HORIZON_ERROR, RENORMALISE, horizon, largest_lyapunov_exponent
from ..model.arm import Arm
from ..reference import closed_form
from ..simulation.compiled.ode45 import ode45_two_link
from ..simulation.compiled.two_link import packed_arm
from ..simulation.motion import MATLAB_ODE45, simulate
from .figures import log_axis_values, new_figure, save_figure, time_axis
from .paper import PAPER_VALUES, final_angles_text
from .runs import PAPER_Q0, PAPER_T_FINAL, PAPER_V0, Context, SectionResult

RTOLS = tuple(10.0**-k for k in range(3, 13))  # 1e-3 (ode45's default) .. 1e-12
ATOL_RATIO = 1e-3  # atol = 1e-3 rtol, as ode45's defaults (1e-3, 1e-6)
PERTURBATION = 1e-9  # [rad] added to q1(0)
READING_STYLES = {"printed": "o-", "slender-rod": "s-", "point-mass": "^-"}


def tolerance_sweep(arm: Arm) -> list[dict[str, float]]:
    """Final angles and energy drift of the paper's run with MATLAB's ode45 at each of
    :data:`RTOLS` (atol = :data:`ATOL_RATIO` rtol), on ode45's own output points.

    The planar two-link arm runs on the compiled ode45 (the same steps as the Python
    one on the closed form); any other arm on :func:`simulate`.
    """
    out = []
    for rtol in RTOLS:
        atol = ATOL_RATIO * rtol
        if arm.parameters is not None and arm.is_planar_two_link:
            p = arm.parameters
            run = ode45_two_link(packed_arm(arm), [0.0, PAPER_T_FINAL], [*PAPER_Q0, *PAPER_V0], rtol=rtol, atol=atol)
            q, v = run.y[:, :2], run.y[:, 2:]
            e = closed_form.energy(p, q, v, stiffness=arm.stiffness, rest_angle=arm.rest_angles)
            total, kinetic = np.asarray(e.total), np.asarray(e.kinetic)
            q_final, nfev, success = q[-1], run.stats.nfevals, run.stats.success
        else:
            tr = simulate(arm, PAPER_Q0, PAPER_V0, PAPER_T_FINAL, method=MATLAB_ODE45, rtol=rtol, atol=atol,
                          backend="scipy")
            total, kinetic = np.asarray(tr.energy.total), np.asarray(tr.energy.kinetic)
            q_final, nfev, success = tr.q[-1], tr.nfev, tr.success
        drift_j = float(np.max(np.abs(total - total[0])))
        scale = max(abs(float(total[0])), float(np.max(np.abs(kinetic))), 1e-300)
        out.append({"rtol": rtol, "atol": atol, "q1_final": float(q_final[0]), "q2_final": float(q_final[1]),
                    "energy_drift": drift_j / scale, "energy_drift_J": drift_j, "nfev": int(nfev),
                    "success": bool(success)})
    return out


def section(ctx: Context) -> SectionResult:
    """Final angles against tolerance and initial state; Lyapunov exponent and horizon."""
    files: list[Path] = []
    data: dict[str, Any] = {"rtols": list(RTOLS), "perturbation_rad": PERTURBATION, "readings": {}}
    runs = ctx.free_runs()
    fig_tol, (ax_q1, ax_q2, ax_e) = new_figure(3, height=2.7)
    fig_div, (ax_div,) = new_figure(height=4.4)
    fig_lya, (ax_lya,) = new_figure(height=3.8)
    for run in runs:
        reading, ref = run.reading, run.trajectory
        sweep = tolerance_sweep(run.arm)
        perturbed = simulate(run.arm, (PAPER_Q0[0] + PERTURBATION, PAPER_Q0[1]), PAPER_V0, PAPER_T_FINAL,
                             t_eval=ref.t)
        gap = np.linalg.norm(np.hstack([perturbed.q - ref.q, perturbed.v - ref.v]), axis=1)
        lam, lya_t, running = largest_lyapunov_exponent(run.arm, PAPER_Q0, PAPER_V0, PAPER_T_FINAL)
        parted = np.flatnonzero(np.max(np.abs(perturbed.q - ref.q), axis=1) > HORIZON_ERROR)
        data["readings"][reading] = {
            "reference": {"method": ref.metadata.method, "rtol": ref.metadata.rtol, "atol": ref.metadata.atol,
                          "q1_final": float(ref.q[-1, 0]), "q2_final": float(ref.q[-1, 1]),
                          "energy_drift": ref.energy_drift()},
            "sweep": sweep,
            "perturbed": {"q1_final": float(perturbed.q[-1, 0]), "q2_final": float(perturbed.q[-1, 1]),
                          "final_state_gap": float(gap[-1]),
                          "parted_at_s": float(ref.t[parted[0]]) if parted.size else None},
            "lyapunov_exponent_per_s": lam,
            "lyapunov_running": {"t": lya_t.tolist(), "lambda": running.tolist()},
            "horizon_s": {"perturbation_1e-9": horizon(lam, PERTURBATION), "ode45_rtol_1e-3": horizon(lam, 1e-3)},
        }
        style = READING_STYLES.get(reading, "o-")
        ax_q1.semilogx([s["rtol"] for s in sweep], [s["q1_final"] for s in sweep], style, label=reading)
        ax_q2.semilogx([s["rtol"] for s in sweep], [s["q2_final"] for s in sweep], style, label=reading)
        ax_e.loglog([s["rtol"] for s in sweep], log_axis_values([s["energy_drift_J"] for s in sweep]), style,
                    label=reading)
        line = ax_div.semilogy(ref.t, log_axis_values(gap), lw=1.0, label=f"{reading}: |dx(t)|")[0]
        ax_div.semilogy(ref.t, PERTURBATION * np.exp(lam * ref.t), ":", color=line.get_color(), lw=1.2,
                        label=f"{reading}: 1e-9 exp({lam:.2f} t)")
        ax_lya.plot(lya_t, running, style, ms=3, label=f"{reading} ({lam:.2f} 1/s at 10 s)")
    mark_paper(ctx.result("forensics"), ax_q1, ax_q2, ax_e)
    for ax, name in ((ax_q1, "q1(10 s) [rad]"), (ax_q2, "q2(10 s) [rad]")):
        ax.set_ylabel(name)
    ax_e.set_ylabel("max |E(t) - E(0)| [J]")
    ax_e.set_xlabel("relative tolerance rtol of MATLAB's ode45 (lines: atol = 1e-3 rtol)")
    ax_e.set_xticks(RTOLS, [f"1e-{round(-math.log10(r))}" for r in RTOLS])
    ax_e.minorticks_off()
    ax_e.invert_xaxis()
    ax_q1.legend(loc="lower left", bbox_to_anchor=(0.0, 1.02), ncol=2, frameon=False, fontsize="small")
    fig_tol.suptitle("Final angles and energy drift against solver tolerance\n"
                     "(left: MATLAB ode45's default rtol = 1e-3)", fontsize="medium")
    files.append(save_figure(fig_tol, ctx.out_dir / "chaos_tolerance.png"))
    time_axis(ax_div, runs[0].trajectory)
    ax_div.set_ylabel("state distance |dq, dq'| [rad, rad/s]")
    ax_div.legend(loc="lower left", bbox_to_anchor=(0.0, 1.01), ncol=2, frameon=False, fontsize="small")
    fig_div.suptitle("Growth of a 1e-9 rad change of q1(0), with the Lyapunov rate", fontsize="medium")
    files.append(save_figure(fig_div, ctx.out_dir / "chaos_divergence.png"))
    ax_lya.set_xlabel("time t [s]")
    ax_lya.set_ylabel("running estimate of lambda [1/s]")
    ax_lya.legend(loc="lower left", bbox_to_anchor=(0.0, 1.01), ncol=3, frameon=False, fontsize="small")
    fig_lya.suptitle("Largest Lyapunov exponent (variational equations, Benettin)", fontsize="medium")
    files.append(save_figure(fig_lya, ctx.out_dir / "chaos_lyapunov.png"))
    return SectionResult(_markdown(data, [p.name for p in files], ctx.result("forensics")), data, files)


def mark_paper(forensics: dict[str, Any] | None, ax_q1: Any, ax_q2: Any, ax_e: Any) -> None:
    """The paper's final angles (dotted lines) and, when the forensics section found or
    came closest to the paper's setting, that setting's own run (a star at its RelTol:
    its AbsTol is not 1e-3 RelTol, so it is not a point of the lines)."""
    for ax, value in zip((ax_q1, ax_q2), PAPER_VALUES["q_final"]):
        ax.axhline(value, color="black", ls=":", lw=1.2, label="paper's final angle")
    if forensics is None:
        return
    row = forensics["found"] or forensics["closest"]
    label = (f"ode45 at the paper's setting (RelTol {row['rtol']:.0e}, AbsTol {row['atol']:.0e}), {row['reading']}"
             if forensics["found"] else f"closest setting searched (RelTol {row['rtol']:.0e}, AbsTol "
             f"{row['atol']:.0e}), {row['reading']}")
    for ax, name in ((ax_q1, "q1(10 s)"), (ax_q2, "q2(10 s)")):
        ax.plot([row["rtol"]], [row["values"][name]], "*", color="crimson", ms=13, mec="black", label=label,
                zorder=5)
    drift = forensics["comparison"]["energy"]["max_drift_J"]
    ax_e.plot([row["rtol"]], [drift], "*", color="crimson", ms=13, mec="black", zorder=5)


def lead(forensics: dict[str, Any] | None) -> str:
    """The section's opening, from what the forensics section found (or did not)."""
    chaotic = "the motion is chaotic, so the angles after 10 s depend on the solver and its tolerance"
    if forensics is None:
        return f"The paper's final angles {final_angles_text()} were not searched for here; {chaotic}."
    found = forensics["found"]
    if found is not None:
        c = forensics["comparison"]
        acc = c["accurate_values"]
        return (f"The paper's final angles {final_angles_text()} are what ode45 computes at RelTol "
                f"{found['rtol']:.0e}, AbsTol {found['atol']:.0e} (see 'The paper's solver'), a deterministic "
                f"computation reproduced to the printed digits. They are not the arm's: {chaotic}, and the "
                f"accurate solution ends at ({acc['q1(10 s)']:.4f}, {acc['q2(10 s)']:.4f}) rad. The tables "
                "below show how fast the answer changes with the tolerance and with the initial state.")
    closest = forensics["closest"]
    return (f"No ode45 setting searched reproduces the paper's final angles {final_angles_text()}; the closest "
            f"(RelTol {closest['rtol']:.0e}, AbsTol {closest['atol']:.0e}) misses by "
            f"{closest['worst_miss_printed_units']:.3g} units of the 4th decimal. {chaotic.capitalize()}.")


def _markdown(data: dict[str, Any], names: list[str], forensics: dict[str, Any] | None = None) -> str:
    lines = ["## Why the final angles depend on the solver", "", lead(forensics), "",
             "### Final angles against the tolerance of MATLAB's ode45 (atol = 1e-3 rtol, as its defaults)", ""]
    row = None if forensics is None else forensics["found"] or forensics["closest"]
    if row is not None and not math.isclose(row["atol"], ATOL_RATIO * row["rtol"]):
        lines += [f"The paper's setting (RelTol {row['rtol']:.0e}, AbsTol {row['atol']:.0e}) is not on this line "
                  f"(its AbsTol is {row['atol'] / row['rtol']:.0e} times its RelTol, not {ATOL_RATIO:.0e}): its final "
                  f"angles ({row['values']['q1(10 s)']:.4f}, {row['values']['q2(10 s)']:.4f}) rad are the star on "
                  "chaos_tolerance.png, the paper's the dotted lines.", ""]
    readings = list(data["readings"])
    lines.append("| rtol | " + " | ".join(f"{r}: q1, q2 (10 s) [rad] | {r}: max abs(E - E0) [J]" for r in readings)
                 + " |")
    lines.append("| --- | " + " | ".join("--- | ---" for _ in readings) + " |")
    for i, rtol in enumerate(data["rtols"]):
        cells = []
        for r in readings:
            s = data["readings"][r]["sweep"][i]
            cells.append(f"{s['q1_final']:.4f}, {s['q2_final']:.4f} | {s['energy_drift_J']:.2e}")
        lines.append(f"| {rtol:.0e} | " + " | ".join(cells) + " |")
    cells = []
    for r in readings:
        ref = data["readings"][r]["reference"]
        cells.append(f"{ref['q1_final']:.4f}, {ref['q2_final']:.4f} | drift {ref['energy_drift']:.1e} (relative)")
    lines.append("| DOP853 1e-10 (reference) | " + " | ".join(cells) + " |")
    lines += ["", "### A 1e-9 rad change of q1(0), and the largest Lyapunov exponent", "",
              "| reading | q1, q2 (10 s), q1(0) + 1e-9 [rad] | parted by 0.1 rad at [s] | lambda [1/s] | "
              "horizon from a 1e-9 error [s] | horizon at ode45 defaults (1e-3) [s] |",
              "| --- | --- | --- | --- | --- | --- |"]
    for r in readings:
        d = data["readings"][r]
        parted = d["perturbed"]["parted_at_s"]
        parted_text = "not within 10 s" if parted is None else f"{parted:.2f}"
        lines.append(f"| {r} | {d['perturbed']['q1_final']:.4f}, {d['perturbed']['q2_final']:.4f} | "
                     f"{parted_text} | {d['lyapunov_exponent_per_s']:.3f} | "
                     f"{d['horizon_s']['perturbation_1e-9']:.1f} | {d['horizon_s']['ode45_rtol_1e-3']:.1f} |")
    lines += ["", f"The horizon is t_h = ln(0.1 rad / error) / lambda, with lambda from the variational equations "
              f"renormalised every {RENORMALISE} s over the 10 s run (a finite-time estimate; see the running "
              "estimate). Beyond t_h no solver, however accurate, predicts the angles to 0.1 rad from an initial "
              "state known to that error, and ode45's defaults allow local errors of 1e-3 at every step. The same "
              "solver with the same settings still repeats its own answer to the last digits: the 1e-16 "
              "differences of floating-point arithmetic grow by about exp(lambda 10 s).", "",
              "Figures: " + ", ".join(f"[{n}]({n})" for n in names), ""]
    return "\n".join(lines)
