"""Sections 3 and 4: batched throughput and thread scaling, and the memory of a
million motions.

Throughput is motion-steps per second: B motions times N fixed RK4 steps of dt = 1 ms
divided by the wall time.  The contenders run the same arm (the two-link arm with
springs and damping), the same integrator (classical RK4), the same dt and the same
threads: :func:`twolink_pin.simulate_batch` on the compiled kernels, on the NumPy closed
form and on Pinocchio's ``abaInParallel``, and ``mujoco.rollout``.  Before any speed, the final states of the
three are compared; a contender that ends elsewhere is reported, not timed.
"""

from __future__ import annotations

import functools
import json
import statistics
import subprocess
import sys
from collections.abc import Callable
from typing import Any

import numba
import numpy as np

from twolink_pin import simulate_batch
from twolink_pin.model.arm import Arm
from twolink_pin.simulation.batch import default_threads

from .agreement import AGREEMENT_TOLERANCE
from .arms import bench_arm
from .mjcf import import_mujoco, mujoco_model
from .timing import profile_top, wall

DT = 1e-3  # [s]
ENGINES = ("compiled", "closed-form", "pinocchio", "mujoco rollout")

FinalState = tuple[np.ndarray, np.ndarray]  # q [rad], v [rad/s], each (B, nv)
#: ``(q0, v0, steps) -> (q, v)`` after ``steps`` RK4 steps of :data:`DT`.
Contender = Callable[[np.ndarray, np.ndarray, int], FinalState]


def _initial_states(b: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.5, 1.5, (b, 2)), rng.uniform(-1.0, 1.0, (b, 2))


class MujocoRollout:
    """``mujoco.rollout`` of the arm from ``(B, nv)`` initial states, returning final ``q, v``."""

    def __init__(self, arm: Arm, dt: float = DT) -> None:
        self.mujoco = import_mujoco()
        from mujoco import rollout

        self.rollout = rollout
        self.model = mujoco_model(arm, dt=dt, integrator="rk4")
        self.nv = arm.nv
        mj = self.mujoco
        self.spec = mj.mjtState.mjSTATE_FULLPHYSICS
        data = mj.MjData(self.model)
        size = mj.mj_stateSize(self.model, self.spec)
        data.qpos[:] = np.arange(1, self.nv + 1) * 1000.0
        data.qvel[:] = -np.arange(1, self.nv + 1) * 1000.0
        probe = np.zeros(size)
        mj.mj_getState(self.model, data, probe, self.spec)
        self.q_index = [int(np.flatnonzero(probe == 1000.0 * (i + 1))[0]) for i in range(self.nv)]
        self.v_index = [int(np.flatnonzero(probe == -1000.0 * (i + 1))[0]) for i in range(self.nv)]
        mj.mj_resetData(self.model, data)
        self.template = np.zeros(size)
        mj.mj_getState(self.model, data, self.template, self.spec)

        self._pools: dict[int, tuple[Any, list[Any]]] = {}  # mujoco's Rollout and MjData (no type information)

    def run(self, q0: np.ndarray, v0: np.ndarray, steps: int, threads: int) -> tuple[np.ndarray, np.ndarray]:
        """Final ``q, v`` after ``steps`` RK4 steps; the thread pool and datas are made once per
        thread count and reused (MuJoCo's fastest use), the initial states are built each call."""
        if threads not in self._pools:
            self._pools[threads] = (self.rollout.Rollout(nthread=threads),
                                    [self.mujoco.MjData(self.model) for _ in range(threads)])
        pool, datas = self._pools[threads]
        x0 = np.tile(self.template, (q0.shape[0], 1))
        x0[:, self.q_index] = q0
        x0[:, self.v_index] = v0
        state, _ = pool.rollout(self.model, datas, x0, nstep=steps)
        final = state[:, -1, :]
        return final[:, self.q_index], final[:, self.v_index]

    def close(self) -> None:
        """Close every thread pool made by :meth:`run`."""
        for pool, _ in self._pools.values():
            pool.close()
        self._pools.clear()


#: Floating-point operations of one motion's RK4 step on the lanes, counted in
#: ``two_link._step_lane`` with RK4's weights (an FMA counts 2): 4 stages of 213 (3
#: ``lane_sincos`` of 48, the general form's 44, the torque's 12, the angles' 5, the
#: powers' 8), 60 for the stage states (every weight of the lower triangle applied, zeros
#: too) and 52 for the update (``q + h v`` and 4 weights on each of the 6 rows).
FLOPS_PER_RK4_STEP = 4 * (3 * 48 + 44 + 12 + 5 + 8) + 60 + 52
_CHAINS = 512  # independent FMA chains: 64 AVX-512 registers' worth, far past the latency


@numba.njit(fastmath={"contract"}, cache=False, nogil=True)
def _fma_chains(x: np.ndarray, rounds: int, width: int) -> None:
    for _ in range(rounds):
        for i in range(width):
            v = x[i]
            for _j in range(16):
                v = v * 0.999999 + 1e-7
            x[i] = v


def peak_gflops(threads: int, seconds: float = 0.3) -> float:
    """The machine's measured floating-point peak [GFLOP/s] on ``threads`` threads: each
    runs :data:`_CHAINS` independent chains of FMAs (vectorised by LLVM, as the lanes),
    the best of 3 runs of ``seconds``."""
    import concurrent.futures
    import time

    x = np.ones((threads, _CHAINS))
    _fma_chains(x[0], 1, _CHAINS)
    rounds = 1000
    best = 0.0
    with concurrent.futures.ThreadPoolExecutor(threads) as pool:
        for _ in range(3):
            start = time.perf_counter()
            list(pool.map(lambda row: _fma_chains(row, rounds, _CHAINS), list(x)))
            elapsed = time.perf_counter() - start
            best = max(best, threads * rounds * _CHAINS * 16 * 2 / elapsed / 1e9)
            if elapsed < seconds:
                rounds = int(rounds * seconds / max(elapsed, 1e-6)) + 1
    return best


def _steps(b: int, quick: bool) -> int:
    return min(200, max(5, 40_000 // b)) if quick else min(1000, max(10, 400_000 // b))


def _contenders(arm: Arm, mj: MujocoRollout, threads: int) -> dict[str, Contender]:
    def ours(backend: str) -> Contender:
        def go(q0: np.ndarray, v0: np.ndarray, steps: int) -> tuple[np.ndarray, np.ndarray]:
            r = simulate_batch(arm, q0, v0, steps * DT, dt=DT, samples=2, backend=backend, threads=threads,
                               progress=False)
            return r.q[-1], r.v[-1]
        return go

    return {
        "compiled": ours("compiled"),
        "closed-form": ours("closed-form"),
        "pinocchio": ours("pinocchio"),
        "mujoco rollout": lambda q0, v0, steps: mj.run(q0, v0, steps, threads),
    }


def _measure(arm: Arm, mj: MujocoRollout, b: int, steps: int, threads: int, repeats: int,
             engines: tuple[str, ...] = ENGINES) -> dict[str, object]:
    q0, v0 = _initial_states(b)
    contenders = _contenders(arm, mj, threads)
    finals: dict[str, FinalState] = {}
    times: dict[str, list[float]] = {name: [] for name in engines}
    for _ in range(repeats):  # interleaved, so that a change of the machine's load hits every contender
        for name in engines:
            seconds, finals[name] = wall(functools.partial(contenders[name], q0, v0, steps), repeats=1)
            times[name].append(seconds)
    rates: dict[str, float | None] = {name: b * steps / statistics.median(times[name]) for name in engines}
    base = finals["mujoco rollout"] if "mujoco rollout" in finals else next(iter(finals.values()))
    scale = max(1.0, float(np.max(np.abs(base[1]))))
    disagreement = {}
    for name, (q, v) in finals.items():
        diff = float(max(np.max(np.abs(q - base[0])), np.max(np.abs(v - base[1]))) / scale)
        disagreement[name] = diff
        if not diff <= AGREEMENT_TOLERANCE:
            rates[name] = None  # a contender that ends elsewhere gets no speed
    return {"B": b, "steps": steps, "threads": threads, "motion_steps_per_second": rates,
            "final_state_disagreement": disagreement}


def run_throughput(*, quick: bool) -> dict[str, object]:
    """Section 3: motion-steps/s for B from 1 to 100 000 on all cores."""
    arm = bench_arm("two-link")
    mj = MujocoRollout(arm)
    threads = default_threads()
    sizes = (1, 100, 2000) if quick else (1, 10, 100, 1000, 2000, 10_000, 100_000)
    try:
        rows = [_measure(arm, mj, b, _steps(b, quick), threads, 5 if b == 2000 else 3 if b <= 10_000 else 1)
                for b in sizes]
    finally:
        mj.close()
    return {"arm": "two-link", "integrator": "rk4", "dt": DT, "threads": threads, "rows": rows,
            "peak_gflops": peak_gflops(threads), "flops_per_motion_step": FLOPS_PER_RK4_STEP}


def run_threads(*, quick: bool) -> dict[str, object]:
    """Section 4: both backends and MuJoCo's rollout on 1 thread and on all cores."""
    arm = bench_arm("two-link")
    mj = MujocoRollout(arm)
    cores = default_threads()
    counts = sorted({1, cores})
    sizes = (2000,) if quick else (2000, 20_000)
    rows = []
    try:
        for b in sizes:
            for n in counts:
                rows.append(_measure(arm, mj, b, _steps(b, quick), n, 3))
    finally:
        mj.close()
    return {"arm": "two-link", "integrator": "rk4", "dt": DT, "cores": cores, "rows": rows}


def profile_batch(backend: str, b: int = 2000, steps: int = 100) -> list[dict[str, object]]:
    """Where the time of one batch run goes (for a missed target)."""
    arm = bench_arm("two-link")
    q0, v0 = _initial_states(b)
    return profile_top(lambda: simulate_batch(arm, q0, v0, steps * DT, dt=DT, backend=backend, progress=False))


_MEMORY_SCRIPT = """
import json, resource, sys, time
import numpy as np
from twolink_pin import simulate_batch
from twolink_pin.benchmarks.arms import bench_arm
b, steps = int(sys.argv[1]), int(sys.argv[2])
arm = bench_arm("two-link")
rng = np.random.default_rng(0)
q0 = rng.uniform(-1.5, 1.5, (b, 2)); v0 = np.zeros((b, 2))
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
start = time.perf_counter()
r = simulate_batch(arm, q0, v0, steps * 1e-3, dt=1e-3, samples=2, progress=False)
seconds = time.perf_counter() - start
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"B": b, "steps": steps, "samples": 2, "backend": r.backend, "chunk_size": r.chunk_size,
                  "baseline_rss_mib": base / 1024, "peak_rss_mib": peak / 1024, "seconds": seconds,
                  "finite": bool(r.success)}))
"""


def run_memory(*, quick: bool) -> dict[str, object]:
    """Peak resident memory of a million two-link motions with S = 2 (in a fresh process)."""
    b, steps = 1_000_000, (2 if quick else 10)
    done = subprocess.run([sys.executable, "-c", _MEMORY_SCRIPT, str(b), str(steps)], capture_output=True,
                          text=True, timeout=600, check=False)
    if done.returncode != 0:
        return {"B": b, "steps": steps, "error": done.stderr.strip().splitlines()[-1:]}
    out = json.loads(done.stdout.strip().splitlines()[-1])
    out["inputs_and_outputs_mib"] = (2 * b * 2 * 8 + 2 * 2 * b * 2 * 8 + 5 * 2 * b * 8) / 2**20
    return out
