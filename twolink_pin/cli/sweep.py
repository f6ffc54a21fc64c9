"""``twolink sweep``: studies of many motions on Dask, stored in Zarr.

    twolink sweep SOURCE --grid q1=-3.14:3.14:512 --grid q2=-3.14:3.14:512 \\
        --t-final 10 --dt 0.01 --keep flip_time --store out.zarr [--scheduler tcp://HOST:PORT]
    twolink sweep show STORE
    twolink sweep plot STORE --out map.png [--quantity flip_time] [--x q1 --y q2]

``twolink sweep SOURCE ...`` is short for ``twolink sweep run SOURCE ...``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

from ..errors import ParameterError, StoreError
from . import _Parser
from ._common import (
    _number,
    add_arm_arguments,
    add_source,
    arm_overrides,
    parse_vector,
    resolve_source,
)

if TYPE_CHECKING:  # the sweep package (and its Dask and Zarr extras) is imported when a subcommand runs
    from ..sweep.grid import PointList, Space

SUBCOMMANDS = ("run", "show", "plot")


class _SweepParser(_Parser):
    """The ``sweep`` parser: inserts ``run`` when the first argument is not a sub-command of ``sweep``."""

    def parse_known_args(  # Any: ArgumentParser's overloads return the namespace's own class
        self, args: Iterable[str] | None = None, namespace: Any = None
    ) -> tuple[Any, list[str]]:
        items = list(sys.argv[1:] if args is None else args)
        if items and items[0] not in SUBCOMMANDS and items[0] not in ("-h", "--help"):
            items.insert(0, "run")
        return super().parse_known_args(items, namespace)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` subcommand (``run``, ``show``, ``plot``) to ``subparsers``."""
    parser = subparsers.add_parser(
        "sweep",
        help="run a study of many motions (grid, list or random samples) on Dask into Zarr",
        description="Studies of many motions. 'twolink sweep SOURCE ...' runs one (same as 'sweep run'); "
                    "'sweep show STORE' prints a store's study and progress; 'sweep plot STORE' draws a map.",
    )
    parser.__class__ = _SweepParser  # made as every subcommand's parser is, a _Parser
    inner = parser.add_subparsers(dest="sweep_command", metavar="{run,show,plot}", parser_class=_Parser)

    run = inner.add_parser("run", help="run (or resume) a study", description=(
        "Simulate every point of a grid / list / random samples from SOURCE "
        "and store what --keep asks per motion in a Zarr store. Variables: qI, vI "
        "(initial angle [rad] / velocity [rad/s] of joint I), kI, q0I, dI (spring stiffness [N m/rad], "
        "rest angle [rad], damping [N m s/rad]), l1 l2 m1 m2 lc1 lc2 I1 I2 g (paper arm only)."))
    add_source(run)
    add_arm_arguments(run)
    points = run.add_mutually_exclusive_group()
    points.add_argument("--grid", action="append", default=[], metavar="NAME=START:STOP:N|NAME=A,B,..",
                        help="a grid axis (repeatable; the grid is their product, last axis fastest)")
    points.add_argument("--random", action="append", default=[], metavar="NAME=LOW:HIGH",
                        help="a uniformly random variable (repeatable); with --samples-count and --seed")
    points.add_argument("--points", metavar="FILE.csv",
                        help="an explicit list of points: a CSV whose header names the variables")
    run.add_argument("--samples-count", type=int, default=None, metavar="N", help="number of random points")
    run.add_argument("--seed", type=int, default=0, help="seed of the random points (default 0)")
    run.add_argument("--t-final", required=True, metavar="T", help="duration of each motion [s]")
    run.add_argument("--dt", required=True, metavar="DT", help="fixed integration step [s]")
    run.add_argument("--method", default="rk4", help="fixed-step integrator of simulate_batch (default rk4)")
    run.add_argument("--backend", default="auto", help="simulate_batch backend: auto, closed-form or pinocchio")
    run.add_argument("--keep", action="append", default=[], metavar="QUANTITY",
                     help="kept per motion (repeatable or comma-separated): flip_time, final_state, "
                          "peak_velocity, energy_drift (default flip_time)")
    run.add_argument("--energy-samples", type=int, default=11, metavar="S",
                     help="sample times of each motion for energy_drift (default 11)")
    run.add_argument("--q0", metavar="A,B", help="initial angles [rad] of the joints not swept (default 0)")
    run.add_argument("--v0", metavar="A,B", help="initial velocities [rad/s] of the joints not swept (default 0)")
    run.add_argument("--chunk", type=int, default=None, metavar="POINTS",
                     help="points per task (default: 2^23 motion-steps a task, 8192 points of 1000 steps)")
    run.add_argument("--max-points", type=int, default=None, metavar="N",
                     help="refuse a study of more points (motions) than N (default 4194304, a 2048 x 2048 map; "
                          "100000 rows of a --points file)")
    run.add_argument("--store", required=True, metavar="OUT.zarr", help="the Zarr store (created, or resumed)")
    run.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                     help="run on this Dask scheduler instead of a local cluster")
    run.add_argument("--workers", type=int, default=None, help="workers of the local cluster (default: one per core)")
    run.add_argument("--retries", type=int, default=3, help="retries of a chunk whose task raised (default 3)")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.set_defaults(handler=_run)

    show = inner.add_parser("show", help="print a store's study and progress")
    show.add_argument("store", metavar="STORE")
    show.add_argument("--json", action="store_true", help="print the full study description as JSON")
    show.set_defaults(handler=_show)

    plot = inner.add_parser("plot", help="draw a kept quantity over two swept variables as PNG")
    plot.add_argument("store", metavar="STORE")
    plot.add_argument("--out", required=True, metavar="FILE.png")
    plot.add_argument("--quantity", default="flip_time", help="stored array (default flip_time)")
    plot.add_argument("--x", default=None, help="variable on the horizontal axis (default: the first swept)")
    plot.add_argument("--y", default=None, help="variable on the vertical axis (default: the second swept)")
    plot.add_argument("--component", default=None,
                      help="link/joint number 1..nv, or 'any' (flip_time: first flip of either link, the default)")
    plot.add_argument("--at", action="append", default=[], metavar="NAME=VALUE",
                      help="value of another grid axis to plot at (repeatable)")
    plot.add_argument("--linear", action="store_true", help="linear colour scale (flip_time is log by default)")
    plot.add_argument("--title", default=None)
    plot.set_defaults(handler=_plot)
    parser.set_defaults(handler=lambda args: (parser.print_help(), 2)[1])


def _max_points(args: argparse.Namespace) -> int:
    from ..sweep.grid import MAX_POINTS

    given = getattr(args, "max_points", None)
    if given is None:
        return MAX_POINTS
    if given < 1:
        raise ParameterError(f"--max-points must be >= 1, got {given}", name="--max-points")
    return int(given)


def _space(args: argparse.Namespace) -> Space:
    from ..sweep.grid import Grid, RandomSamples, check_points, parse_axis, parse_bounds

    limit = _max_points(args)
    if args.grid:
        if args.samples_count is not None:
            raise ParameterError("--samples-count goes with --random, not --grid", name="--samples-count")
        return Grid(tuple(parse_axis(a, max_points=limit) for a in args.grid))
    if args.random:
        if args.samples_count is None:
            raise ParameterError("--random needs --samples-count N (the number of points)", name="--samples-count")
        check_points(args.samples_count, "--samples-count", limit)
        return RandomSamples(tuple(parse_bounds(b) for b in args.random), args.samples_count, args.seed)
    if args.points:
        return _read_points(args.points, MAX_LISTED_POINTS if getattr(args, "max_points", None) is None else limit)
    raise ParameterError("give the points: --grid NAME=START:STOP:N (repeatable), --random or --points",
                         name="--grid")


#: [bytes] largest --points file read.
MAX_POINTS_FILE_BYTES = 64 << 20
#: Default most rows of a --points file (--max-points raises it): its rows are read as Python
#: numbers, a million of them in about half a minute and half a gigabyte.
MAX_LISTED_POINTS = 100_000


def _read_points(path: str, max_points: int) -> PointList:
    """The points of a CSV file: a header of variable names, then one point a line.

    The file must be a regular UTF-8 text file of at most :data:`MAX_POINTS_FILE_BYTES`
    holding at most ``max_points`` points; a binary file (a ``.npz``, say) is refused
    by its content, before any parsing."""
    import csv
    import os
    import stat

    import numpy as np

    from ..sweep.grid import PointList, check_points

    what = f"--points {path}"
    try:
        info = os.stat(path)
    except (OSError, ValueError) as err:
        raise ParameterError(f"{what}: cannot be read ({getattr(err, 'strerror', None) or err})",
                             name="--points", value=path) from err
    if not stat.S_ISREG(info.st_mode):
        raise ParameterError(f"{what}: not a regular file (a folder, FIFO or device)", name="--points", value=path)
    if info.st_size > MAX_POINTS_FILE_BYTES:
        raise ParameterError(f"{what}: {info.st_size} bytes, over the limit of {MAX_POINTS_FILE_BYTES} for a "
                             "point list", name="--points", value=path)
    try:
        with open(path, "rb") as handle:
            data = handle.read(MAX_POINTS_FILE_BYTES + 1)
    except OSError as err:
        raise ParameterError(f"{what}: cannot be read ({err.strerror})", name="--points", value=path) from err
    if b"\0" in data or data.startswith(b"PK\x03\x04") or data.startswith(b"\x93NUMPY"):
        raise ParameterError(f"{what}: a binary file, not a CSV of points (a header line of variable names, "
                             "then one point a line)", name="--points", value=path)
    check_points(max(0, data.count(b"\n") - 1), what, max_points)  # rows counted before any is parsed
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ParameterError(f"{what}: not UTF-8 text (byte {err.start}); expected a CSV of points",
                             name="--points", value=path) from err
    try:
        rows = list(csv.reader(text.splitlines()))
    except csv.Error as err:
        raise ParameterError(f"{what}: not a readable CSV ({err})", name="--points", value=path) from err
    if len(rows) < 2:
        raise ParameterError(f"{what}: expected a header line of variable names and at least one point",
                             name="--points", value=path)
    check_points(len(rows) - 1, what, max_points)
    names = [h.strip() for h in rows[0]]
    cells = [row for row in rows[1:] if row]
    try:  # plain numbers: NumPy reads a million rows in about a second
        return PointList.from_array(names, np.array(cells, dtype=float))
    except ValueError:  # expressions (pi/2), or a row of the wrong width: read cell by cell, naming the line
        table = [[_number(c, f"{what} line {i + 2}") for c in row] for i, row in enumerate(rows[1:]) if row]
        return PointList(tuple(names), tuple(tuple(r) for r in table))


def _run(args: argparse.Namespace) -> int:
    from ..sweep import Study, run_study
    from ..urdf_io.loading import load_arm

    if args.retries < 0:
        raise ParameterError(f"--retries must be >= 0, got {args.retries}", name="--retries", value=args.retries)
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {args.workers}", name="--workers", value=args.workers)
    space = _space(args)
    keep = [k.strip() for item in (args.keep or ["flip_time"]) for k in item.split(",") if k.strip()]
    arm = load_arm(resolve_source(args.source), **arm_overrides(args))
    study = Study.create(
        arm, space, t_final=_number(args.t_final, "--t-final"), dt=_number(args.dt, "--dt"), keep=keep,
        method=args.method, samples=args.energy_samples,
        q0=parse_vector(args.q0, "--q0").tolist() if args.q0 else None,
        v0=parse_vector(args.v0, "--v0").tolist() if args.v0 else None,
        chunk_points=args.chunk, backend=args.backend, max_points=_max_points(args),
    )
    bar = None

    def progress(done: int, total: int) -> None:
        nonlocal bar
        if args.no_progress:
            return
        if bar is None:  # first call: the store is open, so no bar is drawn for a refused one
            from tqdm import tqdm

            bar = tqdm(total=total, initial=done, unit="chunk", desc="sweep", file=sys.stderr)
        bar.n = done
        bar.refresh()

    try:
        report = run_study(study, args.store, scheduler=args.scheduler, workers=args.workers,
                           retries=args.retries, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    for index, reason in report.repaired:
        print(f"{report.store}: recomputed chunk {index}: {reason}")
    if report.chunks_computed == 0:
        print(f"{report.store}: study {study.study_id[:12]} already complete ({report.chunks_total} chunks); "
              "nothing to do")
        return 0
    print(f"{report.store}: {report.chunks_computed} chunks ({report.points_computed} motions x {report.steps} "
          f"steps) in {report.seconds:.2f} s on {report.workers} workers, "
          f"{report.motion_steps_per_second:.4g} motion-steps/s; {report.chunks_skipped} chunks were already done")
    return 0


def _show(args: argparse.Namespace) -> int:
    from ..sweep import SweepStore
    from ..sweep.grid import Grid

    store = SweepStore.open(args.store)
    meta = store.metadata()
    study = store.study
    done, total = store.progress()
    if args.json:
        damaged = store.damaged() if store.has_digests else {}
        print(json.dumps({**meta, "chunks_done": done, "chunks_total": total, "checksums": store.has_digests,
                          "damaged_chunks": [{"chunk": list(ix), "reason": why} for ix, why in damaged.items()]},
                         indent=2))
        return 0
    arm = study.arm
    if "parameters" in arm:
        p = arm["parameters"]
        arm_text = "two-link arm " + " ".join(f"{k}={v:g}" for k, v in p.items())
    else:
        arm_text = f"URDF {arm.get('source', '?')}"
    print(f"store       {store.path}")
    print(f"study       {meta['study_id'][:16]}  (created {meta.get('created', '?')}, "
          f"twolink-pin {meta.get('version', '?')})")
    print(f"arm         {arm_text}")
    print("springs     " + ", ".join(f"k={k:g} N m/rad, q0={q:g} rad" for k, q in arm["springs"]))
    print("damping     " + ", ".join(f"{d:g}" for d in arm["damping"]) + " N m s/rad")
    space = study.space
    if isinstance(space, Grid):
        for axis in space.axes:
            a = axis.array
            print(f"axis        {axis.name:<4} {a.size:>6} values from {a[0]:g} to {a[-1]:g}")
    else:
        print(f"points      {space.size} ({space.kind}) over {', '.join(space.names)}")
    print(f"initial     q0={list(study.q0)} rad, v0={list(study.v0)} rad/s where not swept")
    print(f"motion      t_final={study.t_final:g} s, dt={study.dt:g} s ({study.steps} steps), method={study.method}, "
          f"backend={study.backend}")
    print(f"keeps       {', '.join(store.array_names())}")
    print(f"chunks      {done}/{total} done ({100.0 * done / total:.1f} %), "
          f"{' x '.join(map(str, study.chunk))} points each")
    if not store.has_digests:
        print("checksums   none (a store made before chunk checksums); chunks are not verified")
        return 0
    damaged = store.damaged()
    print(f"checksums   {done - len(damaged)}/{done} done chunks verified")
    if damaged:
        first, reason = next(iter(damaged.items()))
        more = f" (and {len(damaged) - 1} more: {', '.join(map(str, list(damaged)[1:6]))})" if len(damaged) > 1 else ""
        raise StoreError(f"{store.path}: {len(damaged)} damaged chunk(s): {reason}{more}; run the study again "
                         "with the same arguments to recompute them", path=str(store.path))
    return 0


def _plot(args: argparse.Namespace) -> int:
    from ..sweep import plot_map

    fixed = {}
    for item in args.at:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise ParameterError(f"--at {item!r}: expected NAME=VALUE", name="--at", value=item)
        fixed[name.strip()] = _number(value, f"--at {name}")
    component = args.component
    if component is not None and component != "any":
        component = int(_number(component, "--component"))
    path = plot_map(args.store, args.out, quantity=args.quantity, x=args.x, y=args.y, component=component,
                    fixed=fixed, log=False if args.linear else None, title=args.title)
    print(path)
    return 0
