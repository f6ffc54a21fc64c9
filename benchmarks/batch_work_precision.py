"""Section 5: work-precision of a batch on any URDF (no closed form used).

B motions of T = 2 s from random starts (angles within +-1 rad, speeds within +-1
rad/s, seeded), of the two-link arm (through Pinocchio, backend ``"pinocchio"``) and of
ur5, both with springs and damping on every joint (:func:`.arms.bench_arm`).  The error
of a run is the largest absolute error over the batch of the final state (q [rad] and
v [rad/s]) against that engine's own converged solution of its own model: ours is
``simulate_batch(method="dop853")`` at rtol = atol = 1e-13, MuJoCo's the Richardson
extrapolation of its two finest timed RK4 runs, ``x(h/2) + (x(h/2) - x(h)) / 15``
(MuJoCo's MJCF differs from the URDF where an inertia is not physically realisable, so
each engine is held to its own model; the difference of the two references is
reported: it is tiny where the models agree).

Our side: ``simulate_batch(method="dop853", backend="pinocchio")`` over tolerances;
MuJoCo's: ``mujoco.rollout`` with RK4 over steps; both on all cores.  The target
compares the fastest run of each with error <= 1e-8.
"""

from __future__ import annotations

import functools
import warnings
from typing import Any

import numpy as np

from twolink_pin import simulate_batch
from twolink_pin.model.arm import Arm
from twolink_pin.simulation.batch import default_threads

from .arms import bench_arm
from .throughput import MujocoRollout
from .timing import profile_top, wall

T_FINAL = 2.0  # [s]
TARGET_ERROR = 1e-8


def _starts(b: int, nv: int, seed: int = 5) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, (b, nv)), rng.uniform(-1.0, 1.0, (b, nv))


def _ours(arm: Arm, q0: np.ndarray, v0: np.ndarray, tol: float, threads: int) -> tuple[np.ndarray, Any]:
    r = simulate_batch(arm, q0, v0, T_FINAL, method="dop853", rtol=tol, atol=tol, backend="pinocchio",
                       threads=threads, progress=False)
    return np.concatenate([r.q[-1], r.v[-1]], axis=1), r


def _theirs(arm: Arm, q0: np.ndarray, v0: np.ndarray, dt: float, threads: int) -> np.ndarray:
    steps = round(T_FINAL / dt)
    mj = MujocoRollout(arm, dt=T_FINAL / steps)
    try:
        q, v = mj.run(q0, v0, steps, threads)
    finally:
        mj.close()
    return np.concatenate([q, v], axis=1)


def run_arm(name: str, *, quick: bool) -> dict[str, Any]:
    """One arm's work-precision table and its fastest runs at the target."""
    arm = bench_arm(name)
    b = 200 if quick else 2000
    threads = default_threads()
    q0, v0 = _starts(b, arm.nv)
    tols = (1e-9, 1e-10, 3e-11) if quick else (1e-8, 1e-9, 1e-10, 3e-11, 1e-11)
    dts = (2e-3, 1e-3, 5e-4, 2.5e-4) if quick else (5e-3, 4e-3, 2.5e-3, 2e-3, 1e-3, 5e-4, 2.5e-4)
    repeats = 1 if quick else 3
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ours_ref, _ = _ours(arm, q0, v0, 1e-13, threads)
    coarse, fine = _theirs(arm, q0, v0, dts[-1] * 2, threads), _theirs(arm, q0, v0, dts[-1], threads)
    theirs_ref = fine + (fine - coarse) / 15.0  # RK4: error ~ h^4
    runs: list[dict[str, Any]] = []
    for tol in tols:
        seconds, (final, result) = wall(functools.partial(_ours, arm, q0, v0, tol, threads), repeats=repeats)
        runs.append({"engine": "twolink simulate_batch", "method": "dop853 (pinocchio)", "setting": f"rtol={tol:g}",
                     "error": float(np.max(np.abs(final - ours_ref))), "seconds": seconds,
                     "mean_nfev": float(np.mean(result.nfev))})
    for dt in dts:
        seconds, final = wall(functools.partial(_theirs, arm, q0, v0, dt, threads), repeats=repeats)
        runs.append({"engine": "mujoco rollout", "method": "RK4", "setting": f"dt={dt:g}",
                     "error": float(np.max(np.abs(final - theirs_ref))), "seconds": seconds,
                     "mean_nfev": 4.0 * round(T_FINAL / dt)})
    best: dict[str, Any] = {}
    for engine in ("twolink simulate_batch", "mujoco rollout"):
        ok = [r for r in runs if r["engine"] == engine and r["error"] <= TARGET_ERROR]
        best[engine] = min(ok, key=lambda r: r["seconds"]) if ok else None
    ours, theirs = best["twolink simulate_batch"], best["mujoco rollout"]
    out: dict[str, Any] = {
        "arm": name, "nv": arm.nv, "B": b, "t_final": T_FINAL, "threads": threads, "runs": runs,
        "reference_difference": float(np.max(np.abs(ours_ref - theirs_ref))),
        "at_target": best, "speedup": theirs["seconds"] / ours["seconds"] if ours and theirs else None,
    }
    if ours and not theirs:  # MuJoCo's finest step still misses: its time there bounds the ratio from below
        finest = min((r for r in runs if r["engine"] == "mujoco rollout"), key=lambda r: r["error"])
        out["speedup_lower_bound"] = {"ratio": finest["seconds"] / ours["seconds"], "mujoco": finest}
    if ours is not None:
        tol = float(ours["setting"].split("=")[1])
        out["profile"] = profile_top(lambda: _ours(arm, q0[: b // 4], v0[: b // 4], tol, threads))
    return out


def run(*, quick: bool) -> dict[str, object]:
    """Section 5 for the two-link arm through Pinocchio and for ur5."""
    return {"target_error": TARGET_ERROR, "arms": [run_arm(name, quick=quick) for name in ("two-link", "ur5")]}
