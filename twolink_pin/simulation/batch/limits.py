"""What a batch may ask of the machine, checked before anything is allocated: threads
against the cores, output arrays against the memory available."""

from __future__ import annotations

import os

from ...errors import StateError
from ...work import check_work

#: Threads a batch may ask for, per core this process may use: more only add switching.
THREADS_PER_CORE = 4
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


def output_bytes(samples: int, batch: int, nv: int) -> int:
    """Bytes of a batch's output arrays: S samples x B motions x (2 nv + 6) floats."""
    return int(samples) * int(batch) * (2 * int(nv) + _EXTRA_FLOATS) * 8


def check_output_memory(samples: int, batch: int, nv: int) -> None:
    """Refuse a batch whose output arrays would not fit in the memory available (:func:`~.work.check_work`)."""
    check_work(f"{batch} motions x {nv} joints", name="samples", value=samples,
               nbytes=output_bytes(samples, batch, nv))
