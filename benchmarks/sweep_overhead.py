"""Cost of running a study through Dask and Zarr, against simulate_batch run directly.

Measures, for the flip-time map of the paper's arm over (q1, q2):

* ``direct``: :func:`twolink_pin.simulate_batch` on every point of the grid in one call,
  one thread, with the same step observer the study uses (flip times) -- the baseline;
* ``sweep_1``: :func:`twolink_pin.sweep.run_study` on a local cluster of one worker
  (the same single core), into a fresh Zarr store;
* ``sweep_2``: the same on two workers,

alternated ``--repeat`` times, keeping the best time of each (the machine is shared);
and reports motion-steps per second for each, the overhead ratio of Dask + storage
(``direct rate / sweep_1 rate - 1``, counted both on the compute part and end to end
with the cluster's start and stop), and the 1 -> 2 worker speed-up.  The two-worker
store is drawn as a PNG map.  Timings are wall-clock; on a shared machine they are
noisy, so the script says what the load was.

Measured on the shared 2-core development machine, 2026-12-12 (load 1-4 from other
work, so single runs vary by +-15 %; re-run with ``--repeat 3`` on a quiet machine):

=====================  ==============  ===============  ==================  ==========
run                    direct          sweep, 1 worker  sweep, 2 workers    1 -> 2
=====================  ==============  ===============  ==================  ==========
512 x 512, 10 s,       83.6 s          92.6 s compute,  54.6 s compute,     1.70x
dt 0.01 (repeat 1)     3.14e6 m-st/s   95.1 s total     58.5 s total        (1.62x)
                                       (+10.8 %/+13.8 %)
128 x 128, 10 s,       6.87 s          6.83 s compute,  3.41 s compute,     2.00x
dt 0.01 (best of 3)    2.39e6 m-st/s   9.62 s total     5.16 s total        (1.87x)
                                       (-0.5 %/+40 %)
=====================  ==============  ===============  ==================  ==========

(m-st/s: motion-steps per second; "total" includes starting and closing the local
cluster, about 2.5 s, which dominates small studies.)  The same 512 x 512 map with
springs, from the command line, took 48.6 s end to end on 2 workers at load 1.2.

Run from the repository root::

    python benchmarks/sweep_overhead.py --n 512 --png docs/flip_map_paper.png
    python benchmarks/sweep_overhead.py --n 64 --t-final 2        # a quick look
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from twolink_pin import Spring, TwoLinkParameters, load_arm
from twolink_pin._atomic import write_text
from twolink_pin.model.parameters import InertiaReading
from twolink_pin.simulation.batch import simulate_batch
from twolink_pin.sweep import StepObserver, SweepStore, grid_study, plot_map, run_study

# The classic map's angles are measured from hanging straight down; here q1 is from the
# horizontal, so hanging is q1 = -pi/2 and the map is centred there.
Q1_RANGE = (-1.5 * np.pi, 0.5 * np.pi)
Q2_RANGE = (-np.pi, np.pi)


def _load() -> float:
    return os.getloadavg()[0]


def measure(n: int, t_final: float, dt: float, inertia: InertiaReading, chunk: int | None,
            springs: tuple[float, float] | None, workers: tuple[int, ...], png: Path | None, keep_store: Path | None,
            repeat: int = 1) -> dict:
    """Time direct / sweep runs ``repeat`` times, alternating, and keep the best of each
    (the machine is shared: the minimum is the least disturbed run)."""
    params = TwoLinkParameters.paper(inertia)
    arm = load_arm(params, springs=None if springs is None else [Spring(springs[0]), Spring(springs[1])])
    axes = [f"q1={Q1_RANGE[0]!r}:{Q1_RANGE[1]!r}:{n}", f"q2={Q2_RANGE[0]!r}:{Q2_RANGE[1]!r}:{n}"]
    study = grid_study(arm, axes, t_final=t_final, dt=dt, keep=["flip_time"], chunk_points=chunk)
    motion_steps = study.space.size * study.steps
    out: dict = {
        "grid": [n, n], "t_final_s": t_final, "dt_s": dt, "steps": study.steps, "inertia": inertia,
        "springs_N_m_per_rad": springs, "chunk_points": int(np.prod(study.chunk)), "chunks": study.n_chunks,
        "motion_steps": motion_steps, "repeat": repeat, "cpu_count": os.cpu_count(), "load_before": _load(),
    }
    values = study.space.values(tuple(slice(0, m) for m in study.shape))
    q0, v0 = study.initial_states(values, study.space.size)
    times: dict[str, list[float]] = {"direct": []}
    folder = Path(tempfile.mkdtemp(prefix="sweep-bench-"))
    try:
        for rep in range(repeat):
            observer = StepObserver(q0, v0, peaks=False)
            start = time.perf_counter()
            simulate_batch(arm, q0, v0, t_final, dt=dt, threads=1, observe=observer, progress=False)
            times["direct"].append(time.perf_counter() - start)
            for w in workers:
                path = folder / f"w{w}.zarr"
                if path.exists():
                    shutil.rmtree(path)
                start = time.perf_counter()
                report = run_study(study, path, workers=w)
                wall = time.perf_counter() - start
                times.setdefault(f"sweep_{w}", []).append(report.seconds)
                times.setdefault(f"sweep_{w}_end_to_end", []).append(wall)
                stored = SweepStore.open(path).read("flip_time").reshape(-1, 2)
                out[f"sweep_{w}_equal_to_direct"] = bool(np.array_equal(stored, observer.flip_time, equal_nan=True))
        out["seconds"] = {k: v for k, v in times.items()}
        best = {k: min(v) for k, v in times.items()}
        out["best_seconds"] = best
        out["motion_steps_per_s"] = {k: motion_steps / v for k, v in best.items()}
        if 1 in workers:
            out["overhead_compute"] = best["sweep_1"] / best["direct"] - 1.0
            out["overhead_end_to_end"] = best["sweep_1_end_to_end"] / best["direct"] - 1.0
        if 1 in workers and 2 in workers:
            out["speedup_1_to_2_workers"] = best["sweep_1"] / best["sweep_2"]
            out["speedup_1_to_2_workers_end_to_end"] = best["sweep_1_end_to_end"] / best["sweep_2_end_to_end"]
        last = folder / f"w{workers[-1]}.zarr"
        if png is not None:
            spring_text = f"springs k = {springs[0]:g}, {springs[1]:g} N m/rad, " if springs else ""
            title = (f"first flip of either link, paper arm (I = {inertia}), "
                     f"{spring_text}{t_final:g} s, dt = {dt:g} s, {n} x {n}")
            plot_map(last, png, x="q1", y="q2", title=title)
            out["png"] = str(png)
        if keep_store is not None:
            if keep_store.exists():
                shutil.rmtree(keep_store)
            shutil.move(str(last), keep_store)
            out["store"] = str(keep_store)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    out["load_after"] = _load()
    return out


def dt_check(n: int, t_final: float, dt: float, inertia: InertiaReading) -> dict:
    """How much the map's first flip times move when dt is divided by 4 (on an n x n grid)."""
    from twolink_pin.sweep.compute import compute_points

    arm = load_arm(TwoLinkParameters.paper(inertia))
    axes = [f"q1={Q1_RANGE[0]!r}:{Q1_RANGE[1]!r}:{n}", f"q2={Q2_RANGE[0]!r}:{Q2_RANGE[1]!r}:{n}"]
    first = []
    for step in (dt, dt / 4):
        study = grid_study(arm, axes, t_final=t_final, dt=step, keep=["flip_time"], chunk_points=n * n)
        flips = compute_points(study, study.space.values(study.region((0, 0))), n * n)["flip_time"]
        first.append(np.where(np.isnan(flips), np.inf, flips).min(axis=1))
    a, b = first
    both = np.isfinite(a) & np.isfinite(b)
    diff = np.abs(a[both] - b[both])
    return {"grid": [n, n], "dt_s": [dt, dt / 4], "flip_or_not_agree": float(np.mean(np.isfinite(a) == np.isfinite(b))),
            "fraction_flipped": float(both.mean()), "max_abs_difference_s": float(diff.max()) if diff.size else 0.0,
            "fraction_differing_by_more_than_1ms": float(np.mean(diff > 1e-3)) if diff.size else 0.0}


def main(argv: list[str] | None = None) -> int:
    """Time the sweep against direct runs as the options say, print the numbers as JSON; exit status 0."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=512, help="grid points per axis (default 512)")
    parser.add_argument("--t-final", type=float, default=10.0, help="[s] (default 10)")
    parser.add_argument("--dt", type=float, default=0.01, help="[s] (default 0.01, rk4)")
    parser.add_argument("--inertia", default="printed", help="reading of the paper's inertia (default printed)")
    parser.add_argument("--chunk", type=int, default=None,
                        help="points per task (default: the study's, 2^23 motion-steps; the table above: 4096)")
    parser.add_argument("--springs", type=float, nargs=2, default=None, metavar=("K1", "K2"),
                        help="spring stiffness on both joints [N m/rad], rest angle 0")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="worker counts to time (default 1 2)")
    parser.add_argument("--png", type=Path, default=None, help="write the map of the last run here")
    parser.add_argument("--store", type=Path, default=None, help="keep the last run's store here")
    parser.add_argument("--json", type=Path, default=None, help="also write the numbers as JSON here")
    parser.add_argument("--repeat", type=int, default=1, help="alternate the runs this many times, keep the best")
    parser.add_argument("--dt-check", type=int, default=48, metavar="N",
                        help="also compare first flip times at dt and dt/4 on an N x N grid (0: skip; default 48)")
    args = parser.parse_args(argv)
    result = measure(args.n, args.t_final, args.dt, args.inertia, args.chunk,
                     tuple(args.springs) if args.springs else None, tuple(args.workers), args.png, args.store,
                     args.repeat)
    if args.dt_check:
        result["dt_check"] = dt_check(args.dt_check, args.t_final, args.dt, args.inertia)
    text = json.dumps(result, indent=2)
    print(text)
    if args.json is not None:
        write_text(args.json, text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
