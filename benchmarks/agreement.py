"""The check every benchmark makes first: do the engines compute the same dynamics?"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from twolink_pin.model.arm import Arm
from twolink_pin.reference import closed_form

from .mjcf import import_mujoco

if TYPE_CHECKING:
    import mujoco  # no type information: its names are Any to mypy

#: Largest relative disagreement accepted as "the same dynamics" (rounding is ~1e-14).
AGREEMENT_TOLERANCE = 1e-9


def random_states(nv: int, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` seeded states ``q [rad], v [rad/s]`` and accelerations ``a [rad/s^2]``, each ``(n, nv)``."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.5, 1.5, (n, nv)), rng.uniform(-2.0, 2.0, (n, nv)), rng.uniform(-3.0, 3.0, (n, nv))


def full_mass_matrix(
    mujoco: ModuleType, model: mujoco.MjModel, data: mujoco.MjData, out: np.ndarray
) -> np.ndarray:
    """MuJoCo's dense mass matrix after ``mj_forward`` (MuJoCo >= 3.3 takes ``data``, older ``data.qM``)."""
    try:
        mujoco.mj_fullM(model, data, out)
    except TypeError:  # pragma: no cover - older MuJoCo
        mujoco.mj_fullM(model, out, data.qM)
    return out


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def dynamics_agreement(arm: Arm, mj_model: mujoco.MjModel, n: int = 8) -> dict[str, float | bool]:
    """Largest relative differences between Pinocchio (the :class:`Arm`), MuJoCo and, for the
    two-link arm, the closed form: forward dynamics, inverse dynamics, mass matrix."""
    mujoco = import_mujoco()
    data = mujoco.MjData(mj_model)
    qs, vs, accs = random_states(arm.nv, n)
    out = {"forward_dynamics": 0.0, "inverse_dynamics": 0.0, "mass_matrix": 0.0}
    if arm.parameters is not None:
        out.update({"closed_form_forward_dynamics": 0.0, "closed_form_mass_matrix": 0.0})
    mass = np.zeros((arm.nv, arm.nv))
    for q, v, acc in zip(qs, vs, accs):
        data.qpos[:] = q
        data.qvel[:] = v
        mujoco.mj_forward(mj_model, data)
        a_pin = arm.forward_dynamics(q, v)
        m_pin = arm.mass_matrix(q)
        out["forward_dynamics"] = max(out["forward_dynamics"], _rel(np.array(data.qacc), a_pin))
        full_mass_matrix(mujoco, mj_model, data, mass)
        out["mass_matrix"] = max(out["mass_matrix"], _rel(mass, m_pin))
        data.qacc[:] = acc
        mujoco.mj_inverse(mj_model, data)
        out["inverse_dynamics"] = max(out["inverse_dynamics"],
                                      _rel(np.array(data.qfrc_inverse), arm.inverse_dynamics(q, v, acc)))
        if arm.parameters is not None:
            a_cf = closed_form.forward_dynamics(arm.parameters, q, v, stiffness=arm.stiffness,
                                                rest_angle=arm.rest_angles, damping=arm.damping)
            out["closed_form_forward_dynamics"] = max(out["closed_form_forward_dynamics"], _rel(a_cf, a_pin))
            out["closed_form_mass_matrix"] = max(out["closed_form_mass_matrix"],
                                                 _rel(closed_form.mass_matrix(arm.parameters, q), m_pin))
    out["agree"] = bool(max(v for v in out.values()) <= AGREEMENT_TOLERANCE)
    out["tolerance"] = AGREEMENT_TOLERANCE
    return out
