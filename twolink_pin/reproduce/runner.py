"""``twolink reproduce``'s runner: :func:`reproduce` runs each section of :data:`SECTIONS`
and writes ``report.md``, ``report.json`` and every figure into one folder.  A section is
``section(ctx: Context) -> (markdown, data, files)``; it asks the :class:`Context` for
its inputs by name (``ctx.free_runs()``, ``ctx.spring_runs()``, ``ctx.chosen_reading``,
``ctx.result("forensics")``, ...), each made once when first asked for, so the order of
:data:`SECTIONS` is the report's order only.
"""

from __future__ import annotations

import contextlib
import os
import platform
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._atomic import all_or_none, check_writable
from ..errors import OutputPathError
from ..model.parameters import InertiaReading
from . import chaos, errata, figures, forensics, future_work, optimal_motions, report, spring_analysis
from .forensics import headline as forensics_headline
from .runs import Context, Run, Section, SectionResult

#: The sections in report order: (key in report.json, function).  Add to this list (or
#: pass ``sections=``) to plug in another section.
SECTIONS: list[tuple[str, Section]] = [
    ("forensics", forensics.section),
    ("paper_table", report.section),
    ("figures", figures.section),
    ("chaos", chaos.section),
    ("errata", errata.section),
    ("future_work", future_work.section),
    ("spring_analysis", spring_analysis.section),
    ("optimal_motions", optimal_motions.section),
]

DEFAULT_OUT = "reproduce-output"


@dataclass(frozen=True)
class Reproduction:
    """What :func:`reproduce` made.

    Attributes:
        out_dir: The folder written.
        files: Every file written (figures, report.md, report.json).
        context: The shared context (runs, chosen reading, section data).
        seconds: Wall time of the whole reproduction [s].
    """

    out_dir: Path
    files: list[Path]
    context: Context
    seconds: float

    @property
    def chosen_reading(self) -> InertiaReading | None:
        """The inertia reading that reproduces the paper, or ``None`` when none does."""
        return self.context.chosen_reading


def reproduce(
    out_dir: str | os.PathLike = DEFAULT_OUT,
    *,
    sections: list[tuple[str, Section]] | None = None,
    progress: Any = None,
) -> Reproduction:
    """Redo the paper's Section 5 run and write the report into ``out_dir`` (created).

    Args:
        out_dir: Output folder.
        sections: ``(key, section)`` pairs to run instead of :data:`SECTIONS`.
        progress: Optional callable ``progress(message: str)`` told of each step.

    Every file is written, or (on an error, a full disk, Ctrl-C) none: the old files
    are kept and a folder made for the run is removed.

    Raises:
        OutputPathError: the folder cannot be created, or a file cannot be written.
    """
    start = time.perf_counter()
    out = Path(out_dir)
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():  # make the folder asked for, never a chain of folders above it
        raise OutputPathError(f"{out}: cannot create the output folder (its parent {parent} is not a folder)",
                              path=str(out))
    created = not out.exists()
    try:
        out.mkdir(exist_ok=True)
    except OSError as err:
        raise OutputPathError(f"{out}: cannot create the output folder ({err.strerror or err})", path=str(out)) from err
    try:
        check_writable(out / "report.md")  # a read-only folder is refused before the runs
        with all_or_none():  # a full disk on the last figure leaves none of the files, old ones kept
            return _reproduce(out, sections, progress, start)
    except BaseException:
        if created:
            with contextlib.suppress(OSError):
                out.rmdir()  # the folder made for this run, left empty by all_or_none
        raise


def _reproduce(out: Path, sections: list[tuple[str, Section]] | None, progress: Any, start: float) -> Reproduction:
    tell = progress or (lambda message: None)
    order = sections if sections is not None else SECTIONS
    ctx = Context(out_dir=out, sections=dict(order))
    tell("simulating the paper's run under each inertia reading")
    ctx.free_runs()
    results: list[tuple[str, SectionResult]] = []
    timings: dict[str, float] = {}
    for key, _ in order:
        tell(f"section {key}")
        t0 = time.perf_counter()
        results.append((key, ctx.section_result(key)))
        timings[key] = time.perf_counter() - t0  # a section run on demand by an earlier one counts there
    seconds = time.perf_counter() - start
    meta = {
        "command": "twolink reproduce",
        "seconds": seconds,
        "section_seconds": timings,
        "chosen_reading": ctx.chosen_reading,
        "runs": [{"name": r.name, "label": r.label, "reading": r.reading, "kind": r.kind,
                  "samples": len(r.trajectory), "method": r.trajectory.metadata.method,
                  "rtol": r.trajectory.metadata.rtol, "atol": r.trajectory.metadata.atol} for r in ctx.runs],
        "python": platform.python_version(),
        "versions": _versions(),
    }
    preamble = _preamble(ctx, seconds)
    written = report.write_report(out, "Dynamic modelling of the spring-attached two-link planar manipulator: "
                                  "the paper reproduced, corrected and finished", preamble, results, meta)
    files = [p for _, r in results for p in r.files] + written
    return Reproduction(out_dir=out, files=files, context=ctx, seconds=seconds)


def _preamble(ctx: Context, seconds: float) -> str:
    return ("Denizhan, 'Dynamic Modelling of the Spring Attached Two-Link Planar Manipulator', IJCESEN 9(2), 2023, "
            "Section 5, redone with twolink-pin (Pinocchio's ABA; SciPy's integrators; MATLAB's ode45 "
            "re-implemented step for step; the model, its conventions and the paper's errata: `docs/model.md` of "
            "the twolink-pin repository). " + verdict(ctx.result("forensics"), ctx.chosen_reading)
            + f" Made by `twolink reproduce` <!-- long: minutes --> in {seconds:.1f} s.")


def verdict(forensics: dict[str, Any] | None, chosen: str | None) -> str:
    """The report's headline, from the forensics section's search and the reading chosen."""
    if forensics is not None and forensics["found"] is not None:
        return f"**Result: {forensics_headline(forensics)}** (the first section says how it was found)."
    if chosen:
        return (f"**Result: the {chosen} reading of the inertia reproduces the paper's velocity ranges; the printed "
                "I1 = I2 = 1.0 kg m^2 does not; no ode45 setting searched reproduced its digits.**")
    return "**Result: no reading of the inertia and no ode45 setting searched reproduces the paper's numbers.**"


def _versions() -> dict[str, str]:
    import importlib.metadata as md

    out = {}
    for name in ("twolink-pin", "pin", "numpy", "scipy", "matplotlib", "sympy", "crocoddyl"):
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            out[name] = "not installed"
    return out


__all__ = [
    "DEFAULT_OUT", "SECTIONS", "Context", "Reproduction", "Run", "Section", "SectionResult", "reproduce", "verdict",
]
