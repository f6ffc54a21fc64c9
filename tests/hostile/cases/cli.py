"""Hostile motions for ``twolink torques`` and ``twolink design-springs`` (issue 12 item 20):
durations that overflow, pose grids of 10^18 poses, sample counts past any memory, and
outputs into folders that do not exist.  Each is tried on the command line and, where
the library has the same maker, through the API."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from tests.hostile.corpus import Accepted, CliCall, Refused, case
from twolink_pin.errors import StateError

_ARM = "paper:slender-rod"

#: Command lines refused before any work: (case, argv after ``twolink``, names the line must hold).
_REFUSED: tuple[tuple[str, tuple[str, ...], tuple[str, ...]], ...] = (
    ("cli/torques-quintic-duration-1e-300", ("torques", _ARM, "--motion", "quintic:0,0:pi/2,0:1e-300"),
     ("duration", "1e-300")),
    ("cli/torques-poses-1e9-per-joint", ("torques", _ARM, "--motion", "poses:0:pi:1000000000"),
     ("pose grid", "1000000000000000000", "--max-samples")),
    ("cli/torques-poses-two-axes-1e5", ("torques", _ARM, "--motion", "poses:0:pi:100000,0:pi:100000"),
     ("10000000000",)),
    ("cli/design-springs-poses-1e10", ("design-springs", _ARM, "--motion", "poses:0:pi:100000,-pi:pi:100000"),
     ("10000000000", "--max-samples")),
    ("cli/design-springs-poses-1e19", ("design-springs", _ARM, "--motion", "poses:0:pi:9999999999"),
     ("pose grid",)),
    ("cli/torques-samples-1e9", ("torques", _ARM, "--motion", "quintic:0,0:1,0:1", "--samples", "1000000000"),
     ("samples", "1000000000")),
    ("cli/torques-max-samples-lowered", ("torques", _ARM, "--motion", "quintic:0,0:1,0:1", "--max-samples", "100"),
     ("401", "100")),
    ("cli/torques-sine-1e6-hz-default-samples", ("torques", _ARM, "--motion", "sine:0,0:1,1:1e6:100"),
     ("samples", "--max-samples")),
    ("cli/torques-sine-1e300-hz", ("torques", _ARM, "--motion", "sine:0,0:1,1:1e300:10"), ("frequency_hz",)),
    ("cli/torques-quintic-move-1e300", ("torques", _ARM, "--motion", "quintic:0,0:1e300,0:1e-10"), ("duration",)),
    ("cli/torques-plot-into-a-missing-folder", ("torques", _ARM, "--motion", "quintic:0,0:1,0:1", "--plot",
                                                "nowhere/t.png"), ("nowhere",)),
    ("cli/design-springs-json-into-a-missing-folder", ("design-springs", _ARM, "--motion", "poses:0:pi:5",
                                                       "--json", "/nonexistent/d.json"), ("/nonexistent",)),
)


def _refused(argv: tuple[str, ...], names: tuple[str, ...]):  # noqa: ANN202
    return lambda tmp: CliCall(argv, names)


for _name, _argv, _names in _REFUSED:
    case(_name, 20)(_refused(_argv, _names))


@case("cli/torques-quintic-duration-1e300-runs", 20)
def _slow_quintic(tmp: Path):  # noqa: ANN202 -- a move over 1e300 s is slow, not an overflow: it runs
    return CliCall(("torques", _ARM, "--motion", "quintic:0,0:pi/2,0:1e300"), ok=True)


@case("cli/torques-max-samples-raised-runs", 20)
def _raised(tmp: Path):  # noqa: ANN202
    return CliCall(("torques", _ARM, "--motion", "poses:0:1:40", "--max-samples", "2000"), ok=True)


def _motions():  # noqa: ANN202
    from twolink_pin.analysis import motions

    return motions


@case("cli/api-pose-grid-1e18", 20, Refused(StateError, ("1000000000000000000", "max_samples")))
def _api_grid(tmp: Path):  # noqa: ANN202
    return lambda: _motions().pose_grid([[0.0, 3.0], [0.0, 3.0]], 10**9)


@case("cli/api-pose-grid-float-count", 20, Refused(StateError, ("counts",)))
def _api_grid_float(tmp: Path):  # noqa: ANN202
    return lambda: _motions().pose_grid([[0.0, 3.0], [0.0, 3.0]], 1e10)


@case("cli/api-poses-over-the-limit", 20, Refused(StateError, ("poses", "max_samples")))
def _api_poses(tmp: Path):  # noqa: ANN202
    q = np.zeros((101, 2))
    return lambda: _motions().poses(q, max_samples=100)


@case("cli/api-quintic-samples-1e9", 20, Refused(StateError, ("samples", "1000000000")))
def _api_quintic_samples(tmp: Path):  # noqa: ANN202
    return lambda: _motions().quintic([0, 0], [1, 0], 1.0, samples=10**9)


@case("cli/api-quintic-duration-1e-300", 20, Refused(StateError, ("duration",)))
def _api_quintic_short(tmp: Path):  # noqa: ANN202
    return lambda: _motions().quintic([0, 0], [1, 0], 1e-300)


def _finite_slow_move(motion: Any) -> None:
    assert np.all(np.isfinite(motion.a)) and float(np.max(np.abs(motion.v))) < 1e-299, np.max(np.abs(motion.v))


@case("cli/api-quintic-duration-1e300", 20, Accepted(_finite_slow_move))
def _api_quintic_long(tmp: Path):  # noqa: ANN202
    return lambda: _motions().quintic([0, 0], [1, 0], 1e300)


@case("cli/api-sinusoid-1e300-hz", 20, Refused(StateError, ("frequency_hz",)))
def _api_sine(tmp: Path):  # noqa: ANN202
    return lambda: _motions().sinusoid([0, 0], 1.0, 1e300, 10.0)


@case("cli/api-sinusoid-default-samples-over-the-limit", 20, Refused(StateError, ("samples", "max_samples")))
def _api_sine_samples(tmp: Path):  # noqa: ANN202
    return lambda: _motions().sinusoid([0, 0], 1.0, 1e6, 100.0)


def _one_and_a_half_million(motion: Any) -> None:
    assert len(motion) == 1_500_000, len(motion)


@case("cli/api-max-samples-keyword-raises-the-limit", 20, Accepted(_one_and_a_half_million))
def _api_raise(tmp: Path):  # noqa: ANN202
    return lambda: _motions().pose_grid([[0.0, 1.0]], 1_500_000, max_samples=2_000_000)


@case("cli/equilibria-plot-into-missing-folder", 20)
def _equilibria_plot_missing_folder(tmp: Path) -> CliCall:
    return CliCall(("equilibria", "paper", "--plot", str(tmp / "missing" / "p.png")), names=("missing",))


@case("cli/modes-plot-into-missing-folder", 20)
def _modes_plot_missing_folder(tmp: Path) -> CliCall:
    return CliCall(("modes", "paper", "--plot", str(tmp / "nowhere" / "m.png")), names=("nowhere",))
