"""The energy record shared by the arm, the closed form and recorded trajectories."""

from __future__ import annotations

from typing import NamedTuple, TypeVar

import numpy as np

T = TypeVar("T", float, np.ndarray)


class Energy(NamedTuple):
    """Energies of the arm [J].

    Entries are floats for one state and ``(N,)`` arrays for a trajectory.

    Attributes:
        kinetic: T = 1/2 v^T M(q) v.
        gravity: Gravitational potential V (zero at the height of the world origin).
        spring: Elastic energy U = 1/2 sum k_i (q_i - q0_i)^2.
        total: E = T + V + U.
    """

    kinetic: float | np.ndarray
    gravity: float | np.ndarray
    spring: float | np.ndarray
    total: float | np.ndarray
