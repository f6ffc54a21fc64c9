"""The reproduction table (docs/model.md §4: the paper's value against each inertia
reading, with a verdict), the decision of which reading reproduces the paper, and the
writing of ``report.md`` and ``report.json``.

**Decision criterion.** The only reported quantities that depend on the inertia are the
velocity ranges (the energies are bounded by E(0) whatever the inertia, the angles at
t = 0 are the input).  A reading *reproduces the paper* when the median relative error
of the four ends of the q1' and q2' ranges is at most :data:`DECISION_TOLERANCE` (1 %).
The median, not the worst end, decides because the motion is chaotic: an extreme the
paper's loose-tolerance run reached after its trajectory had left the true one cannot be
matched by any accurate run.  If several readings pass, the smallest median wins.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from .._atomic import write_text
from ..checks import json_compatible
from .paper import (
    PAPER_TABLE,
    PRINTED_DIGITS,
    energy_inconsistency_text,
    paper_energy_inconsistency,
)
from .runs import Context, Run, SectionResult, extremes, inertia_label

DECISION_TOLERANCE = 0.01  # median relative error of the velocity-range ends
AGREE_TOLERANCE = 0.01  # a row "agrees" for a reading when every end is within 1 %

DECIDING_ROWS = ("v1_range", "v2_range")


def measured(run: Run) -> dict[str, tuple[float, ...]]:
    """This project's value of each row of :data:`PAPER_TABLE` for one run."""
    tr = run.trajectory
    ext = extremes(run.fine if run.fine is not None else tr)
    return {
        "energy": (float(np.asarray(tr.energy.total)[0]),),
        "q_initial": tuple(float(x) for x in tr.q[0]),
        "q_final": tuple(float(x) for x in tr.q[-1]),
        "v1_range": (ext["v1_min"], ext["v1_max"]),
        "v2_range": (ext["v2_min"], ext["v2_max"]),
        "kinetic_range": (ext["kinetic_min"], ext["kinetic_max"]),
        "gravity_range": (ext["gravity_min"], ext["gravity_max"]),
    }


def relative_errors(ours: tuple[float, ...], paper: tuple[float, ...]) -> list[float]:
    """|ours - paper| / |paper| per entry (absolute error where the paper's value is 0)."""
    return [abs(a - b) / abs(b) if b != 0 else abs(a - b) for a, b in zip(ours, paper)]


def reading_verdict(ours: tuple[float, ...], paper: tuple[float, ...]) -> str:
    """How one reading's value of a row compares with the paper's: to the printed digits, within 1 %, or off."""
    if all(abs(a - b) <= PRINTED_DIGITS for a, b in zip(ours, paper)):
        return "agrees to the printed digits"
    errors = relative_errors(ours, paper)
    worst = max(errors)
    if worst <= AGREE_TOLERANCE:
        return f"agrees within {100 * worst:.2g} %"
    return f"differs (worst end {100 * worst:.3g} % off)"


def table(ctx: Context) -> dict[str, Any]:
    """The table as data: rows, per-reading values, errors, verdicts; and the decision."""
    runs = ctx.free_runs()
    values = {run.reading: measured(run) for run in runs}
    rows = []
    for key, quantity, unit, paper in PAPER_TABLE:
        per: dict[str, dict[str, Any]] = {}
        for reading, vals in values.items():
            per[reading] = {"value": list(vals[key]), "relative_error": relative_errors(vals[key], paper),
                            "verdict": reading_verdict(vals[key], paper)}
        agreeing = [r for r, d in per.items() if max(d["relative_error"]) <= AGREE_TOLERANCE
                    or d["verdict"].startswith("agrees to")]
        if key == "q_final" and not agreeing:
            verdict = ("no reading with an accurate solver: the paper's angles are its solver's, "
                       "see 'The paper's solver'")
        elif len(agreeing) == len(per):
            verdict = "every reading agrees (does not depend on the inertia)"
        elif agreeing:
            verdict = "agrees: " + ", ".join(agreeing)
        else:
            best = min(per, key=lambda r: float(np.median(per[r]["relative_error"])))
            verdict = f"no reading within 1 % at every end; closest {best}"
        rows.append({"key": key, "quantity": quantity, "unit": unit, "paper": list(paper),
                     "readings": per, "verdict": verdict})
    medians = {}
    for reading, vals in values.items():
        errs = []
        for key in DECIDING_ROWS:
            paper = next(p for k, _, _, p in PAPER_TABLE if k == key)
            errs += relative_errors(vals[key], paper)
        medians[reading] = float(np.median(errs))
    passing = sorted((m, r) for r, m in medians.items() if m <= DECISION_TOLERANCE)
    by_ranges = passing[0][1] if passing else None
    setting = ctx.paper_setting
    by_solver = setting["reading"] if setting is not None and setting["reproduces"] else None
    chosen = by_solver or by_ranges
    drifts = {run.reading: run.trajectory.energy_drift() for run in runs}
    return {
        "rows": rows,
        "criterion": (f"median relative error of the four ends of the q1' and q2' ranges <= "
                      f"{100 * DECISION_TOLERANCE:g} %; smallest median wins"),
        "median_velocity_error": medians,
        "reading_by_velocity_ranges": by_ranges,
        "reading_by_paper_solver": by_solver,
        "chosen_reading": chosen,
        "energy_drift": drifts,
        "paper_energy_inconsistency_J": paper_energy_inconsistency(),
    }


def _fmt(values: list[float], key: str) -> str:
    joiner = ", " if key.startswith("q_") else " .. "
    return joiner.join(f"{v:.4f}" for v in values)


def section(ctx: Context) -> SectionResult:
    """The table of docs/model.md §4, the energy drift, and the reading that reproduces the paper."""
    data = table(ctx)
    readings = [r.reading for r in ctx.free_runs()]
    lines = ["## The paper's numbers against this project's", "",
             "The paper's Section 5 run (q = (pi/3, pi/4), q' = 0, no springs, 10 s) under each reading of its "
             "inertia; solver DOP853, rtol 1e-10, atol 1e-12; ranges from samples every 0.5 ms.", "",
             "| quantity | unit | paper | " + " | ".join(readings) + " | verdict |",
             "| --- | --- | --- | " + " | ".join("---" for _ in readings) + " | --- |"]
    for row in data["rows"]:
        cells = []
        for r in readings:
            d = row["readings"][r]
            cells.append(f"{_fmt(d['value'], row['key'])} ({d['verdict']})")
        lines.append(f"| {row['quantity']} | {row['unit']} | {_fmt(row['paper'], row['key'])} | "
                     + " | ".join(cells) + f" | {row['verdict']} |")
    lines += ["", "Total-energy drift of each run, max_t |E(t) - E(0)| / max(|E(0)|, max T): "
              + ", ".join(f"{r} {d:.2e}" for r, d in data["energy_drift"].items()) + ".", ""]
    p = ctx.free_runs()[0].parameters
    v_floor = -(p.m1 * p.lc1 + p.m2 * (p.l1 + p.lc2)) * p.g  # [J], both links hanging down
    energy_worst = max(max(d["relative_error"]) for row in data["rows"]
                       if row["key"] in ("kinetic_range", "gravity_range") for d in row["readings"].values())
    lines.append(f"The energy ranges do not decide: whatever the inertia, T <= E(0) - min V and V >= {v_floor:.4g} J "
                 f"(both links hanging straight down), so every reading lands within {100 * energy_worst:.2g} % of "
                 "the paper's.")
    lines.append("")
    lines.append(f"**Criterion.** {data['criterion']}. Median errors: "
                 + ", ".join(f"{r} {100 * m:.3g} %" for r, m in data["median_velocity_error"].items()) + ".")
    lines += decision_lines(data)
    chosen = data["chosen_reading"]
    if chosen is not None:
        run = ctx.run(f"free-{chosen}")
        ext = extremes(run.fine if run.fine is not None else run.trajectory)
        data["extreme_times_s"] = {k: ext[k] for k in ("v1_min_t", "v1_max_t", "v2_min_t", "v2_max_t")}
        lines += ["", f"Where the accurate {chosen} run reaches its velocity extremes:", ""]
        paper = {k: p for k, _, _, p in PAPER_TABLE}
        lines += ["| end | paper [rad/s] | accurate [rad/s] | error | reached at t [s] |",
                  "| --- | --- | --- | --- | --- |"]
        for key, idx, name in (("v1_range", 0, "v1_min"), ("v1_range", 1, "v1_max"),
                               ("v2_range", 0, "v2_min"), ("v2_range", 1, "v2_max")):
            ours, theirs = ext[name], paper[key][idx]
            lines.append(f"| {name.replace('v', 'q').replace('_', chr(39) + ' ')} | {theirs:.4f} | {ours:.4f} | "
                         f"{100 * abs(ours - theirs) / abs(theirs):.2g} % | {ext[name + '_t']:.3f} |")
    lines += ["", f"The paper's own numbers are not energy-consistent: with E constant, max T = E - min V at "
              f"every sampling, but {energy_inconsistency_text()} = {data['paper_energy_inconsistency_J']:.4f} J, "
              "so its total energy was not constant to the printed digits (see 'What the setting explains')."]
    return SectionResult("\n".join(lines) + "\n", data, [])


def decision_lines(data: dict[str, Any]) -> list[str]:
    """Which reading reproduces the paper, and by which evidence, from the table's data."""
    chosen, by_ranges, by_solver = data["chosen_reading"], data["reading_by_velocity_ranges"], \
        data["reading_by_paper_solver"]
    if chosen is None:
        return ["", "**No inertia reading reproduces the paper: neither its solver setting nor its velocity "
                "ranges were matched.**"]
    label = inertia_label(chosen)
    if by_solver is not None:
        text = (f"**The {chosen} reading reproduces the paper: {label}, not the printed I = 1.0 kg m^2.** "
                "With the paper's solver setting it gives every published number to the printed digits "
                "('The paper's solver')")
        if by_ranges == by_solver:
            text += "; the accurate solution alone points the same way, by the velocity ranges."
        elif by_ranges is None:
            text += "; the accurate velocity ranges alone do not pass the criterion above."
        else:
            text += f"; the accurate velocity ranges alone would have chosen the {by_ranges} reading."
        return ["", text]
    return ["", f"**The {chosen} reading reproduces the paper: {label}, not the printed I = 1.0 kg m^2.** Decided "
            "by the velocity ranges of the accurate solution; no solver setting reproduced the paper's digits."]


def write_report(out_dir: Path, title: str, preamble: str, results: list[tuple[str, SectionResult]],
                 meta: dict[str, Any]) -> list[Path]:
    """Write ``report.md`` (preamble then each section) and ``report.json``; returns both paths."""
    md = [f"# {title}", "", preamble, ""]
    for _, r in results:
        md.append(r.markdown)
    files = sorted({Path(p).name for _, r in results for p in r.files} | {"report.md", "report.json"})
    doc = {"meta": meta, "sections": {key: r.data for key, r in results}, "files": files}
    md_path = write_text(out_dir / "report.md", "\n".join(md))
    json_path = write_text(out_dir / "report.json", json.dumps(json_compatible(doc), indent=2, allow_nan=False) + "\n")
    return [md_path, json_path]
