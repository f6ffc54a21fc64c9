"""Hostile arguments to ``simulate_batch`` (issue 12 item 12): threads and output sizes
checked against the machine before anything is allocated."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tests.hostile.corpus import CliCall, Refused, case
from twolink_pin.errors import StateError


def _batch(**kwargs):  # noqa: ANN003, ANN202
    from twolink_pin import TwoLinkParameters, load_arm
    from twolink_pin.simulation.batch import simulate_batch

    options = {"q0": [[0.1, 0.2]], "v0": [[0.0, 0.0]], "t_final": 1.0, **kwargs}
    return lambda: simulate_batch(load_arm(TwoLinkParameters.paper("slender-rod")), **options)


@case("batch/threads-1e6", 12, Refused(StateError, ("threads", "core")), time_ceiling=10.0)
def _threads_million(tmp: Path):  # noqa: ANN202
    return _batch(dt=0.01, threads=10**6)


@case("batch/threads-1e6-pinocchio", 12, Refused(StateError, ("threads",)), time_ceiling=10.0)
def _threads_million_pinocchio(tmp: Path):  # noqa: ANN202
    return _batch(dt=0.01, threads=10**6, backend="pinocchio")


@case("batch/threads-1e6-dop853", 12, Refused(StateError, ("threads",)), time_ceiling=10.0)
def _threads_million_dop853(tmp: Path):  # noqa: ANN202
    return _batch(method="dop853", threads=10**6)


@case("batch/threads-zero", 12, Refused(StateError, ("threads",)))
def _threads_zero(tmp: Path):  # noqa: ANN202
    return _batch(dt=0.01, threads=0)


@case("batch/threads-float", 12, Refused(StateError, ("threads",)))
def _threads_float(tmp: Path):  # noqa: ANN202
    return _batch(dt=0.01, threads=2.5)


@case("batch/samples-1e9-plus-1", 12, Refused(StateError, ("samples", "GiB")), time_ceiling=10.0)
def _samples_billion(tmp: Path):  # noqa: ANN202
    return _batch(t_final=10.0, dt=1e-8, samples=10**9 + 1)


@case("batch/samples-1e10-dop853", 12, Refused(StateError, ("samples", "GiB")), time_ceiling=10.0)
def _samples_dop853(tmp: Path):  # noqa: ANN202
    return _batch(method="dop853", samples=10**10)


@case("batch/million-motions-million-samples", 12, Refused(StateError, ("GiB",)), time_ceiling=20.0)
def _many_by_many(tmp: Path):  # noqa: ANN202
    q0 = np.zeros((10**6, 2))
    return _batch(q0=q0, v0=q0, t_final=10.0, dt=1e-5, samples=10**6 + 1)


@case("batch/max-nfev-zero", 12, Refused(StateError, ("max_nfev",)))
def _max_nfev_zero(tmp: Path):  # noqa: ANN202
    return _batch(method="dop853", max_nfev=0)


@case("batch/sweep-workers-negative", 19)
def _sweep_workers_negative(tmp: Path) -> CliCall:
    return CliCall(("sweep", "run", "paper", "--grid", "q1=0:1:4", "--t-final", "0.1", "--dt", "0.01",
                    "--store", str(tmp / "s.zarr"), "--workers", "-3"), names=("workers",))
