"""Section 2: work-precision of one motion, the paper's run.

The paper's Section 5 run: the arm as printed (I = 1 kg m^2), no springs, from
q = (pi/3, pi/4), v = 0, for 10 s.  The error of a run is the largest absolute error of
its final state (q [rad] and v [rad/s]) against a reference from SciPy's DOP853 at
rtol = atol = 1e-14 (its uncertainty, the difference to a run at 1e-13, is reported).
Our side: :func:`twolink_pin.simulation.motion.simulate` (SciPy on Pinocchio's ABA) over a
range of tolerances.  MuJoCo's side: its Python step loop (``mj_step`` N times) with
RK4 and with (semi-implicit) Euler over a range of steps.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from twolink_pin import TwoLinkParameters, load_arm
from twolink_pin.simulation.motion import simulate
from twolink_pin.simulation.trajectory import Trajectory

from .agreement import dynamics_agreement
from .mjcf import import_mujoco, mujoco_model
from .timing import profile_top, wall

T_FINAL = 10.0  # [s]
Q0 = (math.pi / 3.0, math.pi / 4.0)  # [rad]
TARGET_ERROR = 1e-8


def _final(traj: Trajectory) -> np.ndarray:
    return np.concatenate([traj.q[-1], traj.v[-1]])


def run(*, quick: bool) -> dict[str, object]:
    """Reference, agreement, and ``runs``: one record per (engine, method, setting) with error and time."""
    mujoco = import_mujoco()
    arm = load_arm(TwoLinkParameters.paper("printed"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SciPy raises rtol 1e-14 to its floor of 2.2e-14 and says so
        reference = _final(simulate(arm, Q0, (0.0, 0.0), T_FINAL, samples=2, rtol=1e-14, atol=1e-14))
        check = _final(simulate(arm, Q0, (0.0, 0.0), T_FINAL, samples=2, rtol=1e-13, atol=1e-13))
    result: dict[str, object] = {
        "t_final": T_FINAL, "q0": list(Q0), "v0": [0.0, 0.0], "target_error": TARGET_ERROR,
        "reference": {"method": "DOP853", "rtol": 1e-14, "final_state": reference.tolist(),
                      "uncertainty": float(np.max(np.abs(check - reference)))},
    }
    mj = mujoco_model(arm)
    agreement = dynamics_agreement(arm, mj)
    result["agreement"] = agreement
    if not agreement["agree"]:
        result["runs"] = None
        result["note"] = "engines disagree: no work-precision reported"
        return result
    runs: list[dict[str, Any]] = []
    if quick:
        scipy_grid = {"DOP853": (1e-6, 1e-8, 1e-10, 3e-11, 1e-11), "RK45": (1e-6, 1e-8)}
        mj_grid = {"RK4": (1e-2, 2.5e-3, 2e-3, 1e-3, 5e-4), "Euler": (1e-3, 1e-4)}
        repeats = 1
    else:
        scipy_grid = {"DOP853": (1e-4, 1e-6, 1e-8, 1e-9, 1e-10, 3e-11, 1e-11, 1e-12),
                      "RK45": (1e-4, 1e-6, 1e-8, 1e-10), "LSODA": (1e-6, 1e-8, 1e-10),
                      "Radau": (1e-6, 1e-8, 1e-10)}
        mj_grid = {"RK4": (1e-2, 5e-3, 2.5e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4), "Euler": (1e-3, 1e-4, 1e-5)}
        repeats = 3
    for method, tols in scipy_grid.items():
        for tol in tols:
            seconds, traj = wall(lambda: simulate(arm, Q0, (0.0, 0.0), T_FINAL, samples=2, method=method,
                                                  rtol=tol, atol=tol), repeats=repeats)
            runs.append({"engine": "twolink simulate", "method": method, "setting": f"rtol={tol:g}",
                         "error": float(np.max(np.abs(_final(traj) - reference))), "seconds": seconds,
                         "nfev": traj.nfev})
    data = mujoco.MjData(mj)
    for method, dts in mj_grid.items():
        mj.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{method.upper()}")
        for dt in dts:
            steps = round(T_FINAL / dt)
            mj.opt.timestep = T_FINAL / steps

            def loop(steps: int = steps) -> np.ndarray:
                mujoco.mj_resetData(mj, data)
                data.qpos[:] = Q0
                for _ in range(steps):
                    mujoco.mj_step(mj, data)
                return np.concatenate([data.qpos, data.qvel])

            seconds, final = wall(loop, repeats=repeats)
            runs.append({"engine": "mujoco mj_step loop", "method": method, "setting": f"dt={dt:g}",
                         "error": float(np.max(np.abs(final - reference))), "seconds": seconds, "steps": steps})
    result["runs"] = runs
    best = at_target(runs, TARGET_ERROR)
    result["at_target"] = best
    ours = best["twolink simulate"]
    if ours is not None:  # where the time of our fastest run at the target goes
        method, tol = ours["method"], float(ours["setting"].split("=")[1])
        result["profile"] = profile_top(lambda: simulate(arm, Q0, (0.0, 0.0), T_FINAL, samples=2, method=method,
                                                         rtol=tol, atol=tol))
    return result


def at_target(runs: list[dict[str, Any]], target: float) -> dict[str, Any]:
    """The fastest measured run of each engine whose error is at most ``target``."""
    best: dict[str, Any] = {}
    for engine in ("twolink simulate", "mujoco mj_step loop"):
        ok = [r for r in runs if r["engine"] == engine and r["error"] <= target]
        best[engine] = min(ok, key=lambda r: r["seconds"]) if ok else None
    ours, theirs = best["twolink simulate"], best["mujoco mj_step loop"]
    best["speedup"] = (theirs["seconds"] / ours["seconds"]) if ours and theirs else None
    return best
