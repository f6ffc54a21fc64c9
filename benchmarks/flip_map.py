"""Section 6: the flip-time map of docs/flip_map_paper.png as a Dask sweep into Zarr,
on the compiled kernels (each motion whole) against backend "closed-form" (the compiled
derivative called per stage from the Python integrator; the same study otherwise).

The paper's arm (I = 1 kg m^2), the first flip time of either link over an n x n grid
of (q1, q2) starts at rest (n = 512 in the full run, 128 with --quick), 10 s of RK4 at
dt = 0.01 s, on a local cluster of 2 workers, each run into a fresh store, end to end
(cluster start and stop included; the compute part, from the first chunk given to the
workers to the last one stored, is reported beside it).  The two maps must agree
before any speed is reported: the same points flip, at times within 1e-6 s (a 10^-4
of a step: the kernels' last bits differ, and the motions are chaotic).
"""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from twolink_pin import TwoLinkParameters, load_arm
from twolink_pin.sweep import SweepStore, grid_study, run_study

from .sweep_overhead import Q1_RANGE, Q2_RANGE  # [rad]: the map of docs/flip_map_paper.png

T_FINAL, DT, WORKERS = 10.0, 0.01, 2
FLIP_TIME_TOLERANCE = 1e-6  # [s]


def run(*, quick: bool) -> dict[str, Any]:
    """Time the map on ``backend="compiled"`` and ``"closed-form"``; compare the maps."""
    n = 128 if quick else 512
    arm = load_arm(TwoLinkParameters.paper("printed"))
    axes = [f"q1={Q1_RANGE[0]!r}:{Q1_RANGE[1]!r}:{n}", f"q2={Q2_RANGE[0]!r}:{Q2_RANGE[1]!r}:{n}"]
    folder = Path(tempfile.mkdtemp(prefix="flip-map-bench-"))
    seconds: dict[str, float] = {}
    compute: dict[str, float] = {}
    maps: dict[str, np.ndarray] = {}
    try:
        for backend in ("compiled", "closed-form"):
            study = grid_study(arm, axes, t_final=T_FINAL, dt=DT, keep=["flip_time"], backend=backend)
            path = folder / f"{backend}.zarr"
            start = time.perf_counter()
            report = run_study(study, path, workers=WORKERS)
            seconds[backend] = time.perf_counter() - start
            compute[backend] = report.seconds
            maps[backend] = SweepStore.open(path).read("flip_time")
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    a, b = maps["compiled"], maps["closed-form"]
    same_pattern = bool(np.array_equal(np.isnan(a), np.isnan(b)))
    both = ~np.isnan(a) & ~np.isnan(b)
    difference = float(np.max(np.abs(a[both] - b[both]))) if np.any(both) else 0.0
    agree = same_pattern and difference <= FLIP_TIME_TOLERANCE
    return {"grid": [n, n], "t_final": T_FINAL, "dt": DT, "workers": WORKERS, "seconds": seconds,
            "compute_seconds": compute, "same_points_flip": same_pattern,
            "compute_speedup": compute["closed-form"] / compute["compiled"] if agree else None,
            "motion_steps": n * n * round(T_FINAL / DT), "maps_agree": agree, "max_flip_time_difference_s": difference,
            "speedup": seconds["closed-form"] / seconds["compiled"] if agree else None}
