"""What a batch may ask of the machine, checked before anything is allocated: threads
against the cores, output arrays against the memory available."""

from __future__ import annotations

import os

from ...errors import StateError

#: Threads a batch may ask for, per core this process may use: more only add switching.
THREADS_PER_CORE = 4
#: Fraction of the memory available now that a batch's output arrays may take.
MEMORY_FRACTION = 0.8
#: Floats per sample and motion beside the ``2 nv`` of q and v: 4 energies, dissipated, work.
_EXTRA_FLOATS = 6


def cores() -> int:
    """Cores this process may run on (``os.sched_getaffinity`` where available)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def check_threads(threads: object) -> int | None:
    """``threads``: ``None`` or an integer in [1, :data:`THREADS_PER_CORE` x cores]."""
    import numpy as np

    if threads is None:
        return None
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
        raise StateError(f"threads must be an integer >= 1, got {threads!r}", name="threads", value=threads)
    top = THREADS_PER_CORE * cores()
    if threads > top:
        raise StateError(f"threads = {threads} is more than {THREADS_PER_CORE} per core of the {cores()} this "
                         f"process may use (at most {top})", name="threads", value=threads)
    return int(threads)


def available_memory() -> int | None:
    """Bytes of memory available now (Linux ``MemAvailable``), or ``None`` when unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as info:
            for line in info:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError, AttributeError):
        return None


def output_bytes(samples: int, batch: int, nv: int) -> int:
    """Bytes of a batch's output arrays: S samples x B motions x (2 nv + 6) floats."""
    return int(samples) * int(batch) * (2 * int(nv) + _EXTRA_FLOATS) * 8


def check_output_memory(samples: int, batch: int, nv: int) -> None:
    """Refuse a batch whose output arrays would not fit in :data:`MEMORY_FRACTION` of the memory available."""
    need = output_bytes(samples, batch, nv)
    free = available_memory()
    if free is not None and need > MEMORY_FRACTION * free:
        raise StateError(
            f"samples = {samples} x {batch} motions x {nv} joints needs {need / 2**30:.3g} GiB of output arrays, "
            f"more than {MEMORY_FRACTION:.0%} of the {free / 2**30:.3g} GiB available: fewer samples or motions, "
            "or several batches", name="samples", value=samples)
