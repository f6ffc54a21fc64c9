r"""The energy record shared by the arm, the closed form and recorded trajectories.

Gravity convention
------------------
:attr:`Energy.gravity` is the gravitational potential of the bodies the joints move,

.. math:: V(q) = -\sum_{i=1}^{n} m_i \, g \cdot c_i(q),

with :math:`m_i` the mass and :math:`c_i` the world position [m] of the centre of mass of
the body joint :math:`i` moves (its link with the links fixed to it merged), and
:math:`g = (0, 0, -g)` [m/s^2]: zero at the height of the world origin.  This is
Pinocchio's convention (``computePotentialEnergy``).  Bodies welded to the world (the
root link and every link fixed to it) are not counted: they never move, so they add a
constant and change no force.  Drake counts them too (for iiwa14 the difference is
3.43 J); :meth:`Energy.with_welded_bodies` gives the energies in that convention,
adding :func:`welded_gravity_energy`.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Protocol, TypeVar

import numpy as np

T = TypeVar("T", float, np.ndarray)


class ArmLike(Protocol):
    """What the welded-body energy needs of an :class:`~twolink_pin.model.arm.Arm` (its
    Pinocchio model, gravity set); a protocol, so this module does not import the arm's."""

    @property
    def model(self) -> Any:  # pinocchio.Model
        """The Pinocchio model."""
        ...


def welded_gravity_energy(arm: ArmLike) -> float:
    """The gravitational potential [J] of the bodies welded to the world.

    ``-m0 g . c0`` for the root link and the links fixed to it (mass ``m0`` [kg], centre
    of mass ``c0`` [m] in the world frame, as Pinocchio merges them into its universe
    body); a constant, 0 when they carry no mass.  :attr:`Energy.gravity` leaves it out;
    Drake's energy includes it.
    """
    welded = arm.model.inertias[0]
    g = np.asarray(arm.model.gravity.linear, dtype=float)
    return float(-welded.mass * (g @ np.asarray(welded.lever, dtype=float))) + 0.0  # + 0.0: no -0.0


class Energy(NamedTuple):
    """Energies of the arm [J].

    Entries are floats for one state and ``(N,)`` arrays for a trajectory.

    Attributes:
        kinetic: T = 1/2 v^T M(q) v.
        gravity: Gravitational potential V of the bodies the joints move (zero at the
            height of the world origin; bodies welded to the world are not counted,
            Pinocchio's convention: see the module docstring and
            :meth:`with_welded_bodies` for Drake's).
        spring: Elastic energy U = 1/2 sum k_i (q_i - q0_i)^2.
        total: E = T + V + U.
    """

    kinetic: float | np.ndarray
    gravity: float | np.ndarray
    spring: float | np.ndarray
    total: float | np.ndarray

    def with_welded_bodies(self, arm: ArmLike) -> Energy:
        """These energies in Drake's convention: :attr:`gravity` and :attr:`total` count
        the bodies welded to ``arm``'s world too (plus :func:`welded_gravity_energy`)."""
        offset = welded_gravity_energy(arm)
        return Energy(self.kinetic, self.gravity + offset, self.spring, self.total + offset)
