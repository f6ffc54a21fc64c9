"""Which solver settings made the paper's numbers: a search over what MATLAB's ode45
could have been given, and what the setting found says about the paper's statements.

The paper ran MATLAB (its Section 5) and printed 921 samples: ode45 with a two-element
time span returns ``1 + 4 nsteps`` rows, so 921 rows are 230 steps.  ode45 is
deterministic, so the same equations, initial state and ``odeset`` settings give the
same numbers, chaos or not (:mod:`twolink_pin.simulation.matlab`).  :func:`search` runs ode45 for
every inertia reading x RelTol x AbsTol of :data:`RTOLS` x :data:`ATOLS` (MATLAB's
defaults first) and for the equations as derived and, where they differ at the paper's
parameters, as printed (eqs. 14-15), and scores each run against the paper's published
numbers in units of their last printed digit.  A setting *reproduces* the paper when
its sample count is 921 and every published solver-dependent number
(:data:`~.paper.SOLVER_DEPENDENT`) rounds to the printed one.

The search integrates the closed form with the compiled ode45
(:func:`twolink_pin.simulation.compiled.ode45.ode45_two_link`, the same steps as the Python one)
for speed; the setting found is then run again through the library (Pinocchio's ABA in
``simulate(method="matlab-ode45")``) and both are reported.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..model.parameters import INERTIA_READINGS, InertiaReading, TwoLinkParameters
from ..reference import closed_form
from ..simulation.compiled.ode45 import ode45_two_link
from ..simulation.compiled.two_link import derivative_printed, packed_parameters, packed_printed
from ..simulation.motion import MATLAB_ODE45, simulate
from .paper import (
    PAPER_SAMPLES,
    PAPER_VALUES,
    PRINTED_DIGITS,
    PRINTED_UNIT,
    SOLVER_DEPENDENT,
    UNITS,
    energy_inconsistency_text,
    paper_energy_inconsistency,
)
from .runs import (
    DEPARTURE,
    PAPER_Q0,
    PAPER_T_FINAL,
    PAPER_V0,
    Context,
    Run,
    SectionResult,
    departure_time,
    inertia_label,
    paper_arm,
)

RTOLS: tuple[float, ...] = tuple(10.0**-k for k in range(3, 9))  # 1e-3 (MATLAB's default) .. 1e-8
ATOLS: tuple[float, ...] = tuple(10.0**-k for k in range(3, 11))  # 1e-3 .. 1e-10
MATLAB_DEFAULTS = (1e-3, 1e-6)  # (RelTol, AbsTol)

OdeFunction = Callable[[float, np.ndarray], np.ndarray]


def printed_state_derivative(p: TwoLinkParameters) -> OdeFunction:
    """``f(t, x)`` of the paper's eqs. (14)-(15) exactly as printed (no springs).

    They differ from the derived equations by the stray ``m2`` of erratum 2:
    ``M11 = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 m2 l1 lc2 cos q2) + I1 + I2``.  The equations
    are written once, as the compiled :func:`~twolink_pin.simulation.compiled.two_link.derivative_printed`
    the search's ode45 calls; this wraps it for one state at a time.
    """
    constants = packed_printed(p)

    def f(_t: float, x: np.ndarray) -> np.ndarray:
        out = np.empty(4)
        derivative_printed(constants, np.asarray(x, dtype=np.float64), out)
        return out

    return f


def printed_kinetic_energy(p: TwoLinkParameters, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Kinetic energy by the paper's eq. (6)/(20) as printed, ``m lc`` for ``m lc^2`` [J]."""
    v1, v2, c2 = v[..., 0], v[..., 1], np.cos(q[..., 1])
    return (0.5 * p.m1 * p.lc1 * v1 * v1 + 0.5 * p.I1 * v1 * v1 + 0.5 * p.m2 * p.l1 * p.l1 * v1 * v1
            + 0.5 * p.m2 * p.lc2 * (v1 + v2) ** 2 + p.m2 * p.l1 * p.lc2 * v1 * c2 * (v1 + v2)
            + 0.5 * p.I2 * (v1 + v2) ** 2)


def equation_variants(p: TwoLinkParameters) -> tuple[dict[str, OdeFunction], float]:
    """The equations to search for ``p``: ``"derived"``, and ``"printed"`` unless the two
    agree exactly at the paper's parameters.  Also returns the largest difference of their
    accelerations over a grid of states [rad/s^2] (0 when the printed errors vanish)."""
    derived, printed = closed_form.state_derivative(p), printed_state_derivative(p)
    grid = np.linspace(-math.pi, math.pi, 7)
    diff = 0.0
    for q1 in grid:
        for q2 in grid:
            x = np.array([q1, q2, 1.3 * q2, -0.7 * q1])
            diff = max(diff, float(np.max(np.abs(derived(0.0, x) - printed(0.0, x)))))
    variants = {"derived": derived}
    if diff > 0.0:
        variants["printed"] = printed
    return variants, diff


def settings() -> list[tuple[float, float]]:
    """(RelTol, AbsTol) pairs in search order: MATLAB's defaults first."""
    rest = [(r, a) for r in RTOLS for a in ATOLS if (r, a) != MATLAB_DEFAULTS]
    return [MATLAB_DEFAULTS, *rest]


def _published(p: TwoLinkParameters, q: np.ndarray, v: np.ndarray) -> dict[str, tuple[float, int]]:
    """Each of :data:`SOLVER_DEPENDENT`: its value and the sample it is read at."""
    e = closed_form.energy(p, q, v)
    kinetic, gravity = np.asarray(e.kinetic), np.asarray(e.gravity)
    end = len(q) - 1
    at = {"q1(10 s)": (q[:, 0], end), "q2(10 s)": (q[:, 1], end),
          "min q1'": (v[:, 0], int(np.argmin(v[:, 0]))), "max q1'": (v[:, 0], int(np.argmax(v[:, 0]))),
          "min q2'": (v[:, 1], int(np.argmin(v[:, 1]))), "max q2'": (v[:, 1], int(np.argmax(v[:, 1]))),
          "max T": (kinetic, int(np.argmax(kinetic))), "min V": (gravity, int(np.argmin(gravity)))}
    return {name: (float(x[i]), i) for name, (x, i) in at.items()}


def published_numbers(p: TwoLinkParameters, q: np.ndarray, v: np.ndarray) -> dict[str, float]:
    """The run's value of each of :data:`SOLVER_DEPENDENT`, read off its samples as the
    paper read its own (extremes over the output points, energies by docs/model.md §2.2)."""
    return {name: value for name, (value, _) in _published(p, q, v).items()}


def published_times(p: TwoLinkParameters, t: np.ndarray, q: np.ndarray, v: np.ndarray) -> dict[str, float]:
    """When the run reaches each of :data:`SOLVER_DEPENDENT` [s] (the final angles: at its end)."""
    return {name: float(t[i]) for name, (_, i) in _published(p, q, v).items()}


def paper_numbers() -> dict[str, float]:
    """The paper's value of each of :data:`SOLVER_DEPENDENT`."""
    return {name: PAPER_VALUES[key][index] for key, index, name in SOLVER_DEPENDENT}


def score(values: dict[str, float], samples: int, paper: dict[str, float] | None = None) -> dict[str, Any]:
    """Misses of ``values`` against the paper in printed units, and whether they reproduce it."""
    paper = paper_numbers() if paper is None else paper
    misses = {name: abs(values[name] - paper[name]) / PRINTED_UNIT for name in paper}
    worst = max(misses, key=misses.__getitem__)
    digits = all(abs(values[name] - paper[name]) <= PRINTED_DIGITS * (1 + 1e-9) for name in paper)
    return {"misses_printed_units": misses, "worst_miss_printed_units": misses[worst], "worst_quantity": worst,
            "samples_match": samples == PAPER_SAMPLES, "reproduces": digits and samples == PAPER_SAMPLES}


def search(readings: Sequence[InertiaReading] = INERTIA_READINGS) -> dict[str, Any]:
    """Run ode45 at every setting for every reading and equation variant; score each run.

    Returns the rows in search order, the setting found (the first row that reproduces,
    or ``None``), the closest row (smallest worst miss among 921-sample runs if any,
    else overall) and the equation variants searched.
    """
    rows: list[dict[str, Any]] = []
    variants_note: dict[str, float] = {}
    arms = {}
    for reading in readings:
        p = TwoLinkParameters.paper(reading)
        variants, variants_note[reading] = equation_variants(p)
        packed = {"derived": packed_parameters(p), "printed": packed_printed(p)}
        arms[reading] = (p, [(equations, packed[equations]) for equations in variants])
    for rtol, atol in settings():
        for reading in readings:
            p, forms = arms[reading]
            for equations, constants in forms:
                # The compiled ode45 takes the same steps as twolink_pin.simulation.matlab.ode45 on
                # the same equations, bit for bit (tests/test_compiled_ode45.py).
                result = ode45_two_link(constants, [0.0, PAPER_T_FINAL], [*PAPER_Q0, *PAPER_V0], rtol=rtol,
                                        atol=atol, equations=equations)
                q, v = result.y[:, :2], result.y[:, 2:]
                values = published_numbers(p, q, v)
                row: dict[str, Any] = {"reading": reading, "equations": equations, "rtol": rtol, "atol": atol,
                       "samples": int(result.t.size), "nsteps": result.stats.nsteps,
                       "nfailed": result.stats.nfailed, "nfevals": result.stats.nfevals,
                       "success": result.stats.success, "values": values}
                row.update(score(values, row["samples"]))
                rows.append(row)
    return summarise(rows, variants_note)


def summarise(rows: list[dict[str, Any]], variants_note: dict[str, float] | None = None) -> dict[str, Any]:
    """The verdict of a search table: the first reproducing row (``found``) and the closest."""
    found = next((r for r in rows if r["reproduces"]), None)
    pool = [r for r in rows if r["samples_match"]] or rows
    closest = min(pool, key=lambda r: r["worst_miss_printed_units"])
    return {"rows": rows, "found": found, "closest": closest, "reproducing": [i for i, r in enumerate(rows)
                                                                            if r["reproduces"]],
            "printed_minus_derived_max_accel": variants_note or {}}


def describe_setting(row: dict[str, Any]) -> str:
    """One search row's setting in words: ode45's RelTol and AbsTol, the arm's reading, the equations."""
    defaults = (row["rtol"], row["atol"]) == MATLAB_DEFAULTS
    return (f"ode45 with RelTol = {row['rtol']:.0e}, AbsTol = {row['atol']:.0e}"
            + (" (MATLAB's defaults)" if defaults else "")
            + f" on the {inertia_label(row['reading'])} arm, equations {row['equations']}")


def headline(summary: dict[str, Any]) -> str:
    """The search's conclusion in one sentence, for the report's opening."""
    found, closest = summary["found"], summary["closest"]
    if found is not None:
        return (f"the paper's numbers are {describe_setting(found)}: that run gives all "
                f"{len(found['misses_printed_units'])} of its solver-dependent numbers to the printed digits")
    return (f"no ode45 setting of the {len(summary['rows'])} searched reproduces the paper's numbers; the closest is "
            f"{describe_setting(closest)}")


def reproducing_settings(summary: dict[str, Any]) -> dict[tuple[str, float, float], list[str]]:
    """The reproducing rows of the search grouped by setting (reading, RelTol, AbsTol), in
    search order: each setting's equation forms that reproduce."""
    groups: dict[tuple[str, float, float], list[str]] = {}
    for i in summary["reproducing"]:
        r = summary["rows"][i]
        groups.setdefault((r["reading"], r["rtol"], r["atol"]), []).append(r["equations"])
    return groups


def _how_many(summary: dict[str, Any]) -> str:
    """How many settings reproduce, saying plainly when two rows are one setting computed
    in the two floating-point forms of the equations (derived and printed)."""
    groups = reproducing_settings(summary)
    found = summary["found"]
    forms = groups[(found["reading"], found["rtol"], found["atol"])]
    diff = summary.get("printed_minus_derived_max_accel", {}).get(found["reading"])
    both = ("" if len(forms) < 2 else
            " It reproduces in both forms of the equations searched, as derived and as printed (eqs. 14-15): "
            "erratum 2's stray factor is the paper's m2 = 1 kg, so they are the same equations in exact arithmetic "
            "computed by different floating-point operations, "
            + ("whose results differ by rounding only"
               + ("" if diff is None else f" (accelerations within {diff:.1e} rad/s^2)"))
            + (f"; the search's {len(summary['reproducing'])} reproducing rows are this one setting."
               if len(groups) == 1 else f"; {len(forms)} of the search's reproducing rows are this setting."))
    if len(groups) == 1:
        return "it is the only setting that does" + "." + both
    others = "; ".join(f"{reading}, RelTol {rtol:.0e}, AbsTol {atol:.0e}" for reading, rtol, atol in list(groups)[1:])
    return f"it is the first of {len(groups)} settings that do (the others: {others})." + both


def verdict(summary: dict[str, Any]) -> str:
    """The search's conclusion, written from its numbers."""
    found, closest = summary["found"], summary["closest"]
    n = len(summary["rows"])
    if found is not None:
        return (f"Of {n} settings searched, {describe_setting(found)} reproduces all "
                f"{len(found['misses_printed_units'])} published solver-dependent numbers to the printed digits "
                f"(worst miss {found['worst_miss_printed_units']:.2f} of a unit in the 4th decimal, "
                f"{found['worst_quantity']}) with the paper's {PAPER_SAMPLES} samples (= 1 + 4 x {found['nsteps']} "
                f"steps); " + _how_many(summary))
    return (f"**No setting of the {n} searched reproduces the paper's numbers.** The closest is "
            f"{describe_setting(closest)}: {closest['samples']} samples (the paper has {PAPER_SAMPLES}), worst "
            f"miss {closest['worst_miss_printed_units']:.3g} units of the 4th decimal ({closest['worst_quantity']}).")


def arm_or_solver(name: str, paper: float, accurate: float, reached_s: float, parted_s: float | None) -> str:
    """Whether a published number is the arm's or the solver's, and why.

    The paper's run follows the arm's motion until it parts from the accurate solution
    (``parted_s``, by :data:`~.runs.DEPARTURE` rad); after that it is another motion,
    made by the solver's errors, which chaos has grown.  So a number the run reaches
    (``reached_s``) after it parted is an artefact of the solver settings, however close
    to the arm's it looks; one reached before is the arm's, up to the solver's error
    and the sampling there (the accurate solution gives the arm's value).
    """
    unit = UNITS[name]
    diff = f"{paper - accurate:+.4f} {unit} from the accurate solution's {accurate:.4f} {unit}"
    if parted_s is not None and reached_s >= parted_s:
        return (f"artefact of the solver settings: the paper's run has it at t = {reached_s:.2f} s, after it "
                f"parted from the accurate solution (t = {parted_s:.2f} s); {diff}")
    when = f"reached at t = {reached_s:.2f} s, before the runs part"
    if abs(accurate - paper) <= PRINTED_DIGITS:
        return f"property of the arm: {when}, and the accurate solution gives the printed digits"
    return f"property of the arm: {when}; {diff} (the last digits are the solver's and the sampling's)"


def paper_solver_run(row: dict[str, Any]) -> Run:
    """The setting of ``row`` run through the library (Pinocchio's ABA in ode45)."""
    arm = paper_arm(row["reading"])
    trajectory = simulate(arm, PAPER_Q0, PAPER_V0, PAPER_T_FINAL, method=MATLAB_ODE45,
                          rtol=row["rtol"], atol=row["atol"], backend="scipy")  # Pinocchio, not the closed form
    label = f"ode45 RelTol {row['rtol']:.0e}, AbsTol {row['atol']:.0e}, {inertia_label(row['reading'])}"
    # The accurate solution at the paper-solver's own output times, for the departure.
    reference = simulate(arm, PAPER_Q0, PAPER_V0, PAPER_T_FINAL, t_eval=trajectory.t)
    return Run(name="paper-solver", label=label, arm=arm, trajectory=trajectory, reading=row["reading"],
               kind="matlab", reference=reference)


def comparison(ctx: Context, row: dict[str, Any], run: Run) -> dict[str, Any]:
    """The paper-solver run against the accurate solution of the same arm."""
    accurate_run = ctx.run(f"free-{row['reading']}")
    p = run.parameters
    tr = run.trajectory
    accurate = run.reference
    assert accurate is not None  # paper_solver_run sets it
    fine = accurate_run.fine if accurate_run.fine is not None else accurate_run.trajectory
    library_values = published_numbers(p, tr.q, tr.v)
    reached = published_times(p, tr.t, tr.q, tr.v)
    parted = departure_time(tr, accurate)
    accurate_values = published_numbers(p, fine.q, fine.v)
    accurate_values["q1(10 s)"], accurate_values["q2(10 s)"] = (float(x) for x in accurate.q[-1])
    paper = paper_numbers()
    e, accurate_e = np.asarray(tr.energy.total), np.asarray(accurate.energy.total)
    kinetic, gravity = np.asarray(tr.energy.kinetic), np.asarray(tr.energy.gravity)
    i_t = int(np.argmax(kinetic))
    run_inconsistency = float(kinetic.max() - (e[0] - gravity.min()))
    paper_inconsistency = paper_energy_inconsistency()
    printed_t = printed_kinetic_energy(p, tr.q, tr.v)
    statements = {name: {"paper": paper[name], "paper_solver": library_values[name],
                         "accurate": accurate_values[name], "reached_s": reached[name],
                         "verdict": arm_or_solver(name, paper[name], accurate_values[name], reached[name], parted)}
                  for name in paper}
    return {
        "library_values": library_values,
        "library_score": score(library_values, len(tr)),
        "accurate_values": accurate_values,
        "accurate_solver": {"method": accurate.metadata.method, "rtol": accurate.metadata.rtol,
                            "atol": accurate.metadata.atol},
        "departure_s": parted,
        "final_angle_error_rad": [float(x) for x in tr.q[-1] - accurate.q[-1]],
        "energy": {"E0_J": float(e[0]), "min_J": float(e.min()), "max_J": float(e.max()),
                   "final_J": float(e[-1]), "max_drift_J": float(np.max(np.abs(e - e[0]))),
                   "accurate_max_drift_J": float(np.max(np.abs(accurate_e - accurate_e[0])))},
        "inconsistency": {"paper_J": paper_inconsistency, "run_J": run_inconsistency,
                          "t_max_T_s": float(tr.t[i_t]), "E_at_max_T_J": float(e[i_t]),
                          "same_sample_for_max_T_and_min_V": bool(i_t == int(np.argmin(gravity))),
                          # Three numbers rounded to 4 decimals: their combination is good to 1.5 units.
                          "explained": bool(abs(run_inconsistency - paper_inconsistency) <= 3 * PRINTED_DIGITS)},
        "printed_kinetic_max_J": float(np.max(printed_t)),
        "statements": statements,
        "nsteps": int(round((len(tr) - 1) / 4)),
        "message": tr.message,
    }


def section(ctx: Context) -> SectionResult:
    """Search the paper's solver settings; run the one found; say what it explains."""
    summary = search()
    row = summary["found"] or summary["closest"]
    run = paper_solver_run(row)
    ctx.runs.append(run)
    setting = {k: row[k] for k in ("reading", "equations", "rtol", "atol")} | {"reproduces": row["reproduces"]}
    data = {**summary, "setting": setting, "comparison": comparison(ctx, row, run),
            "settings_searched": len(summary["rows"]), "rtols": list(RTOLS), "atols": list(ATOLS),
            "rounding_sensitivity": rounding_sensitivity(summary["rows"])}
    return SectionResult(_markdown(data), data, [])


def kinetic_energy_finding(printed_max: float, derived_max: float, paper_max: float) -> str:
    """Which kinetic energy the paper's code used, from the run's max T by the printed
    formula (eq. 6), by the derived one, and the paper's [J]."""
    printed_fits = abs(printed_max - paper_max) <= PRINTED_DIGITS
    derived_fits = abs(derived_max - paper_max) <= PRINTED_DIGITS
    text = (f"**The kinetic energy as printed** (eq. 6, m lc for m lc^2) would give max T = {printed_max:.4f} J on "
            f"this run, {'as' if printed_fits else 'not'} the paper's {paper_max:.4f} J: ")
    if derived_fits and not printed_fits:
        return text + "the paper's code used the correct kinetic energy; erratum 1 is in the typesetting only."
    if printed_fits and not derived_fits:
        return text + "the paper's code used the printed (wrong) kinetic energy."
    return text + "the energy formula the paper's code used cannot be told from this."


def rounding_sensitivity(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Settings at which the two floating-point forms of one set of equations (derived and
    printed, equal in exact arithmetic when m2 = 1) took different numbers of steps."""
    pairs: dict[tuple[str, float, float], dict[str, int]] = {}
    for r in rows:
        pairs.setdefault((r["reading"], r["rtol"], r["atol"]), {})[r["equations"]] = r["samples"]
    compared = {k: v for k, v in pairs.items() if len(v) == 2}
    differ = [(k, v) for k, v in compared.items() if v["derived"] != v["printed"]]
    return {"compared": len(compared), "differ": len(differ),
            "examples": [{"reading": k[0], "rtol": k[1], "atol": k[2], **v} for k, v in differ[:3]]}


def _rounding_lines(data: dict[str, Any]) -> list[str]:
    diffs = data["printed_minus_derived_max_accel"]
    if not diffs:
        return []
    sens = data["rounding_sensitivity"]
    exact = all(d == 0.0 for d in diffs.values())
    text = ("The printed equations (14)-(15) equal the derived ones in exact arithmetic at the paper's m2 = 1 "
            "(erratum 2's stray m2 multiplies by 1); "
            + ("they also agree to the bit, so they were searched once." if exact else
               f"computed as printed they differ by rounding only (at most {max(diffs.values()):.1e} rad/s^2 over a "
               "grid of states), and were searched as a second floating-point form of the same equations."))
    if sens["compared"]:
        text += (f" The two forms took different numbers of steps at {sens['differ']} of {sens['compared']} settings"
                 + ("" if not sens["examples"] else " (for example " + "; ".join(
                     f"{e['reading']} at RelTol {e['rtol']:.0e}, AbsTol {e['atol']:.0e}: {e['derived']} against "
                     f"{e['printed']} samples" for e in sens["examples"][:2]) + ")")
                 + ": a chaotic run at a loose tolerance can turn on a step accepted by a hair's breadth, so the "
                 "last bit of the arithmetic matters there, as it would between two MATLAB versions.")
    return [text, ""]


def _markdown(data: dict[str, Any]) -> str:
    found = data["found"]
    row = found or data["closest"]
    cmp = data["comparison"]
    paper = paper_numbers()
    title = "The paper's solver, found" if found else "The paper's solver: not found"
    lines = [f"## {title}", "", verdict(data), ""]
    lines += [f"Reproduced by `twolink simulate paper:{row['reading']} --method {MATLAB_ODE45} "
              f"--rtol {row['rtol']:.0e} --atol {row['atol']:.0e} --out run.npz` ({cmp['message']}).", "",
              "| published number | paper | this setting, closed form | this setting, Pinocchio | "
              "accurate solution | the paper's statement is |", "| --- | --- | --- | --- | --- | --- |",
              f"| samples | {PAPER_SAMPLES} | {row['samples']} | {row['samples']} | - | "
              f"{'ode45 output, 1 + 4 x steps' if row['samples'] == PAPER_SAMPLES else 'not this setting'} |"]
    for name, st in cmp["statements"].items():
        lines.append(f"| {name} | {paper[name]:.4f} | {row['values'][name]:.4f} | {st['paper_solver']:.4f} | "
                     f"{st['accurate']:.4f} | {st['verdict']} |")
    lib = cmp["library_score"]
    lib_verdict = "it reproduces the paper" if lib["reproduces"] else "it does not reproduce the paper"
    lines += ["", f"Run through the library (Pinocchio's ABA inside the same ode45) the setting gives worst miss "
              f"{lib['worst_miss_printed_units']:.2f} printed units ({lib_verdict}); "
              f"the closed form of the search, {row['worst_miss_printed_units']:.2f}. The accurate solution is "
              f"{cmp['accurate_solver']['method']} at rtol {cmp['accurate_solver']['rtol']:g}, atol "
              f"{cmp['accurate_solver']['atol']:g}, its ranges read from samples every 0.5 ms.", ""]
    dep = cmp["departure_s"]
    err = cmp["final_angle_error_rad"]
    en = cmp["energy"]
    inc = cmp["inconsistency"]
    lines += ["### What the setting explains", "",
              f"- **The final angles.** The paper's run parts from the accurate solution by {DEPARTURE} rad at "
              + ("no time within 10 s" if dep is None else f"t = {dep:.2f} s")
              + f"; at 10 s its angles are off by ({err[0]:+.4f}, {err[1]:+.4f}) rad. The accurate final angles are "
              f"({cmp['accurate_values']['q1(10 s)']:.4f}, {cmp['accurate_values']['q2(10 s)']:.4f}) rad.",
              f"- **The 'constant' total energy.** The paper's run starts at E(0) = {en['E0_J']:.4f} J and wanders "
              f"between {en['min_J']:.4f} and {en['max_J']:.4f} J (largest drift {en['max_drift_J']:.4f} J, "
              f"{en['final_J']:.4f} J at 10 s); the accurate solution keeps E within "
              f"{en['accurate_max_drift_J']:.1e} J.",
              f"- **The {inc['paper_J']:.4f} J inconsistency of the paper's energies** (max T - (E - min V) = "
              f"{energy_inconsistency_text()}). In this run max T - (E(0) - min V) = {inc['run_J']:.4f} J"
              + (f"; max T and min V fall on the same sample, t = {inc['t_max_T_s']:.3f} s, where E = "
                 f"{inc['E_at_max_T_J']:.4f} J" if inc["same_sample_for_max_T_and_min_V"] else "")
              + (": the inconsistency is the solver's energy drift." if inc["explained"]
                 else ": the drift of this run does not explain it."),
              "- " + kinetic_energy_finding(cmp["printed_kinetic_max_J"], row["values"]["max T"], paper["max T"]),
              ""]
    lines += _rounding_lines(data)
    lines += ["### The search", "",
              f"{data['settings_searched']} runs: every inertia reading x RelTol in "
              f"{{{', '.join(f'{r:.0e}' for r in data['rtols'])}}} x AbsTol in "
              f"{{{', '.join(f'{a:.0e}' for a in data['atols'])}}}, MATLAB's defaults first; ode45 as "
              "`twolink_pin.simulation.matlab.ode45` (Refine 4, MaxStep 1 s, initial step from the initial slope). "
              "Misses are in units of the paper's 4th decimal; a number reproduces when it is within half a unit.", "",
              "<details><summary>The whole table</summary>", "",
              "| reading | equations | RelTol | AbsTol | samples | steps | failed | worst miss [units] | worst at | "
              "reproduces |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in data["rows"]:
        lines.append(f"| {r['reading']} | {r['equations']} | {r['rtol']:.0e} | {r['atol']:.0e} | {r['samples']} | "
                     f"{r['nsteps']} | {r['nfailed']} | {r['worst_miss_printed_units']:.4g} | {r['worst_quantity']} | "
                     f"{'yes' if r['reproduces'] else 'no'} |")
    lines += ["", "</details>", ""]
    return "\n".join(lines)
