"""The runs that ``twolink reproduce`` makes, and the context its sections read them from.

A *section* of the report is a function ``section(ctx: Context) -> SectionResult``.
A section names each of its inputs by asking the :class:`Context` for it -- the free runs,
the spring-attached runs, the paper-solver run, the inertia reading chosen, another
section's data -- and each is made once, when first asked for, whatever the order the
sections run in; so one section runs alone on ``Context(out_dir)`` (the sections it reads
are then absent unless given in ``sections``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..errors import ParameterError
from ..model.arm import Arm
from ..model.parameters import INERTIA_READINGS, InertiaReading, Spring, TwoLinkParameters
from ..simulation.motion import simulate
from ..simulation.trajectory import Trajectory
from ..urdf_io.loading import load_arm
from .paper import PAPER_SAMPLES
from .shipped import PAPER_SPRINGS

PAPER_Q0 = (math.pi / 3.0, math.pi / 4.0)  # [rad]
PAPER_V0 = (0.0, 0.0)  # [rad/s]
PAPER_T_FINAL = 10.0  # [s]
#: Samples of the finely sampled copy of each free and spring run (every 0.5 ms), from which the
#: extremes of the table are read: 921 samples miss a peak by up to 1 %.
FINE_SAMPLES = 20001
DEPARTURE = 0.1  # [rad]: two runs of one motion have parted when an angle differs by this much
#: The q0 = 0 springs of the future-work runs: k = (20, 10) N m/rad (see :mod:`.future_work`).
ZERO_REST_SPRINGS: tuple[Spring, Spring] = (Spring(20.0, 0.0), Spring(10.0, 0.0))
#: The spring sets of the future-work runs, by run name.
SPRING_SETS: dict[str, tuple[Spring, Spring]] = {
    "springs-preloaded": PAPER_SPRINGS,
    "springs-zero-rest": ZERO_REST_SPRINGS,
}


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
        fine: The same run sampled every 0.5 ms (free and spring runs), for extremes.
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
    """What the sections of one ``twolink reproduce`` read; each input made when first asked for.

    Attributes:
        out_dir: Folder every file is written into.
        sections: The report's sections by key: those :meth:`result` may run on demand.
        runs: Every :class:`Run` made so far (a caller may add its own).
    """

    out_dir: Path
    sections: Mapping[str, Section] = field(default_factory=dict)
    runs: list[Run] = field(default_factory=list)
    _results: dict[str, SectionResult] = field(default_factory=dict, repr=False)
    _running: list[str] = field(default_factory=list, repr=False)

    def section_result(self, key: str) -> SectionResult:
        """The result of section ``key``, run now if it has not run.

        Raises:
            ParameterError: the report has no section ``key``, or two sections need each other.
        """
        if key not in self._results:
            if key not in self.sections:
                raise ParameterError(f"no section {key!r}; sections are {', '.join(self.sections)}", name="section",
                                     value=key)
            if key in self._running:
                raise ParameterError(f"sections {' -> '.join([*self._running, key])} need each other",
                                     name="section", value=key)
            self._running.append(key)
            try:
                self._results[key] = SectionResult(*self.sections[key](self))
            finally:
                self._running.pop()
        return self._results[key]

    def result(self, key: str) -> dict[str, Any] | None:
        """The JSON data of section ``key`` (run now if it has not run); ``None`` if the report has no such section."""
        return self.section_result(key).data if key in self.sections else None

    @property
    def paper_setting(self) -> dict[str, Any] | None:
        """The ode45 setting that reproduces the paper (reading, equations, rtol, atol,
        reproduces), or the closest one (``reproduces`` False), from the forensics section;
        ``None`` without it."""
        forensics = self.result("forensics")
        return None if forensics is None else forensics["setting"]

    @property
    def chosen_reading(self) -> InertiaReading | None:
        """The inertia reading that reproduces the paper, from the table section; ``None``
        when none does or the report has no table."""
        table = self.result("paper_table")
        return None if table is None else table["chosen_reading"]

    @property
    def reading_for_extensions(self) -> InertiaReading:
        """The reading used by later runs: the chosen one, or the printed one when none is."""
        return self.chosen_reading or "printed"

    def _of_kind(self, kind: str) -> list[Run]:
        return [r for r in self.runs if r.kind == kind]

    def free_runs(self) -> list[Run]:
        """The paper's run, one per inertia reading, in :data:`INERTIA_READINGS` order (simulated on first call)."""
        if not self._of_kind("free"):
            self.runs.extend(free_runs())
        return self._of_kind("free")

    def spring_runs(self) -> list[Run]:
        """The paper's run with each of :data:`SPRING_SETS` on :attr:`reading_for_extensions` (made on first call)."""
        if not self._of_kind("springs"):
            self.runs.extend(spring_runs(self.reading_for_extensions))
        return self._of_kind("springs")

    def paper_solver_run(self) -> Run | None:
        """The paper's run with the paper's solver, made by the forensics section; ``None`` without it."""
        self.result("forensics")
        return next(iter(self._of_kind("matlab")), None)

    def all_runs(self) -> list[Run]:
        """Every run of the report: free, paper-solver (with the forensics section), spring-attached, then any other."""
        made = [*self.free_runs(), *filter(None, [self.paper_solver_run()]), *self.spring_runs()]
        return made + [r for r in self.runs if r not in made]

    def run(self, name: str) -> Run:
        """The run called ``name`` (made now if it is a free, spring-attached or paper-solver run)."""
        for prefix, make in (("free-", self.free_runs), ("springs-", self.spring_runs),
                             ("paper-solver", self.paper_solver_run)):
            if name.startswith(prefix):
                make()
        for r in self.runs:
            if r.name == name:
                return r
        raise ParameterError(f"no run {name!r}; runs are {', '.join(r.name for r in self.runs)}", name="run",
                             value=name)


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


def describe_springs(springs: tuple[Spring, ...]) -> str:
    """``"k1 = 40 N m/rad, q01 = 1.571 rad, ..."``."""
    return ", ".join(f"k{i + 1} = {s.stiffness:g} N m/rad, q0{i + 1} = {s.rest_angle:.4g} rad"
                     for i, s in enumerate(springs))


def spring_runs(reading: InertiaReading) -> list[Run]:
    """The paper's run on the ``reading`` arm with each of :data:`SPRING_SETS`."""
    out = []
    for name, springs in SPRING_SETS.items():
        arm = paper_arm(reading, springs=list(springs))
        out.append(Run(name=name, label=f"{'preloaded' if 'preloaded' in name else 'q0 = 0'} springs "
                       f"({describe_springs(springs)})", arm=arm, trajectory=paper_run(arm), reading=reading,
                       kind="springs", fine=paper_run(arm, samples=FINE_SAMPLES)))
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
