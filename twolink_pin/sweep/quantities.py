r"""What a study keeps of each motion, and the step observer that measures it.

===================  =====================  ===================================================
keep                 stored arrays          meaning
===================  =====================  ===================================================
``final_state``      ``final_q`` (..., nv)  q(t_final) [rad]
                     ``final_v`` (..., nv)  q'(t_final) [rad/s]
``flip_time``        ``flip_time`` (..., 2) first time [s] link i points straight up while
                                            passing over the top; NaN if it never does
``peak_velocity``    ``peak_velocity``      max over the integration steps of \|q_i'\| [rad/s]
                     (..., nv)
``energy_drift``     ``energy_drift`` (...) max over the sample times of \|E(t) - E(0)\| [J]
===================  =====================  ===================================================

Flip times and peak velocities are measured by the step observer of the batch
integrator (:class:`twolink_pin.simulation.batch.observers.StepObserver`, re-exported here), which
the compiled backend runs inside its loop.  Without damping or input torque the
energy is conserved and ``energy_drift`` measures the integrator's error; with damping
it also holds the energy dissipated.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..simulation.batch.observers import TWO_PI, UP, StepObserver, absolute_angles

__all__ = ["QUANTITIES", "TWO_PI", "UP", "StepObserver", "StoredArray", "absolute_angles", "check_keep",
           "energy_drift", "stored_arrays"]


@dataclass(frozen=True)
class StoredArray:
    """One array a kept quantity writes: its name, trailing dimension, unit and meaning."""

    name: str
    trailing: str | None  # name of the per-joint/per-link trailing dimension, None for a scalar
    unit: str
    description: str


#: The quantities a study can keep, and the arrays each one writes.
QUANTITIES: dict[str, tuple[StoredArray, ...]] = {
    "final_state": (
        StoredArray("final_q", "joint", "rad", "joint angles at t_final"),
        StoredArray("final_v", "joint", "rad/s", "joint velocities at t_final"),
    ),
    "flip_time": (
        StoredArray("flip_time", "link", "s",
                    "first time the link passes over the top (absolute angle crosses pi/2 + 2 pi n); NaN: never"),
    ),
    "peak_velocity": (
        StoredArray("peak_velocity", "joint", "rad/s", "max |joint velocity| over the integration steps"),
    ),
    "energy_drift": (
        StoredArray("energy_drift", None, "J", "max |E(t) - E(0)| over the sample times"),
    ),
}


def check_keep(keep: Sequence[str]) -> tuple[str, ...]:
    """The kept quantities, validated and without repeats, in the order given."""
    out: list[str] = []
    for name in keep:
        if name not in QUANTITIES:
            raise ParameterError(
                f"--keep {name!r}: unknown quantity; expected some of {', '.join(QUANTITIES)}", name="keep", value=name
            )
        if name not in out:
            out.append(name)
    if not out:
        raise ParameterError(f"keep at least one quantity of {', '.join(QUANTITIES)}", name="keep")
    return tuple(out)


def stored_arrays(keep: Sequence[str]) -> tuple[StoredArray, ...]:
    """Every array the kept quantities write."""
    return tuple(a for name in keep for a in QUANTITIES[name])


def energy_drift(energies: np.ndarray) -> np.ndarray:
    """``max_s |E(t_s) - E(t_0)|`` [J] per motion from total energies ``(S, B)``."""
    energies = np.asarray(energies, dtype=float)
    return np.max(np.abs(energies - energies[0]), axis=0)
