"""Many motions of one arm at once: fixed-step integration over a batch of states.

:func:`simulate_batch` integrates ``B`` motions with a fixed-step method of
:data:`INTEGRATORS` on one of two backends (the two-link closed form, or Pinocchio's
parallel ABA for any arm) and returns a :class:`BatchTrajectory`.
"""

from .backends import BACKENDS, ClosedFormBackend, PinocchioBackend, default_threads, make_backend
from .chunking import chunk_rows
from .engine import Observer, simulate_batch
from .integrators import INTEGRATORS, Integrator
from .result import BatchTrajectory

__all__ = [
    "BACKENDS",
    "INTEGRATORS",
    "BatchTrajectory",
    "ClosedFormBackend",
    "Integrator",
    "Observer",
    "PinocchioBackend",
    "chunk_rows",
    "default_threads",
    "make_backend",
    "simulate_batch",
]
