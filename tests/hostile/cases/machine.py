"""The machine around the program (issue 24): a full disk, a read-only file system or
HOME, two sweeps creating one store at once, signals during long commands.

A full disk is a real one: a small tmpfs mounted in the case's folder and filled up to
``free`` bytes (``mount`` needs root, as the corpus runs in CI; without it the case's
set-up fails and says so).  Every output of every command is tried on it, with an old
file of the same name there first: the command must refuse with one line naming the
file and the cause, keep the old file byte for byte, and leave no temporary (the
runner's leftover check sees the whole mount).  Each full-disk case is tried with
nothing free and with some pages free (the first output may fit, the second not).  A
read-only file system is the same tmpfs remounted read-only: refused before any work.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
from collections.abc import Callable
from pathlib import Path

from tests.hostile.corpus import CliCall, at_end, case

OLD = b"old contents, to be kept\n"
PAGE = 4096
_ARM = "paper:slender-rod"


def mount_tmpfs(folder: Path, size: int = 512 * 1024) -> Path:
    """A new tmpfs of ``size`` bytes at ``folder`` (unmounted when the case ends)."""
    folder.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size},mode=1777", "tmpfs", str(folder)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"cannot mount a tmpfs at {folder} (root needed): {done.stderr.strip()}")
    at_end(lambda: subprocess.run(["umount", "-l", str(folder)], capture_output=True))
    return folder


def fill(folder: Path, free: int) -> None:
    """Fill the file system of ``folder`` until ``free`` bytes (whole pages) are left."""
    filler = folder / "filler"
    fd = os.open(filler, os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        with contextlib.suppress(OSError):
            while True:
                os.write(fd, b"\0" * PAGE)  # unbuffered: ENOSPC here, not at close
    finally:
        os.close(fd)
    os.truncate(filler, max(0, filler.stat().st_size - free))


def full_disk(tmp: Path, old: tuple[str, ...], free: int = 0) -> Path:
    """A tmpfs at ``tmp/disk`` holding the files ``old`` (each :data:`OLD`), filled up."""
    disk = mount_tmpfs(tmp / "disk")
    for name in old:
        (disk / name).write_bytes(OLD)
    fill(disk, free)
    return disk


def read_only(tmp: Path, old: tuple[str, ...] = ()) -> Path:
    """A tmpfs at ``tmp/ro`` holding the files ``old``, remounted read-only."""
    disk = mount_tmpfs(tmp / "ro")
    for name in old:
        (disk / name).write_bytes(OLD)
    subprocess.run(["mount", "-o", "remount,ro", str(disk)], check=True, capture_output=True)
    return disk


def kept(disk: Path, names: tuple[str, ...], absent: tuple[str, ...] = ()) -> Callable[[Path], str | None]:
    """A check: each of ``names`` still holds :data:`OLD`, none of ``absent`` exists."""

    def check(_folder: Path) -> str | None:
        for name in names:
            if (disk / name).read_bytes() != OLD:
                return f"{name} was changed: {(disk / name).read_bytes()[:80]!r}"
        for name in absent:
            if (disk / name).exists():
                return f"{name} was written (or half written)"
        return None

    return check


def _log(tmp: Path) -> str:
    """A 3 s recorded motion of the paper's arm with springs, for ``identify``."""
    from twolink_pin import Spring, TwoLinkParameters, load_arm, simulate

    arm = load_arm(TwoLinkParameters.paper(), springs=[Spring(40.0, 0.0), Spring(15.0, 0.0)])
    simulate(arm, [0.4, 0.2], [0.0, 0.0], 3.0, samples=601).save(tmp / "log.npz")
    return "log.npz"


def _run(tmp: Path) -> str:
    from twolink_pin import TwoLinkParameters, load_arm, simulate

    simulate(load_arm(TwoLinkParameters.paper()), [0.3, 0.2], [0.0, 0.0], 0.2, samples=11).save(tmp / "run.npz")
    return "run.npz"


#: Every output of every command: case name -> (argv with {D} for the disk, the files
#: it writes there, a set-up making its inputs in the case folder).
OUTPUTS: dict[str, tuple[tuple[str, ...], tuple[str, ...], Callable[[Path], object] | None]] = {
    "simulate-npz": (("simulate", _ARM, "--t-final", "1", "--out", "{D}/r.npz"), ("r.npz",), None),
    "simulate-csv": (("simulate", _ARM, "--t-final", "1", "--out", "{D}/r.csv"), ("r.csv",), None),
    "equilibria-json": (("equilibria", _ARM, "--json", "{D}/e.json"), ("e.json",), None),
    "equilibria-plot": (("equilibria", _ARM, "--plot", "{D}/e.png"), ("e.png",), None),
    "equilibria-json-and-plot": (("equilibria", _ARM, "--json", "{D}/e.json", "--plot", "{D}/e.png"),
                                 ("e.json", "e.png"), None),
    "modes-json-and-plot": (("modes", _ARM, "--json", "{D}/m.json", "--plot", "{D}/m.png"), ("m.json", "m.png"),
                            None),
    "torques-json-and-plot": (("torques", _ARM, "--motion", "quintic:0,0:1,0:1", "--json", "{D}/t.json",
                               "--plot", "{D}/t.png"), ("t.json", "t.png"), None),
    "design-springs-json": (("design-springs", _ARM, "--motion", "poses:0:pi:5", "--json", "{D}/d.json"),
                            ("d.json",), None),
    "control-npz-and-json": (("control", _ARM, "--controller", "pd", "--t-final", "1", "--out", "{D}/c.npz",
                              "--json", "{D}/c.json"), ("c.npz", "c.json"), None),
    "identify-urdf": (("identify", _ARM, "log.npz", "--inertia", "source", "--holdout", "0", "--out",
                       "{D}/id.urdf"), ("id.urdf",), _log),
    "view-html": (("view", "run.npz", "--html", "{D}/v.html"), ("v.html",), _run),
    "sweep-store": (("sweep", _ARM, "--grid", "q1=-3:3:4", "--grid", "q2=-3:3:4", "--t-final", "0.2", "--dt",
                     "0.01", "--backend", "closed-form", "--store", "{D}/s.zarr", "--workers", "1",
                     "--no-progress"), (), None),
    "reproduce-folder": (("reproduce", "--quiet", "--out", "{D}/rep"), (), None),
}
#: What the one line must name on a full disk (besides the disk's folder).
_FULL_NAMES = ("No space left on device",)
_SLOW = {"sweep-store": 180.0, "reproduce-folder": 300.0, "identify-urdf": 120.0}


def _full_case(argv: tuple[str, ...], files: tuple[str, ...], setup: Callable[[Path], object] | None,
               free: int) -> Callable[[Path], CliCall]:
    def make(tmp: Path) -> CliCall:
        if setup is not None:
            setup(tmp)
        disk = full_disk(tmp, files, free)
        return CliCall(tuple(a.replace("{D}", str(disk)) for a in argv), (str(disk), *_FULL_NAMES),
                       check=kept(disk, files, ("rep",)))

    return make


#: Outputs of a few kB, which fit in 3 free pages: tried on a disk with none free only.
_SMALL = {"equilibria-json", "design-springs-json", "identify-urdf"}
for _name, (_argv, _files, _setup) in OUTPUTS.items():
    for _free in (0,) if _name in _SMALL else (0, 3 * PAGE):
        # a store made before its chunks failed is the resumable record of a sweep, not a leftover
        case(f"machine/full-disk-{_free // PAGE}-pages-free-{_name}", 30,
             produces=("log.npz", "run.npz", "disk/s.zarr/*"),
             time_ceiling=_SLOW.get(_name, 90.0))(_full_case(_argv, _files, _setup, _free))


def _read_only_case(argv: tuple[str, ...], files: tuple[str, ...],
                    setup: Callable[[Path], object] | None) -> Callable[[Path], CliCall]:
    def make(tmp: Path) -> CliCall:
        if setup is not None:
            setup(tmp)
        disk = read_only(tmp, files)
        return CliCall(tuple(a.replace("{D}", str(disk)) for a in argv), (str(disk), "Read-only file system"),
                       check=kept(disk, files, ("rep", "s.zarr")))

    return make


for _name, (_argv, _files, _setup) in OUTPUTS.items():
    case(f"machine/read-only-{_name}", 31, produces=("log.npz", "run.npz"),
         time_ceiling=_SLOW.get(_name, 90.0))(_read_only_case(_argv, _files, _setup))


def _home_case(env: Callable[[Path], tuple[tuple[str, str], ...]]) -> Callable[[Path], CliCall]:
    def make(tmp: Path) -> CliCall:
        return CliCall(("simulate", _ARM, "--t-final", "0.5", "--out", "r.npz"), ok=True, env=env(tmp))

    return make


_NO_CACHE = (("TWOLINK_PIN_CACHE_DIR", ""), ("XDG_CACHE_HOME", ""), ("MPLCONFIGDIR", ""))
HOMES: dict[str, Callable[[Path], tuple[tuple[str, str], ...]]] = {
    "read-only": lambda tmp: (("HOME", str(read_only(tmp))), *_NO_CACHE),
    "missing": lambda tmp: (("HOME", str(tmp / "no" / "such" / "home")), *_NO_CACHE),
    "unset": lambda tmp: (("HOME", ""), *_NO_CACHE),
    "a-file": lambda tmp: ((tmp / "home-file").write_text("x") and ("HOME", str(tmp / "home-file")), *_NO_CACHE),
    "cache-dir-read-only": lambda tmp: (("TWOLINK_PIN_CACHE_DIR", str(read_only(tmp))),),
}
for _name, _env in HOMES.items():
    case(f"machine/home-{_name}-simulate-runs", 31, produces=("r.npz", "home-file", "no/such/home/*"),
         time_ceiling=300.0)(_home_case(_env))


@case("machine/read-only-install-runs", 31, produces=("r.npz",), time_ceiling=300.0)
def _read_only_install(tmp: Path) -> CliCall:
    """The package copied onto a read-only file system and run from there (as from a
    system-wide install), with a read-only HOME: it must run (uncached if need be)."""
    import shutil

    import twolink_pin

    disk = mount_tmpfs(tmp / "install", size=64 * 1024 * 1024)
    shutil.copytree(Path(twolink_pin.__file__).parent, disk / "twolink_pin",
                    ignore=shutil.ignore_patterns("__pycache__", "viz"))
    subprocess.run(["mount", "-o", "remount,ro", str(disk)], check=True, capture_output=True)
    return CliCall(("simulate", _ARM, "--t-final", "0.5", "--out", "r.npz"), ok=True,
                   env=(("PYTHONPATH", str(disk)), ("PYTHONDONTWRITEBYTECODE", ""),
                        ("HOME", str(read_only(tmp))), *_NO_CACHE))


# ---------------------------------------------------------------------- concurrency
@case("machine/two-sweeps-create-one-store-at-once", 33, produces=("s.zarr/*",), time_ceiling=480.0)
def _two_sweeps(tmp: Path) -> CliCall:
    """Two sweeps of one study started together on one new store: the first runs as a
    CliCall, the second alongside it; both must succeed (the later one joins the store
    the first created), and the second's outcome is checked after."""
    argv = ["sweep", _ARM, "--grid", "q1=-3:3:6", "--grid", "q2=-3:3:5", "--t-final", "0.5", "--dt", "0.01",
            "--backend", "closed-form", "--chunk", "10", "--store", "s.zarr", "--workers", "1", "--no-progress"]
    import sys

    other = subprocess.Popen([sys.executable, "-m", "twolink_pin.cli", *argv], cwd=tmp,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)

    def second(_folder: Path) -> str | None:
        _, err = other.communicate(timeout=300)
        if other.returncode != 0 or "Traceback" in err:
            return f"the other sweep ended {other.returncode}: {err.strip()[-300:]!r}"
        return None

    at_end(lambda: other.poll() is None and other.kill())
    return CliCall(tuple(argv), ok=True, check=second)


# ---------------------------------------------------------------------- signals
#: Long commands and what they print on stderr once their work has started.
LONG: dict[str, tuple[tuple[str, ...], str]] = {
    "reproduce": (("reproduce", "--out", "rep"), "section figures"),
    "optimal": (("optimal", _ARM, "--task", "swing-up:2", "--out", "o.npz", "--json", "o.json"), "solving"),
}
SIGNALS = {"sigint": (signal.SIGINT, "interrupted"), "sigterm": (signal.SIGTERM, "terminated"),
           "sighup": (signal.SIGHUP, "hung up")}


def _signal_case(argv: tuple[str, ...], marker: str, signum: int, word: str) -> Callable[[Path], CliCall]:
    def make(tmp: Path) -> CliCall:
        return CliCall(argv, (word,), signal=(marker, signum), check=lambda folder: (
            "rep was left" if (folder / "rep").exists() else None))

    return make


for _name, (_argv, _marker) in LONG.items():
    for _sig, (_signum, _word) in SIGNALS.items():
        case(f"machine/{_sig}-during-{_name}", 33, time_ceiling=300.0)(_signal_case(_argv, _marker, _signum, _word))


@case("machine/sigterm-during-sweep", 33, produces=("s.zarr/*",), time_ceiling=240.0)
def _sigterm_sweep(tmp: Path) -> CliCall:
    """SIGTERM while a sweep computes: 143, the store kept as far as it got (its chunks
    are the resumable record), no temporary store folder."""
    return CliCall(("sweep", _ARM, "--grid", "q1=-3:3:64", "--grid", "q2=-3:3:64", "--t-final", "20", "--dt",
                    "0.001", "--backend", "closed-form", "--chunk", "64", "--store", "s.zarr", "--workers", "1"),
                   ("terminated",), signal=("sweep:", signal.SIGTERM))
