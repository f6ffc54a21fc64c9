"""One task of a study: simulate the points of one chunk with
:func:`~twolink_pin.simulate_batch` and reduce each motion to the kept quantities."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .grid import region_shape
from .quantities import StepObserver, energy_drift, stored_arrays
from .study import Study


def compute_points(
    study: Study, values: dict[str, np.ndarray], n: int, *, threads: int | None = 1
) -> dict[str, np.ndarray]:
    """The kept arrays of ``n`` points given by ``values`` (variable -> ``(n,)``):
    ``{array name: (n,) or (n, nv)}``.  Points are grouped by arm and each group is one
    :func:`simulate_batch` call over the whole group."""
    from ..simulation.batch import simulate_batch

    nv = study.nv
    q0_all, v0_all = study.initial_states(values, n)
    out: dict[str, np.ndarray] = {}
    for array in stored_arrays(study.keep):
        out[array.name] = np.full((n,) if array.trailing is None else (n, nv), np.nan)
    need_observer = "flip_time" in study.keep or "peak_velocity" in study.keep
    samples = study.samples if "energy_drift" in study.keep else 2
    for arm, rows in study.arm_groups(values, n):
        q0, v0 = q0_all[rows], v0_all[rows]
        observer = (StepObserver(q0, v0, flips="flip_time" in study.keep, peaks="peak_velocity" in study.keep)
                    if need_observer else None)
        traj = simulate_batch(
            arm, q0, v0, study.t_final, dt=study.dt, method=study.method, samples=samples,
            threads=threads, backend=study.backend, observe=observer, progress=False,
        )
        if "final_state" in study.keep:
            out["final_q"][rows] = traj.q[-1]
            out["final_v"][rows] = traj.v[-1]
        if observer is not None and "flip_time" in study.keep:
            out["flip_time"][rows] = observer.flip_time
        if observer is not None and "peak_velocity" in study.keep:
            out["peak_velocity"][rows] = observer.peak_velocity
        if "energy_drift" in study.keep:
            out["energy_drift"][rows] = energy_drift(np.asarray(traj.energy.total))
    return out


def compute_chunk(study: Study, index: Sequence[int], *, threads: int | None = 1) -> dict[str, np.ndarray]:
    """The kept arrays of chunk ``index``, shaped like the chunk: ``region + trailing``."""
    region = study.region(index)
    shape = region_shape(region)
    n = int(np.prod(shape))
    flat = compute_points(study, study.space.values(region), n, threads=threads)
    return {name: a.reshape(shape + a.shape[1:]) for name, a in flat.items()}
