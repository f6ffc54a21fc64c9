"""Section 1: per-call cost of forward dynamics, inverse dynamics and the mass matrix.

For each arm: Pinocchio's ``aba``, ``rnea`` and ``crba`` as called from Python, the
library's :class:`~twolink_pin.Arm` methods (input checks, springs and damping
included), the closed form (two-link arm: one state, and per state in a batch), and
MuJoCo: ``mj_forward`` (its whole pipeline, which ends in the accelerations),
``mj_inverse``, and ``mj_kinematics + mj_comPos + mj_crb`` for the mass matrix.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from twolink_pin.reference import closed_form

from .agreement import dynamics_agreement, random_states
from .arms import bench_arm
from .mjcf import import_mujoco, mujoco_model
from .timing import per_call

BATCH = 10_000  # states per batched call, reported per state


def run(arm_names: tuple[str, ...], *, budget: float) -> list[dict[str, object]]:
    """One record per arm: ``nv``, the agreement check and ``timings`` [us per call] by quantity and engine."""
    mujoco = import_mujoco()
    records = []
    for name in arm_names:
        arm = bench_arm(name)
        mj = mujoco_model(arm)
        agreement = dynamics_agreement(arm, mj)
        record: dict[str, object] = {"arm": name, "nv": arm.nv, "agreement": agreement}
        if not agreement["agree"]:
            record["timings"] = None
            record["note"] = "engines disagree: no speed reported"
            records.append(record)
            continue
        q, v, a = (x[0] for x in random_states(arm.nv, 1, seed=1))
        tau = arm.spring_torque(q) + arm.damping_torque(v)
        model, data = arm.model, arm.model.createData()
        mjd = mujoco.MjData(mj)
        mjd.qpos[:] = q
        mjd.qvel[:] = v
        mujoco.mj_forward(mj, mjd)
        mjd.qacc[:] = a

        def crb() -> None:
            mujoco.mj_kinematics(mj, mjd)
            mujoco.mj_comPos(mj, mjd)
            mujoco.mj_crb(mj, mjd)

        def timed(fn: Callable[[], object]) -> float:
            return per_call(fn, budget=budget) * 1e6

        t: dict[str, dict[str, float]] = {
            "forward_dynamics": {
                "pinocchio aba": timed(lambda: pin.aba(model, data, q, v, tau)),
                "twolink Arm.forward_dynamics": timed(lambda: arm.forward_dynamics(q, v)),
                "mujoco mj_forward": timed(lambda: mujoco.mj_forward(mj, mjd)),
            },
            "inverse_dynamics": {
                "pinocchio rnea": timed(lambda: pin.rnea(model, data, q, v, a)),
                "twolink Arm.inverse_dynamics": timed(lambda: arm.inverse_dynamics(q, v, a)),
                "mujoco mj_inverse": timed(lambda: mujoco.mj_inverse(mj, mjd)),
            },
            "mass_matrix": {
                "pinocchio crba": timed(lambda: pin.crba(model, data, q)),
                "twolink Arm.mass_matrix": timed(lambda: arm.mass_matrix(q)),
                "mujoco kinematics+comPos+crb": timed(crb),
            },
        }
        qb, vb, ab = random_states(arm.nv, BATCH, seed=2)
        pool = pin.ModelPool(model, 1)
        zeros = np.zeros((arm.nv, BATCH), order="F")
        out = np.zeros((arm.nv, BATCH), order="F")
        qt, vt = np.asfortranarray(qb.T), np.asfortranarray(vb.T)
        t["forward_dynamics"]["pinocchio abaInParallel, per state of 10^4, 1 thread"] = (
            timed(lambda: pin.abaInParallel(1, pool, qt, vt, zeros, out)) / BATCH)
        if arm.parameters is not None:
            p, k, r, d = arm.parameters, arm.stiffness, arm.rest_angles, arm.damping
            t["forward_dynamics"]["closed form, 1 state"] = timed(
                lambda: closed_form.forward_dynamics(p, q, v, stiffness=k, rest_angle=r, damping=d))
            t["forward_dynamics"]["closed form, per state of 10^4"] = timed(
                lambda: closed_form.forward_dynamics(p, qb, vb, stiffness=k, rest_angle=r, damping=d)) / BATCH
            t["inverse_dynamics"]["closed form, 1 state"] = timed(
                lambda: closed_form.inverse_dynamics(p, q, v, a, stiffness=k, rest_angle=r, damping=d))
            t["inverse_dynamics"]["closed form, per state of 10^4"] = timed(
                lambda: closed_form.inverse_dynamics(p, qb, vb, ab, stiffness=k, rest_angle=r, damping=d)) / BATCH
            t["mass_matrix"]["closed form, 1 state"] = timed(lambda: closed_form.mass_matrix(p, q))
            t["mass_matrix"]["closed form, per state of 10^4"] = timed(lambda: closed_form.mass_matrix(p, qb)) / BATCH
        record["timings_us"] = t
        records.append(record)
    return records
