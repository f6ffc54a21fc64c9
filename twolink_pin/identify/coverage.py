"""Do the standard errors hold? 2-sigma coverage of the identified values over noise seeds.

The paper's arm (printed inertia) with known springs and dampers is driven along an
excitation motion; each seed adds white noise to the angles [rad] and to the torques
[N m], identifies (``inertia="identify"`` with ``mx[joint2]`` known, or
``inertia="source"``), and compares every estimate with the truth in units of its own
standard error: ``z = (estimate - truth) / SE``.  Where the standard errors are right,
about 95 % of the ``|z|`` lie within 2 and their RMS is near 1.

``python -m twolink_pin.identify.coverage`` prints the table (mode x noise: coverage,
RMS z, the spread of ``SE(k[joint1])`` over seeds against the empirical spread of the
estimate).
"""

from __future__ import annotations

import argparse
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..errors import ExcitationWarning
from ..model.arm import Arm
from ..model.parameters import Spring, TwoLinkParameters
from ..urdf_io.loading import load_arm
from .estimate import identify
from .excitation import excitation_motion
from .recording import Recording

SPRINGS = (Spring(40.0, 0.3), Spring(15.0, -0.2))
DAMPING = (0.2, 0.1)
#: The known value that fixes the inertial scale in mode ``"identify"``.
KNOWN = {"mx[joint2]": 0.5}
MODES = ("identify", "source")
#: (angle noise [rad], torque noise [N m]) of the table.
NOISES = ((1e-4, 0.0), (0.0, 0.05), (1e-4, 0.05))


@dataclass(frozen=True)
class Coverage:
    """One line of the table: a mode and a noise over ``seeds`` seeds.

    Attributes:
        mode: ``inertia=`` of :func:`identify`.
        angle_noise: [rad].
        torque_noise: [N m].
        seeds: How many.
        z: ``(seeds, estimates)`` errors in standard errors (known values left out).
        names: The estimates' names.
        k1: ``(seeds,)`` estimates of ``k[joint1]`` [N m/rad].
        se_k1: ``(seeds,)`` their standard errors.
    """

    mode: str
    angle_noise: float
    torque_noise: float
    seeds: int
    z: np.ndarray
    names: tuple[str, ...]
    k1: np.ndarray
    se_k1: np.ndarray

    @property
    def share(self) -> float:
        """Share of the ``|z|`` within 2."""
        return float(np.mean(np.abs(self.z) <= 2.0))

    @property
    def share_k1(self) -> float:
        """Share of the seeds whose ``k[joint1]`` lies within 2 standard errors."""
        return float(np.mean(np.abs(self.z[:, self.names.index("k[joint1]")]) <= 2.0))

    @property
    def rms_z(self) -> float:
        """RMS of every ``z``."""
        return float(np.sqrt(np.mean(self.z**2)))


def truth_arm(p: TwoLinkParameters | None = None) -> Arm:
    """The arm the logs come from: the paper's (printed inertia) with :data:`SPRINGS` and :data:`DAMPING`."""
    return load_arm(p or TwoLinkParameters.paper("printed"), springs=list(SPRINGS), damping=list(DAMPING))


def driven_log(arm: Arm, duration: float = 8.0, samples: int = 1601) -> Recording:
    """A driven excitation log of ``arm`` (exact torques from inverse dynamics, 200 Hz by default)."""
    source = arm.replace(springs=[Spring(0.0, 0.0)] * arm.nv, damping=[0.0] * arm.nv)
    motion = excitation_motion(source, duration, trials=1, iterations=60, samples=samples)
    return motion.recording(arm).without_derivatives()


def with_torque_noise(rec: Recording, std: float, seed: int) -> Recording:
    """A copy with white Gaussian noise of ``std`` [N m] on the torques (seeded apart from the angles')."""
    if std == 0.0 or rec.tau is None:
        return rec
    rng = np.random.default_rng([seed, 1])
    return replace(rec, tau=rec.tau + rng.normal(scale=std, size=rec.tau.shape))


def coverage(arm: Arm, log: Recording, mode: str, angle_noise: float, torque_noise: float,
             seeds: int = 40) -> Coverage:
    """Identify ``seeds`` noisy copies of ``log`` and measure the estimates against ``arm``'s values."""
    source = arm.replace(springs=[Spring(0.0, 0.0)] * arm.nv, damping=[0.0] * arm.nv)
    zs, k1, se_k1 = [], [], []
    names: tuple[str, ...] = ()
    for seed in range(seeds):
        rec = log.with_noise(angle_noise, seed) if angle_noise > 0 else log
        rec = with_torque_noise(rec, torque_noise, seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExcitationWarning)
            result = identify(source, rec, inertia=mode, known=KNOWN if mode == "identify" else None)
        fitted = [i for i, e in enumerate(result.estimates) if e.status != "known"]
        truth = result.values_for(arm)
        names = tuple(result.estimates[i].name for i in fitted)
        est = np.array([result.estimates[i].value for i in fitted])
        se = np.array([result.estimates[i].std_error for i in fitted])
        zs.append((est - truth[fitted]) / se)
        e = result.estimate("k[joint1]")
        k1.append(e.value)
        se_k1.append(e.std_error)
    return Coverage(mode, angle_noise, torque_noise, seeds, np.array(zs), names, np.array(k1), np.array(se_k1))


def table(rows: Sequence[Coverage]) -> str:
    """The lines as Markdown."""
    out = ["| inertia | angle noise [rad] | torque noise [N m] | seeds | 2-SE coverage (all) | k1 within 2 SE | "
           "RMS z | SE(k1) min..max | empirical sd(k1) |",
           "| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |"]
    for c in rows:
        out.append(f"| {c.mode} | {c.angle_noise:g} | {c.torque_noise:g} | {c.seeds} | {100 * c.share:.1f} % | "
                   f"{100 * c.share_k1:.0f} % | {c.rms_z:.2f} | {c.se_k1.min():.2g}..{c.se_k1.max():.2g} | "
                   f"{np.std(c.k1, ddof=1):.2g} |")
    return "\n".join(out)


def main(argv: Sequence[str] | None = None) -> int:
    """Print the coverage table; exit status 0."""
    parser = argparse.ArgumentParser(prog="python -m twolink_pin.identify.coverage", description=__doc__)
    parser.add_argument("--seeds", type=int, default=40, help="noise seeds per line (default 40)")
    args = parser.parse_args(argv)
    arm = truth_arm()
    log = driven_log(arm)
    rows = [coverage(arm, log, mode, a, t, seeds=args.seeds) for mode in MODES for a, t in NOISES]
    print(table(rows))
    return 0


if __name__ == "__main__":  # pragma: no cover - the command line
    raise SystemExit(main())


__all__ = ["Coverage", "coverage", "driven_log", "table", "truth_arm", "with_torque_noise"]
