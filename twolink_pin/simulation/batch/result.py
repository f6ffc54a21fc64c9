"""The result of :func:`~twolink_pin.simulation.batch.simulate_batch`: samples of B motions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ...checks import FloatArray
from ...model.energy import Energy


def _frozen(x: np.ndarray) -> np.ndarray:
    x.setflags(write=False)
    return x


@dataclass(frozen=True)
class BatchTrajectory:
    """Samples of ``B`` motions of one arm, integrated with a fixed step or (``"dop853"``) adaptively.

    Shapes (S samples, B motions, nv joints), arrays read-only:
    ``t (S,)`` [s]; ``q (S, B, nv)`` [rad]; ``v (S, B, nv)`` [rad/s];
    ``energy``: an :class:`~twolink_pin.model.energy.Energy` of ``(S, B)`` arrays [J];
    ``dissipated (S, B)``: energy taken out by damping since t = 0 [J] (zeros without
    damping); ``work (S, B)``: work done by the input torque since t = 0 [J] (zeros
    without one); ``finite (B,)``: False for a motion whose state became non-finite (its
    samples from then on are NaN or inf).

    Attributes:
        joint_names: Columns of ``q`` and ``v``.
        method: The fixed-step integrator (see :data:`~twolink_pin.simulation.batch.INTEGRATORS`).
        order: Its global order of accuracy.
        dt: The step [s] (NaN for an adaptive method).
        steps: Number of steps from 0 to ``t[-1]`` (adaptive: the most any motion took; 0 where not counted).
        backend: ``"compiled"``, ``"closed-form"`` or ``"pinocchio"``.
        threads: Threads the backend used.
        chunk_size: Motions integrated together.
        source: Where the arm came from.
        nfev: Adaptive methods: evaluations of each motion ``(B,)``; else ``None``.
        status: Adaptive methods: each motion's outcome (``"finished"``, ``"non-finite"``,
            ``"step size too small"``, ``"work limit (max_nfev)"``); else ``None``.
        rtol: Adaptive methods: the relative tolerance; else ``None``.
        atol: Adaptive methods: the absolute tolerance; else ``None``.
    """

    t: FloatArray
    q: FloatArray
    v: FloatArray
    energy: Energy
    dissipated: FloatArray
    work: FloatArray
    finite: NDArray[np.bool_]
    joint_names: tuple[str, ...]
    method: str
    order: int
    dt: float
    steps: int
    backend: str
    threads: int
    chunk_size: int
    source: str
    nfev: NDArray[np.int64] | None = None
    status: tuple[str, ...] | None = None
    rtol: float | None = None
    atol: float | None = None

    def __post_init__(self) -> None:
        for name in ("t", "q", "v", "dissipated", "work", "finite"):
            _frozen(getattr(self, name))
        for e in self.energy:
            _frozen(np.asarray(e))
        if self.nfev is not None:
            _frozen(self.nfev)

    @property
    def batch_size(self) -> int:
        """Number of motions B."""
        return self.q.shape[1]

    @property
    def nv(self) -> int:
        """Number of joints nv."""
        return self.q.shape[2]

    def __len__(self) -> int:
        return self.t.shape[0]

    @property
    def success(self) -> bool:
        """True when every motion stayed finite."""
        return bool(np.all(self.finite))

    def energy_balance(self) -> FloatArray:
        """``E(t) + dissipated(t) - work(t) - E(0)`` [J], shape ``(S, B)``: zero for exact integration."""
        total = np.asarray(self.energy.total)
        return total + self.dissipated - self.work - total[0]

    def energy_drift(self) -> FloatArray:
        """Per motion, ``max_t |energy_balance| / max(|E(0)|, max_t T)``, shape ``(B,)``."""
        total, kinetic = np.asarray(self.energy.total), np.asarray(self.energy.kinetic)
        scale = np.maximum(np.abs(total[0]), np.max(np.abs(kinetic), axis=0))
        return np.max(np.abs(self.energy_balance()), axis=0) / np.maximum(scale, 1e-300)

    def final_state(self) -> tuple[FloatArray, FloatArray]:
        """``(q, v)`` at ``t[-1]``, each ``(B, nv)``."""
        return self.q[-1], self.v[-1]
