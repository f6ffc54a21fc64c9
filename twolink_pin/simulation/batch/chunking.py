"""Splitting a batch into chunks whose working arrays fit a memory budget.

The integrator keeps, per motion of a chunk, the state and the stages of the method
(RK4: four accelerations and three intermediate states) plus the backend's temporaries:
about :data:`WORK_ARRAYS_PER_JOINT` float64 values per joint.  The outputs
(``S x B x nv`` samples) are allocated once for the whole batch and are not part of
the budget.
"""

from __future__ import annotations

from collections.abc import Iterator

#: Working memory aimed at for one chunk [bytes]: small enough for the arrays of a step to
#: stay in the CPU's caches (4096 two-link motions; larger chunks measured up to 2x slower
#: per motion-step with the NumPy closed form), large enough that NumPy's per-call
#: overhead is spread over many motions.
DEFAULT_CHUNK_BYTES = 2 * 2**20

#: float64 working values per motion and joint (RK4 stages and backend temporaries).
WORK_ARRAYS_PER_JOINT = 32


def chunk_rows(nv: int, budget_bytes: int = DEFAULT_CHUNK_BYTES) -> int:
    """Motions per chunk so that the working arrays take about ``budget_bytes``."""
    return max(1, int(budget_bytes // (8 * WORK_ARRAYS_PER_JOINT * max(1, nv))))


def chunks(total: int, rows: int) -> Iterator[slice]:
    """Consecutive slices of at most ``rows`` rows covering ``range(total)``."""
    for start in range(0, total, rows):
        yield slice(start, min(total, start + rows))
