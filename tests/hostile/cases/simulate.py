"""Hostile arguments to ``simulate`` (issue 12 items 10 and 11)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from tests.hostile.corpus import Accepted, CliCall, Refused, case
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


@case("simulate/first-step-nan", 10, Refused(StateError, ("first_step",)))
def _first_step_nan(tmp: Path):  # noqa: ANN202
    return _simulate(first_step=math.nan)


@case("simulate/max-step-string", 10, Refused(StateError, ("max_step",)))
def _max_step_string(tmp: Path):  # noqa: ANN202
    return _simulate(max_step="0.1")


@case("simulate/t-eval-unsorted", 10, Refused(StateError, ("t_eval",)))
def _t_eval_unsorted(tmp: Path):  # noqa: ANN202
    return _simulate(t_eval=[0.0, 0.5, 0.2])


@case("simulate/t-eval-1e8-times", 10, Refused(StateError, ("t_eval",)), time_ceiling=20.0)
def _t_eval_huge(tmp: Path):  # noqa: ANN202
    return _simulate(t_eval=np.linspace(0.0, 1.0, 10**8))


@case("simulate/t-final-nan", 10, Refused(StateError, ("t_final",)))
def _t_final_nan(tmp: Path):  # noqa: ANN202
    return _simulate(t_final=math.nan)


@case("simulate/q0-three-joints", 10, Refused(StateError, ("q0",)))
def _q0_shape(tmp: Path):  # noqa: ANN202
    return _simulate(q0=[0.1, 0.2, 0.3])


@case("simulate/max-nfev-zero", 11, Refused(StateError, ("max_nfev",)))
def _max_nfev_zero(tmp: Path):  # noqa: ANN202
    return _simulate(max_nfev=0)


@case("simulate/max-seconds-negative", 11, Refused(StateError, ("max_seconds",)))
def _max_seconds_negative(tmp: Path):  # noqa: ANN202
    return _simulate(max_seconds=-1.0)


# Damping of 1e300 makes a mode of 1e301 1/s: the work bound refuses the run before it
# starts (it used to run until max_nfev stopped it), naming the limit that would allow it.
@case("simulate/damping-1e300", 11, Refused(StateError, ("max_nfev", "fastest mode")), time_ceiling=60.0)
def _huge_damping(tmp: Path):  # noqa: ANN202
    from twolink_pin import TwoLinkParameters, load_arm, simulate

    arm = load_arm(TwoLinkParameters.paper("slender-rod"), damping=[1e300, 1e300])
    return lambda: simulate(arm, [0.1, 0.2], [1.0, 0.0], 1.0, max_nfev=20000)


@case("simulate/ode45-v0-1e5-work-limit", 11, Accepted(_stopped))
def _ode45_fast_start(tmp: Path):  # noqa: ANN202
    return _simulate(v0=[1e5, -1e5], method="matlab-ode45", max_nfev=20000)


@case("simulate/cli-samples-1e9", 10)
def _cli_samples(tmp: Path) -> CliCall:
    return CliCall(("simulate", "paper", "--samples", "1000000000", "--out", str(tmp / "run.npz")),
                   names=("samples",))
