"""The runs that ``twolink reproduce`` makes, and the context its sections share.

A *section* of the report is a function ``section(ctx: Context) -> SectionResult``.
Every section sees the same :class:`Context`: the output folder, the list of
:class:`Run` (name, arm, trajectory) made so far, the inertia reading chosen from the
numbers, and the JSON data of the sections that ran before it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..errors import ParameterError
from ..model.arm import Arm
from ..model.parameters import INERTIA_READINGS, InertiaReading, TwoLinkParameters
from ..simulation.motion import simulate
from ..simulation.trajectory import Trajectory
from ..urdf_io.loading import load_arm
from .paper import PAPER_SAMPLES

PAPER_Q0 = (math.pi / 3.0, math.pi / 4.0)  # [rad]
PAPER_V0 = (0.0, 0.0)  # [rad/s]
PAPER_T_FINAL = 10.0  # [s]
#: Samples of the finely sampled copy of each free run (every 0.5 ms), from which the
#: extremes of the table are read: 921 samples miss a peak by up to 1 %.
FINE_SAMPLES = 20001
DEPARTURE = 0.1  # [rad]: two runs of one motion have parted when an angle differs by this much


@dataclass(frozen=True)
class Run:
    """One simulated motion of the report.

    Attributes:
        name: File-name-safe identifier, e.g. ``"free-slender-rod"``.
        label: Human-readable legend text.
        arm: The arm simulated.
        trajectory: The run with the paper's 921 samples over 10 s.
        reading: The inertia reading of the arm (one of :data:`INERTIA_READINGS`).
        kind: ``"free"`` (the paper's run, accurately), ``"matlab"`` (the paper's run with
            the paper's solver, ode45 at the settings found) or ``"springs"`` (the
            future-work runs).
        fine: The same run sampled every 0.5 ms (free runs only), for extremes.
        reference: The accurate solution of the same motion at this run's own sample
            times (the paper-solver run only), for comparing the two.
    """

    name: str
    label: str
    arm: Arm
    trajectory: Trajectory
    reading: InertiaReading
    kind: str
    fine: Trajectory | None = None
    reference: Trajectory | None = None

    @property
    def parameters(self) -> TwoLinkParameters:
        """The :class:`TwoLinkParameters` of the run's arm (every arm of the report is built from them)."""
        p = self.arm.parameters
        if p is None:
            raise ParameterError(f"run {self.name!r}: its arm ({self.arm.source}) was not built from "
                                 "TwoLinkParameters", name="run", value=self.name)
        return p


class SectionResult(NamedTuple):
    """What a section hands back: its Markdown, its JSON-able data and the files it wrote.

    A plain ``(markdown, data, files)`` tuple works as well.
    """

    markdown: str
    data: dict[str, Any]
    files: list[Path]


Section = Callable[["Context"], SectionResult]


@dataclass
class Context:
    """State shared by the sections of one ``twolink reproduce``.

    Attributes:
        out_dir: Folder every file is written into.
        runs: Every :class:`Run` made, free runs first.
        chosen_reading: The inertia reading that reproduces the paper (set by the
            table section from the numbers), or ``None`` when none does.
        results: JSON data of the sections that have run, by section key.
        paper_setting: The ode45 setting that reproduces the paper (reading, equations,
            rtol, atol, reproduces), or the closest one (``reproduces`` False); set by
            the forensics section, ``None`` before it runs.
    """

    out_dir: Path
    runs: list[Run] = field(default_factory=list)
    chosen_reading: InertiaReading | None = None
    paper_setting: dict[str, Any] | None = None
    results: dict[str, dict[str, Any]] = field(default_factory=dict)

    def run(self, name: str) -> Run:
        """The run called ``name``."""
        for r in self.runs:
            if r.name == name:
                return r
        raise ParameterError(f"no run {name!r}; runs are {', '.join(r.name for r in self.runs)}", name="run",
                             value=name)

    def paper_solver_run(self) -> Run | None:
        """The paper's run with the paper's solver (added by the forensics section)."""
        return next((r for r in self.runs if r.kind == "matlab"), None)

    def free_runs(self) -> list[Run]:
        """The paper's run, one per inertia reading, in :data:`INERTIA_READINGS` order."""
        return [r for r in self.runs if r.kind == "free"]

    @property
    def reading_for_extensions(self) -> InertiaReading:
        """The reading used by later runs: the chosen one, or the printed one when none is."""
        return self.chosen_reading or "printed"


def paper_arm(reading: InertiaReading, **overrides: Any) -> Arm:
    """The paper's Section 5 arm under an inertia reading (springs/damping overrides allowed)."""
    return load_arm(TwoLinkParameters.paper(reading), **overrides)


def paper_run(arm: Arm, **options: Any) -> Trajectory:
    """The paper's run on ``arm``: q(0) = (pi/3, pi/4), q'(0) = 0, 10 s, 921 samples."""
    options.setdefault("samples", PAPER_SAMPLES)
    return simulate(arm, PAPER_Q0, PAPER_V0, PAPER_T_FINAL, **options)


def inertia_label(reading: InertiaReading) -> str:
    """The reading with the inertia it gives, e.g. ``"printed (I1 = I2 = 1 kg m^2)"``."""
    p = TwoLinkParameters.paper(reading)
    return f"{reading} (I1 = I2 = {p.I1:.4g} kg m^2)"


def free_runs() -> list[Run]:
    """The paper's free run under each inertia reading (default solver: DOP853, rtol 1e-10)."""
    out = []
    for reading in INERTIA_READINGS:
        arm = paper_arm(reading)
        out.append(Run(
            name=f"free-{reading}",
            label=f"free arm, {inertia_label(reading)}",
            arm=arm,
            trajectory=paper_run(arm),
            reading=reading,
            kind="free",
            fine=paper_run(arm, samples=FINE_SAMPLES),
        ))
    return out


def extremes(trajectory: Trajectory) -> dict[str, float]:
    """Ranges of the quantities the paper reports, and when each extreme occurs [s]."""
    t = trajectory.t
    out: dict[str, float] = {}
    for i in range(2):
        v = trajectory.v[:, i]
        out[f"v{i + 1}_min"], out[f"v{i + 1}_min_t"] = float(v.min()), float(t[v.argmin()])
        out[f"v{i + 1}_max"], out[f"v{i + 1}_max_t"] = float(v.max()), float(t[v.argmax()])
    e = trajectory.energy
    out["kinetic_min"], out["kinetic_max"] = float(np.min(e.kinetic)), float(np.max(e.kinetic))
    out["gravity_min"], out["gravity_max"] = float(np.min(e.gravity)), float(np.max(e.gravity))
    return out


def departure_time(a: Trajectory, b: Trajectory, distance: float = DEPARTURE) -> float | None:
    """First sample time at which the angles of ``a`` and ``b`` (same times) differ by
    more than ``distance`` rad [s]; ``None`` if they never do."""
    gap = np.max(np.abs(a.q - b.q), axis=1)
    parted = np.flatnonzero(gap > distance)
    return float(a.t[parted[0]]) if parted.size else None
