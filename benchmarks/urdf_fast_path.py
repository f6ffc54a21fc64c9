"""Section 7: the paper's arm read from its URDF against the same arm built from
:class:`~twolink_pin.TwoLinkParameters`, on the same work, in one run.

``urdf/twolink_springs.urdf`` is ``TwoLinkParameters.paper("printed")`` with its springs at
g = 9.81 m/s^2: the same model, so it must run as fast.  Timed: ``simulate_batch`` (RK4,
dt 1 ms, B = 2000 motions, 1 s; B = 200 with --quick) and one ``simulate`` (10 s from the
paper's start, rtol 1e-10), each the median of five runs after a warm-up, the two arms
timed in turn (a shared machine's load then falls on both); the two arms' results must
agree (final states within 1e-9) before any ratio is reported.
"""

from __future__ import annotations

import math
import statistics
import time
from typing import Any

import numpy as np

from twolink_pin import Spring, TwoLinkParameters, load_arm, simulate, simulate_batch
from twolink_pin.reproduce.shipped import shipped_urdf_path

T_BATCH, DT, T_MOTION, RTOL = 1.0, 1e-3, 10.0, 1e-10  # [s], [s], [s], relative
Q0, V0 = (math.pi / 3, math.pi / 4), (0.0, 0.0)  # [rad], [rad/s]
AGREEMENT = 1e-9  # [rad, rad/s]
REPEATS = 5


def arms() -> dict[str, Any]:
    """The URDF arm and the parameter-built arm it describes."""
    return {"urdf": load_arm(shipped_urdf_path("twolink_springs.urdf")),
            "parameters": load_arm(TwoLinkParameters.paper("printed"),
                                   springs=[Spring(40.0, math.pi / 2), Spring(15.0, 0.0)], gravity=9.81)}


def run(*, quick: bool, repeats: int = REPEATS) -> dict[str, Any]:
    """Seconds of each arm on the batch and on the one motion, their ratios and agreement."""
    b = 200 if quick else 2000
    rng = np.random.default_rng(8)
    q0 = rng.uniform(-math.pi, math.pi, (b, 2))
    v0 = np.zeros((b, 2))
    built = arms()

    def batch(arm: Any) -> np.ndarray:
        run = simulate_batch(arm, q0, v0, T_BATCH, dt=DT, samples=2, method="rk4", progress=False)
        return np.concatenate([run.q[-1], run.v[-1]], axis=1)

    def motion(arm: Any) -> np.ndarray:
        tr = simulate(arm, Q0, V0, T_MOTION, rtol=RTOL, atol=RTOL, samples=2)
        return np.concatenate([tr.q[-1], tr.v[-1]])

    seconds: dict[str, dict[str, float]] = {}
    finals: dict[str, dict[str, np.ndarray]] = {}
    for kind, fn in (("batch", batch), ("motion", motion)):
        times: dict[str, list[float]] = {name: [] for name in built}
        finals[kind] = {name: fn(arm) for name, arm in built.items()}  # warm-up: loads (or compiles) the kernels
        for _ in range(repeats):  # the two arms in turn, so that a shared machine's load falls on both
            for name, arm in built.items():
                start = time.perf_counter()
                fn(arm)
                times[name].append(time.perf_counter() - start)
        seconds[kind] = {name: statistics.median(t) for name, t in times.items()}
    disagreement = {kind: float(np.max(np.abs(finals[kind]["urdf"] - finals[kind]["parameters"]))) for kind in finals}
    agree = all(d <= AGREEMENT for d in disagreement.values())
    ratio = {kind: seconds[kind]["urdf"] / seconds[kind]["parameters"] if agree else None for kind in seconds}
    return {"B": b, "t_batch": T_BATCH, "dt": DT, "t_motion": T_MOTION, "rtol": RTOL, "repeats": repeats,
            "paths": {name: getattr(arm, "fast_path", "compiled" if arm.is_planar_two_link else "pinocchio")
                      for name, arm in built.items()},
            "seconds": seconds, "disagreement": disagreement, "agree": agree, "ratio": ratio}
