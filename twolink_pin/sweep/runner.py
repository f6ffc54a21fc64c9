"""Running a study on ``dask.distributed``: one task per chunk, results stored as they
arrive.

By default the run starts an embedded :class:`distributed.LocalCluster` of one
single-threaded worker per core and closes it at the end: workers in this process when
the study runs on the compiled kernels (they release the GIL, so the workers compute in
parallel, with no worker processes to start, no library to import in them and no results
to pickle; 0.1 s measured against 4-8 s to start, warm and stop two worker processes),
else one worker process each on 127.0.0.1 (the per-stage closed form spends its time in
Python, which holds the GIL; Pinocchio's bindings are not relied on to release it).  Given
a scheduler address it runs on that cluster unchanged.  Workers only compute: they get
the study's JSON description and a chunk index and return the chunk's arrays, so they
need no access to the store.  The client writes each chunk, then its completion record,
as soon as it arrives; a worker lost mid-study makes the scheduler run its chunks again
elsewhere (up to ``distributed.scheduler.allowed-failures`` times), and a task that
raises is retried ``retries`` times.  Chunks already recorded as done are never
submitted, so a rerun resumes an interrupted study and does nothing for a finished one;
before that, every chunk recorded as done is checked against its digest, and those that
fail (a deleted, swapped or changed chunk file) are recomputed and named in the report.
"""

from __future__ import annotations

import importlib
import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..checks import integer, positive
from ..errors import ClusterError, DependencyError, ParameterError, TwoLinkError
from .compute import compute_chunk
from .store import SweepStore
from .study import Study

ProgressCallback = Callable[[int, int], None]


@dataclass(frozen=True)
class SweepReport:
    """What one run did.

    Attributes:
        store: Path of the store.
        chunks_total: Chunks of the study.
        chunks_skipped: Chunks already done before this run (not submitted).
        chunks_computed: Chunks computed and written by this run.
        points_computed: Motions simulated by this run.
        steps: Integration steps per motion.
        seconds: Wall time of the run's computing part [s] (cluster start excluded).
        workers: Workers the cluster had when the run started (0 if none was needed).
        repaired: Chunks recorded as done that failed their checksum (or could not be
            read) and were recomputed by this run, with why, in C order.
        threads: Worker threads the cluster had when the run started (chunks run at once).
        compute_seconds: The chunks' computing, summed over the chunks [s] (each timed
            by the task on its worker).
        store_seconds: Writing the chunks into the store, summed over the chunks [s].
    """

    store: Path
    chunks_total: int
    chunks_skipped: int
    chunks_computed: int
    points_computed: int
    steps: int
    seconds: float
    workers: int
    repaired: tuple[tuple[tuple[int, ...], str], ...] = ()
    threads: int = 0
    compute_seconds: float = 0.0
    store_seconds: float = 0.0

    @property
    def motion_steps_per_second(self) -> float:
        """Motions x integration steps per wall second (0 when nothing ran)."""
        return self.points_computed * self.steps / self.seconds if self.seconds > 0 and self.points_computed else 0.0

    @property
    def overhead_fraction(self) -> float | None:
        """Worker time not spent computing chunks over the time spent computing them,
        ``(threads x seconds - compute_seconds) / compute_seconds``: Dask's scheduling
        and transfers, the stores and workers idle at the end, as a fraction of a chunk's
        compute (``None`` when nothing was computed)."""
        if self.compute_seconds <= 0:
            return None
        return (self.threads * self.seconds - self.compute_seconds) / self.compute_seconds


_STUDIES: dict[str, Study] = {}


def run_chunk_task(description: dict[str, Any], index: tuple[int, ...]) -> tuple[dict[str, np.ndarray], float]:
    """The task a worker runs: chunk ``index`` of the study ``description``, and the
    seconds its computing took (timed on the worker, Dask's handling excluded)."""
    study = _STUDIES.get(description.get("_id", ""))
    if study is None:
        body = {k: v for k, v in description.items() if k != "_id"}
        study = Study.from_description(body)
        _STUDIES.clear()
        _STUDIES[description.get("_id", "")] = study
    start = time.perf_counter()
    arrays = compute_chunk(study, index, threads=1)
    return arrays, time.perf_counter() - start


def _warm_up() -> None:
    """Run on each worker before the timing starts: import the library (Pinocchio included)
    and load the compiled batch kernel the chunks run on (compiled on a machine's first run)."""
    importlib.import_module("twolink_pin.sweep.compute")
    importlib.import_module("twolink_pin.simulation.compiled.batch").warm_up(threads=1)


def _distributed() -> Any:
    """The ``distributed`` module, or a :class:`DependencyError` naming the extra to install."""
    try:
        import distributed
    except ImportError as err:
        raise DependencyError("sweeps run on dask.distributed, which is not installed: "
                              "pip install 'twolink-pin[sweep]'", package="distributed", extra="sweep") from err
    return distributed


def releases_gil(study: Study) -> bool:
    """Whether ``study`` runs on the compiled kernels (``nogil``), so that workers may be
    threads of this process: backend ``"compiled"``, or ``"auto"`` where it picks them."""
    from ..simulation.batch.backends import compiled_supports

    return study.backend == "compiled" or (
        study.backend == "auto" and compiled_supports(study.base_arm(), study.method, None, 1) is None)


def _local_cluster(workers: int | None, *, in_process: bool) -> Any:
    LocalCluster = _distributed().LocalCluster  # noqa: N806 (a class)

    n = int(workers) if workers is not None else (os.cpu_count() or 1)
    if n < 1:
        raise ClusterError(f"workers must be >= 1, got {workers!r}")
    # in this process Dask talks to its workers in memory (inproc://), reachable from nowhere else
    where = {"processes": False} if in_process else {"processes": True, "host": "127.0.0.1"}
    return LocalCluster(
        n_workers=n, threads_per_worker=1, **where,
        dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR,  # status page on a free local port
    )


#: [s] beyond ``connect_timeout`` that a connection may take before it is given up on.
CONNECT_GRACE = 5.0


def _connect(client_class: Any, scheduler: str, timeout: float) -> Any:
    """A Dask ``Client`` of ``scheduler``, made in a thread given ``timeout + CONNECT_GRACE``
    seconds: Dask bounds the TCP connect, not a listener that accepts and never answers
    the handshake (which would hang ``sweep --scheduler`` for ever).

    Raises:
        TimeoutError: no answer in time (the thread is left to Dask's own timeout).
    """
    import threading

    made: dict[str, Any] = {}

    def connect() -> None:
        try:
            made["client"] = client_class(scheduler, timeout=f"{timeout}s")
        except BaseException as err:  # noqa: BLE001 -- handed to the caller's thread
            made["error"] = err

    thread = threading.Thread(target=connect, name="twolink-sweep-connect", daemon=True)
    thread.start()
    thread.join(timeout + CONNECT_GRACE)
    if thread.is_alive():
        raise TimeoutError(f"no answer within {timeout + CONNECT_GRACE:g} s (a listener that accepts and never "
                           "speaks Dask's protocol)")
    if "error" in made:
        raise made["error"]
    return made["client"]


def run_study(
    study: Study,
    store: str | os.PathLike,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    retries: int = 3,
    progress: ProgressCallback | None = None,
    connect_timeout: float = 10.0,
) -> SweepReport:
    """Run ``study`` into the Zarr store ``store``, skipping chunks already done.

    Args:
        study: The study.
        store: Path of the store (``*.zarr``); created if absent, resumed if it holds the
            same study, refused if it holds another.
        scheduler: Address of an existing Dask scheduler (``tcp://HOST:PORT``); ``None``
            starts a local cluster for the run.
        workers: Workers of the local cluster (default: one per core).
        retries: Times a chunk whose task raised is tried again (an integer >= 0).
        progress: Called as ``progress(chunks_done, chunks_total)`` after each chunk is
            stored (and once at the start).
        connect_timeout: Seconds to wait for ``scheduler`` to answer and to have a worker.

    Raises:
        ParameterError: ``retries`` < 0, ``workers`` < 1 or a bad ``connect_timeout``
            (before the store is made).
        StoreError: the store holds another study or is not a sweep store.
        ClusterError: the scheduler cannot be reached, or a chunk was lost for good.
        SimulationError, ParameterError: from a chunk's simulation, as raised on the worker.
    """
    retries = integer(retries, "retries", minimum=0, error=ParameterError)
    if workers is not None:
        integer(workers, "workers", minimum=1, error=ParameterError)
    positive(connect_timeout, "connect_timeout", "s", error=ParameterError)
    distributed = _distributed()
    Client, as_completed = distributed.Client, distributed.as_completed  # noqa: N806

    def reach(address: str) -> Any:
        try:
            return _connect(Client, address, float(connect_timeout))
        except (OSError, TimeoutError, ValueError) as err:
            raise ClusterError(f"cannot reach the Dask scheduler at {address}: {err}") from err

    # a new store is made only once the scheduler answers (an unreachable one leaves nothing
    # behind); an existing one is read first (a finished study needs no cluster at all)
    remote = reach(scheduler) if scheduler is not None and not os.path.lexists(store) else None
    try:
        sweep_store = SweepStore.create_or_open(store, study)
    except BaseException:
        if remote is not None:
            remote.close()
        raise
    damaged = sweep_store.damaged()  # chunks recorded as done whose data fails its checksum
    sweep_store.forget(list(damaged))
    repaired = tuple(sorted(damaged.items()))
    pending = sweep_store.pending()
    total = study.n_chunks
    skipped = total - len(pending)
    if progress is not None:
        progress(skipped, total)
    if not pending:
        if remote is not None:
            remote.close()
        return SweepReport(sweep_store.path, total, skipped, 0, 0, study.steps, 0.0, 0, repaired)
    cluster = None
    try:
        if scheduler is None:
            cluster = _local_cluster(workers, in_process=releases_gil(study))
            client = Client(cluster)
        else:
            client = remote if remote is not None else reach(scheduler)
        try:
            try:
                client.wait_for_workers(1, timeout=float(connect_timeout))
            except TimeoutError as err:
                raise ClusterError(
                    f"the Dask scheduler at {client.scheduler.address} has no workers after {connect_timeout:g} s"
                ) from err
            workers_info = client.scheduler_info().get("workers", {})
            n_workers = len(workers_info)
            n_threads = sum(int(w.get("nthreads", 1)) for w in workers_info.values())
            description = {**study.description(), "_id": study.study_id}
            # import the library on every worker now: part of starting, not of computing
            client.run(_warm_up)
            start = time.perf_counter()
            futures = {}
            for index in pending:
                key = f"twolink-sweep-{study.study_id[:16]}-{'-'.join(map(str, index))}"
                future = client.submit(run_chunk_task, description, index, key=key, retries=retries, pure=False)
                futures[future] = index
            done = skipped
            points = 0
            compute_seconds = store_seconds = 0.0
            try:
                for future in as_completed(list(futures)):
                    index = futures.pop(future)  # dropped once stored: Dask frees its result
                    try:
                        arrays, task_seconds = future.result()
                    except TwoLinkError:
                        raise
                    except Exception as err:
                        name = type(err).__name__
                        raise ClusterError(f"chunk {index} failed on the cluster ({name}: {err})") from err
                    compute_seconds += task_seconds
                    written = time.perf_counter()
                    sweep_store.write_chunk(index, arrays)
                    store_seconds += time.perf_counter() - written
                    points += int(np.prod([s.stop - s.start for s in study.region(index)]))
                    done += 1
                    if progress is not None:
                        progress(done, total)
            finally:
                for future in futures:
                    if not future.done():
                        future.cancel()
            seconds = time.perf_counter() - start
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()
    return SweepReport(sweep_store.path, total, skipped, len(pending), points, study.steps, seconds, n_workers,
                       repaired, n_threads, compute_seconds, store_seconds)
