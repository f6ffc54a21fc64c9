"""Hostile arguments to ``simulate`` (issue 12 items 10 and 11)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from tests.hostile.corpus import Accepted, Refused, case
from twolink_pin.errors import StateError


def _arm():  # noqa: ANN202 -- the paper's arm, loaded in the child
    from twolink_pin import TwoLinkParameters, load_arm

    return load_arm(TwoLinkParameters.paper("slender-rod"))


def _simulate(**kwargs):  # noqa: ANN003, ANN202
    from twolink_pin import simulate

    options = {"q0": [0.1, 0.2], "v0": [0.0, 0.0], "t_final": 1.0, **kwargs}
    return lambda: simulate(_arm(), **options)


@case("simulate/max-step-zero", 10, Refused(StateError, ("max_step",)))
def _max_step_zero(tmp: Path):  # noqa: ANN202
    return _simulate(max_step=0.0)


@case("simulate/max-step-negative", 10, Refused(StateError, ("max_step",)))
def _max_step_negative(tmp: Path):  # noqa: ANN202
    return _simulate(max_step=-1e-3)


@case("simulate/first-step-beyond-span", 10, Refused(StateError, ("first_step",)))
def _first_step(tmp: Path):  # noqa: ANN202
    return _simulate(first_step=5.0)


@case("simulate/t-final-1e12-default-samples", 10, Refused(StateError, ("samples",)))
def _huge_span(tmp: Path):  # noqa: ANN202
    return _simulate(t_final=1e12)


@case("simulate/samples-1e9", 10, Refused(StateError, ("samples",)))
def _many_samples(tmp: Path):  # noqa: ANN202
    return _simulate(samples=10**9)


@case("simulate/rtol-nan", 10, Refused(StateError, ("rtol",)))
def _rtol_nan(tmp: Path):  # noqa: ANN202
    return _simulate(rtol=math.nan)


def _two_samples_read_right(run: object) -> None:
    assert np.isfinite(run.q).all() and run.q.shape[0] == 11, run.q.shape  # type: ignore[attr-defined]


@case("simulate/numpy-scalar-tolerances", 10, Accepted(_two_samples_read_right))
def _numpy_tolerances(tmp: Path):  # noqa: ANN202
    return _simulate(rtol=np.float32(1e-6), atol=np.float64(1e-9), samples=np.int64(11))


def _stopped(run: object) -> None:
    assert run.success is False and run.message, (run.success, run.message)  # type: ignore[attr-defined]
    assert run.t[-1] < 1.0, run.t[-1]  # type: ignore[attr-defined]


@case("simulate/v0-1e5-work-limit", 11, Accepted(_stopped))
def _fast_start(tmp: Path):  # noqa: ANN202
    return _simulate(v0=[1e5, -1e5], max_nfev=20000)


@case("simulate/torque-exp-2000t", 11, Accepted(_stopped))
def _exploding_torque(tmp: Path):  # noqa: ANN202
    return _simulate(torque=lambda t, q, v: np.full(2, math.exp(min(2000 * t, 700.0))), max_nfev=20000)


@case("simulate/max-seconds", 11, Accepted(_stopped))
def _wall_time(tmp: Path):  # noqa: ANN202
    return _simulate(v0=[1e5, -1e5], max_seconds=0.5)
