"""Section 6: the flip-time map of docs/flip_map_paper.png as a Dask sweep into Zarr,
on the compiled kernels (each motion whole) against backend "closed-form" (the compiled
derivative called per stage from the Python integrator; the same study otherwise).

The paper's arm (I = 1 kg m^2), the first flip time of either link over an n x n grid
of (q1, q2) starts at rest (n = 512 in the full run, 128 with --quick), 10 s of RK4 at
dt = 0.01 s, on a local cluster of 2 workers, each run into a fresh store, end to end
(cluster start and stop included; the compute part, from the first chunk given to the
workers to the last one stored, is reported beside it).  The two maps must agree
before any speed is reported.  The compiled RK4 runs on SIMD lanes with its own sin
and cos (1 ulp of libm's): the motions are chaotic, so a few cells' first flips move
by more than a step; the maps agree when at most MAX_DISAGREEING of the cells differ
(:func:`disagreeing_fraction`).

Where the time goes, per backend: the chunks' compute as each task timed it on its
worker, the store writes, the per-chunk overhead (worker time not spent computing a
chunk over the time computing it, :attr:`~twolink_pin.sweep.SweepReport.overhead_fraction`:
Dask's scheduling and transfers, the stores, workers idle at the end) with its verdict
against :data:`MAX_OVERHEAD`, and the rest of the end-to-end time (cluster start and
stop, the store's creation).  Both backends run the same study (the same chunks); each
on the local cluster ``run_study`` gives it (the compiled kernels on workers in this
process, the closed form on worker processes).
"""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from twolink_pin import TwoLinkParameters, load_arm
from twolink_pin.sweep import Study, SweepReport, SweepStore, grid_study, run_study
from twolink_pin.sweep.runner import releases_gil

from .sweep_overhead import Q1_RANGE, Q2_RANGE  # [rad]: the map of docs/flip_map_paper.png

T_FINAL, DT, WORKERS = 10.0, 0.01, 2
#: Largest fraction of cells whose first flips may disagree (:func:`disagreeing_fraction`).
MAX_DISAGREEING = 0.02
#: Goal for Dask's per-chunk overhead, as a fraction of a chunk's compute (issue 23).
MAX_OVERHEAD = 0.10


def disagreeing_fraction(a: np.ndarray, b: np.ndarray, dt: float) -> float:
    """The fraction of cells of two flip-time maps [s] (NaN: no flip) whose first-flip
    times differ by more than one step ``dt`` [s], or that flip in one map only."""
    one_only = np.isnan(a) != np.isnan(b)
    both = ~np.isnan(a) & ~np.isnan(b)
    apart = np.zeros(a.shape, dtype=bool)
    apart[both] = np.abs(a[both] - b[both]) > dt
    return float(np.mean(one_only | apart))


def chunk_costs(study: Study, report: SweepReport, end_to_end: float) -> dict[str, Any]:
    """Where a run's time went, per chunk, and the overhead's verdict against
    :data:`MAX_OVERHEAD`; ``end_to_end`` [s] is the whole ``run_study`` call."""
    overhead = report.overhead_fraction
    return {"chunks": report.chunks_computed, "points": int(np.prod(study.chunk)), "threads": report.threads,
            "in_process": releases_gil(study), "compute_seconds": report.compute_seconds,
            "store_seconds": report.store_seconds, "outside_seconds": end_to_end - report.seconds,
            "overhead_fraction": overhead, "overhead_met": None if overhead is None else overhead <= MAX_OVERHEAD}


def run(*, quick: bool) -> dict[str, Any]:
    """Time the map on ``backend="compiled"`` and ``"closed-form"``; compare the maps."""
    n = 128 if quick else 512
    arm = load_arm(TwoLinkParameters.paper("printed"))
    axes = [f"q1={Q1_RANGE[0]!r}:{Q1_RANGE[1]!r}:{n}", f"q2={Q2_RANGE[0]!r}:{Q2_RANGE[1]!r}:{n}"]
    folder = Path(tempfile.mkdtemp(prefix="flip-map-bench-"))
    seconds: dict[str, float] = {}
    compute: dict[str, float] = {}
    maps: dict[str, np.ndarray] = {}
    chunks: dict[str, dict[str, Any]] = {}
    try:
        for backend in ("compiled", "closed-form"):
            study = grid_study(arm, axes, t_final=T_FINAL, dt=DT, keep=["flip_time"], backend=backend)
            path = folder / f"{backend}.zarr"
            start = time.perf_counter()
            report = run_study(study, path, workers=WORKERS)
            seconds[backend] = time.perf_counter() - start
            compute[backend] = report.seconds
            chunks[backend] = chunk_costs(study, report, seconds[backend])
            maps[backend] = SweepStore.open(path).read("flip_time")
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    a, b = maps["compiled"], maps["closed-form"]
    fraction = disagreeing_fraction(a, b, DT)
    agree = fraction <= MAX_DISAGREEING
    return {"grid": [n, n], "t_final": T_FINAL, "dt": DT, "workers": WORKERS, "seconds": seconds,
            "compute_seconds": compute, "disagreeing_fraction": fraction, "chunks": chunks,
            "max_overhead": MAX_OVERHEAD,
            "compute_speedup": compute["closed-form"] / compute["compiled"] if agree else None,
            "motion_steps": n * n * round(T_FINAL / DT), "maps_agree": agree,
            "speedup": seconds["closed-form"] / seconds["compiled"] if agree else None}
