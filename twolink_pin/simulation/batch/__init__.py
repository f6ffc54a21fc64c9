"""Many motions of one arm at once: fixed-step integration over a batch of states.

:func:`simulate_batch` integrates ``B`` motions with a fixed-step method of
:data:`INTEGRATORS` on one of three backends (for the planar two-link chain the compiled
kernels, whole or one evaluation per stage; Pinocchio's parallel ABA for any arm) and returns a
:class:`BatchTrajectory`.  :class:`StepObserver` records flip times and peak velocities,
inside the compiled loop where that backend runs.
"""

from .backends import BACKENDS, ClosedFormBackend, CompiledBackend, PinocchioBackend, default_threads, make_backend
from .chunking import chunk_rows
from .engine import Observer, simulate_batch
from .integrators import INTEGRATORS, Integrator
from .observers import StepObserver
from .result import BatchTrajectory

__all__ = [
    "BACKENDS",
    "INTEGRATORS",
    "BatchTrajectory",
    "ClosedFormBackend",
    "CompiledBackend",
    "Integrator",
    "Observer",
    "PinocchioBackend",
    "StepObserver",
    "chunk_rows",
    "default_threads",
    "make_backend",
    "simulate_batch",
]
