"""Hostile logs and options for ``twolink identify`` (issue 24): special files named like
logs, bytes that are not UTF-8, logs past the sample limit, epoch-second stamps, and
options that are out of range, given twice, overflow or make the result non-physical."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from tests.hostile.corpus import Accepted, CliCall, Refused, case
from twolink_pin.errors import IdentificationError, StateError, TrajectoryFileError

_HEADER = "t [s],q[joint1] [rad],q[joint2] [rad]\n"


def _csv_log(path: Path, rows: int = 400, t0: float = 0.0, rate: float = 200.0) -> Path:
    """A plain CSV log of a smooth two-joint motion: ``rows`` samples at ``rate`` Hz from ``t0`` s."""
    k = np.arange(rows)
    t = t0 + k / rate
    q1, q2 = 0.5 * np.sin(2 * np.pi * 0.7 * k / rate), 0.3 * np.cos(2 * np.pi * 1.1 * k / rate)
    path.write_text(_HEADER + "".join(f"{float(a)!r},{float(b)!r},{float(c)!r}\n" for a, b, c in zip(t, q1, q2)),
                    encoding="utf-8")
    return path


def _identify(log: str, *options: str, names: tuple[str, ...] = ()):  # noqa: ANN202
    return CliCall(("identify", "paper", log, "--free", "--no-lyapunov", "--out", "id.urdf", *options), names)


# ---------------------------------------------------------------------- special files (class 22)
for _suffix in (".csv", ".npz", ".CSV"):
    def _fifo(tmp: Path, suffix: str = _suffix):  # noqa: ANN202
        os.mkfifo(tmp / f"log{suffix}")
        return _identify(f"log{suffix}", "--known", "k1=40", names=(f"log{suffix}", "FIFO"))

    def _device(tmp: Path, suffix: str = _suffix):  # noqa: ANN202
        (tmp / f"log{suffix}").symlink_to("/dev/zero")
        return _identify(f"log{suffix}", "--known", "k1=40", names=(f"log{suffix}", "not a regular file"))

    def _folder(tmp: Path, suffix: str = _suffix):  # noqa: ANN202
        (tmp / f"log{suffix}").mkdir()
        return _identify(f"log{suffix}", "--known", "k1=40", names=(f"log{suffix}", "folder"))

    case(f"identify/fifo-named-log{_suffix}", 23, produces=(f"log{_suffix}",))(_fifo)
    case(f"identify/dev-zero-named-log{_suffix}", 23, produces=(f"log{_suffix}",))(_device)
    case(f"identify/folder-named-log{_suffix}", 23)(_folder)

for _line in (2, 3, 50):
    def _latin1(tmp: Path, line: int = _line):  # noqa: ANN202
        rows = _csv_log(tmp / "log.csv").read_bytes().split(b"\n")
        rows.insert(line - 1, b"# Messung f\xfcr Gelenk \xe41")  # a Latin-1 comment at this line
        (tmp / "log.csv").write_bytes(b"\n".join(rows))
        return _identify("log.csv", "--known", "k1=40", names=("log.csv", "UTF-8"))

    case(f"identify/latin-1-byte-at-line-{_line}", 23, produces=("log.csv",))(_latin1)


@case("identify/one-endless-line", 23, produces=("log.csv",))
def _endless(tmp: Path):  # noqa: ANN202
    (tmp / "log.csv").write_bytes(_HEADER.encode() + b"1" * (3 << 20))
    return _identify("log.csv", "--known", "k1=40", names=("log.csv", "longer than"))


for _rows, _limit in ((1000, "500"), (5000, "4999"), (300_000, None)):
    def _too_long(tmp: Path, rows: int = _rows, limit: str | None = _limit):  # noqa: ANN202
        _csv_log(tmp / "log.csv", rows)
        extra = ("--max-samples", limit) if limit else ()
        return _identify("log.csv", "--known", "k1=40", *extra, names=("log.csv", "max_samples", "--max-samples"))

    case(f"identify/log-of-{_rows}-rows-over-{_limit or 'the-default'}", 23, produces=("log.csv",))(_too_long)


@case("identify/header-only", 23, Refused(StateError, ("log.csv", "samples")), produces=("log.csv",))
def _header_only(tmp: Path):  # noqa: ANN202
    from twolink_pin.identify import Recording

    (tmp / "log.csv").write_text(_HEADER, encoding="utf-8")
    return lambda: Recording.load(tmp / "log.csv")


@case("identify/empty-file", 23, Refused(TrajectoryFileError, ("log.csv", "header")), produces=("log.csv",))
def _empty(tmp: Path):  # noqa: ANN202
    from twolink_pin.identify import Recording

    (tmp / "log.csv").write_text("", encoding="utf-8")
    return lambda: Recording.load(tmp / "log.csv")


def _rate_is_200(rate: object) -> None:
    assert abs(float(rate) - 200.0) < 1e-3, rate  # type: ignore[arg-type]


for _t0 in (1.7e9, 1.7e8, 4.1e6, 0.0):
    def _epoch(tmp: Path, t0: float = _t0):  # noqa: ANN202
        from twolink_pin.identify import Recording
        from twolink_pin.identify.filtering import sample_rate

        _csv_log(tmp / "log.csv", 2000, t0=t0)
        return lambda: sample_rate(Recording.load(tmp / "log.csv").t)

    case(f"identify/200-hz-stamped-from-{_t0:g}-s", 23, Accepted(_rate_is_200), produces=("log.csv",))(_epoch)


@case("identify/really-uneven-epoch-stamps", 23, Refused(StateError, ("evenly spaced",)), produces=("log.csv",))
def _uneven(tmp: Path):  # noqa: ANN202 -- one interval 2 % long at 1.7e9 s is still refused
    from twolink_pin.identify import Recording
    from twolink_pin.identify.filtering import sample_rate

    _csv_log(tmp / "log.csv", 400, t0=1.7e9)
    rec = Recording.load(tmp / "log.csv")
    t = np.array(rec.t)
    t[200:] += 1e-4
    return lambda: sample_rate(t)


# ---------------------------------------------------------------------- options (class 23)
_OPTION_CASES: tuple[tuple[str, tuple[str, ...], tuple[str, ...]], ...] = (
    ("holdout-negative", ("--known", "k1=40", "--holdout", "-0.5"), ("--holdout",)),
    ("holdout-one", ("--known", "k1=40", "--holdout", "1"), ("--holdout",)),
    ("holdout-above-one", ("--known", "k1=40", "--holdout", "1.5"), ("--holdout",)),
    ("holdout-nan", ("--known", "k1=40", "--holdout", "nan"), ("--holdout",)),
    ("holdout-word", ("--known", "k1=40", "--holdout", "half"), ("--holdout",)),
    ("known-twice-same-spelling", ("--known", "k1=40", "--known", "k1=41"), ("k1", "twice")),
    ("known-twice-two-spellings", ("--known", "k1=40", "--known", "k[joint1]=41"), ("k[joint1]", "same parameter")),
    ("known-twice-other-order", ("--known", "k[joint1]=41", "--known", "k1=40"), ("k1", "same parameter")),
    ("known-1e308", ("--known", "k1=1e308"), ("overflow",)),
    ("known-minus-1e308", ("--known", "k1=-1e308"), ("overflow",)),
    ("known-inf", ("--known", "k1=inf"), ("k1",)),
    ("noise-1e300", ("--known", "k1=40", "--noise", "1e300"), ("overflow",)),
    ("noise-1e200", ("--known", "k1=40", "--noise", "1e200"), ("overflow",)),
    ("noise-negative", ("--known", "k1=40", "--noise", "-0.1"), ("--noise",)),
    ("cutoff-zero", ("--known", "k1=40", "--cutoff", "0"), ("--cutoff",)),
    ("cutoff-nan", ("--known", "k1=40", "--cutoff", "nan"), ("--cutoff",)),
    ("tolerance-negative", ("--known", "k1=40", "--tolerance", "-1"), ("--tolerance",)),
    ("max-samples-two", ("--known", "k1=40", "--max-samples", "2"), ("--max-samples",)),
)

for _name, _options, _names in _OPTION_CASES:
    def _option(tmp: Path, options: tuple[str, ...] = _options, names: tuple[str, ...] = _names):  # noqa: ANN202
        _csv_log(tmp / "log.csv")
        return _identify("log.csv", *options, names=names)

    case(f"identify/{_name}", 24, produces=("log.csv",))(_option)

for _out, _names in (("id.txt", (".urdf",)), ("missing/id.urdf", ("missing",)), ("id.URDF.bak", (".urdf",))):
    def _bad_out(tmp: Path, out: str = _out, names: tuple[str, ...] = _names):  # noqa: ANN202
        _csv_log(tmp / "log.csv")
        return CliCall(("identify", "paper", "log.csv", "--free", "--known", "k1=40", "--out", out), names)

    case(f"identify/out-{_out.replace('/', '-')}", 24, produces=("log.csv",))(_bad_out)


def _sprung_log(tmp: Path) -> str:
    """A simulated free motion of the paper's arm with springs and damping, saved as log.npz."""
    from twolink_pin import Spring, TwoLinkParameters, load_arm, simulate

    arm = load_arm(TwoLinkParameters.paper(), springs=[Spring(40.0, 1.5708), Spring(15.0, 0.0)],
                   damping=[0.1, 0.1])
    simulate(arm, [1.0, 0.5], [0.0, 0.0], 4.0, samples=801).save(tmp / "log.npz")
    return "log.npz"


for _known in ("k1=-40", "k2=-15", "d1=-0.1"):
    def _negative(tmp: Path, known: str = _known):  # noqa: ANN202
        return _identify(_sprung_log(tmp), "--known", known, "--derivatives", "recorded",
                         names=("not physical", "below zero"))

    case(f"identify/known-{_known}-makes-it-not-physical", 24, produces=("log.npz",),
         time_ceiling=120.0)(_negative)


@case("identify/library-known-negative-refuses-the-urdf", 24, Refused(IdentificationError, ("not physical",)),
      time_ceiling=120.0)
def _library_negative(tmp: Path):  # noqa: ANN202
    from twolink_pin import TwoLinkParameters, load_arm
    from twolink_pin.identify import Recording, identify

    name = _sprung_log(tmp)
    result = identify(load_arm(TwoLinkParameters.paper()), Recording.load(tmp / name), known={"k1": -40.0},
                      derivatives="recorded")
    return result.urdf
