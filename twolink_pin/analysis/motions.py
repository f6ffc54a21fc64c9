r"""Prescribed motions: what the joints must do, sampled in time (or a set of poses).

A :class:`Motion` holds ``q, v, a`` at N samples and the quadrature weights that turn a
sum over samples into a time average (trapezoidal rule over the duration; equal weights
for a set of poses held at rest).  Makers:

- :func:`quintic`: point-to-point, rest to rest,
  :math:`q(t) = q_a + (q_b - q_a)(10 s^3 - 15 s^4 + 6 s^5)`, :math:`s = t / T`;
- :func:`sinusoid`: :math:`q(t) = c + A \sin(2\pi f t + \varphi)` per joint;
- :func:`from_trajectory`: a recorded :class:`~twolink_pin.simulation.trajectory.Trajectory`;
- :func:`poses` and :func:`pose_grid`: poses to hold (``v = a = 0``), e.g. for gravity
  balancing.

Every maker checks the sample count before allocating: at most ``max_samples``
(default :data:`MAX_SAMPLES`, 10^6: about 20 s of torque analysis on one core, 100 MB of
samples for two joints; pass ``max_samples=`` to raise it), and a grid's count is the
product of its axes' counts, computed exactly.  The peak velocity and acceleration a
duration implies must be finite, so a duration of 1e-300 s is refused naming it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..checks import FloatArray, finite_array, integer, positive, vector
from ..errors import StateError
from ..model.arm import Arm
from ..simulation.trajectory import Trajectory


@dataclass(frozen=True)
class Motion:
    """Samples of a prescribed motion. N samples, nv joints.

    Attributes:
        t: Sample times [s], ``(N,)`` (the sample index for a set of poses).
        q: Angles [rad], ``(N, nv)``.
        v: Velocities [rad/s], ``(N, nv)``.
        a: Accelerations [rad/s^2], ``(N, nv)``.
        weights: Quadrature weights, ``(N,)``, summing to 1: ``mean(x) = sum(w x)``.
        kind: ``"quintic"``, ``"sinusoid"``, ``"trajectory"`` or ``"poses"``.
        description: One line saying what the motion is.
    """

    t: FloatArray
    q: FloatArray
    v: FloatArray
    a: FloatArray
    weights: FloatArray
    kind: str
    description: str

    def __post_init__(self) -> None:
        q = np.asarray(self.q, dtype=float)
        if q.ndim != 2 or q.shape[0] < 1:
            raise StateError(f"motion q must have shape (N, nv), got {q.shape}", name="q", value=q.shape)
        for name in ("t", "q", "v", "a", "weights"):
            arr = np.array(getattr(self, name), dtype=float)
            want = (q.shape[0],) if name in ("t", "weights") else q.shape
            if arr.shape != want:
                raise StateError(f"motion {name} must have shape {want}, got {arr.shape}", name=name,
                                 expected=f"shape {want}", value=arr.shape)
            if not np.all(np.isfinite(arr)):
                raise StateError(f"motion {name} has non-finite entries", name=name)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def nv(self) -> int:
        """Number of joints (columns of ``q``)."""
        return self.q.shape[1]

    @property
    def timed(self) -> bool:
        """False for a set of poses (no time axis: no work, no power)."""
        return self.kind != "poses"

    @property
    def duration(self) -> float:
        """``t[-1] - t[0]`` [s] (0 for a set of poses)."""
        return float(self.t[-1] - self.t[0]) if self.timed else 0.0

    def __len__(self) -> int:
        return self.t.shape[0]

    def check_arm(self, arm: Arm) -> None:
        """Raise :class:`StateError` unless the motion has one column per joint of ``arm``."""
        if self.nv != arm.nv:
            raise StateError(
                f"the motion has {self.nv} joint(s) but the arm {arm.source} has {arm.nv} "
                f"({', '.join(arm.joint_names)})",
                name="motion", expected=f"{arm.nv} joints", value=self.nv,
            )


def trapezoid_weights(t: FloatArray) -> FloatArray:
    """Weights ``w`` (sum 1) with ``sum(w f) = trapz(f, t) / (t[-1] - t[0])``."""
    dt = np.diff(t)
    w = np.zeros_like(t)
    w[:-1] += 0.5 * dt
    w[1:] += 0.5 * dt
    return w / (t[-1] - t[0])


def _per_joint(x: ArrayLike, name: str, nv: int) -> FloatArray:
    arr = vector(x, name)
    return np.full(nv, arr[0]) if arr.shape[0] == 1 else vector(arr, name, nv)


#: Default largest number of samples (or poses) of a motion.
MAX_SAMPLES = 1_000_000


def _samples(samples: int, max_samples: int = MAX_SAMPLES, what: str = "samples") -> int:
    n = integer(samples, what, minimum=2 if what == "samples" else 1)
    limit = integer(max_samples, "max_samples", minimum=1)
    if n > limit:
        raise StateError(f"{what} = {n} is over the limit of {limit} (max_samples= or --max-samples raises it)",
                         name=what, expected=f"at most {limit}", value=n)
    return n


def _finite_rates(what: str, name: str, value: float, peak_v: float, peak_a: float) -> None:
    """Refuse a motion whose peak velocity [rad/s] or acceleration [rad/s^2] is not finite,
    naming the argument ``name`` (= ``value``) that made it so."""
    if not (np.isfinite(peak_v) and np.isfinite(peak_a)):
        raise StateError(f"{name} = {value!r} makes the {what}'s peak velocity or acceleration overflow "
                         f"({peak_v:.3g} rad/s, {peak_a:.3g} rad/s^2)", name=name, value=value)


def quintic(q_start: ArrayLike, q_end: ArrayLike, duration: float, samples: int = 201, *,
            max_samples: int = MAX_SAMPLES) -> Motion:
    """Rest-to-rest quintic move from ``q_start`` to ``q_end`` [rad] in ``duration`` [s].

    Zero velocity and acceleration at both ends; peak speed ``1.875 |dq| / T``, peak
    acceleration ``5.77 |dq| / T^2``.

    Raises:
        StateError: non-finite angles, a duration that is not > 0 or whose peak rates
            overflow, or ``samples`` not in 2..``max_samples``.
    """
    qa = vector(q_start, "q_start")
    qb = vector(q_end, "q_end", qa.shape[0])
    duration = positive(duration, "duration", "s")
    n = _samples(samples, max_samples)
    with np.errstate(over="ignore", invalid="ignore"):
        move = float(np.max(np.abs(qb - qa))) if qa.size else 0.0
        if not np.isfinite(move):
            raise StateError(f"the quintic's move q_end - q_start overflows ({move})", name="q_end")
        _finite_rates("quintic", "duration", duration, 1.875 * move / duration, 5.7735 * move / duration / duration)
    t = np.linspace(0.0, duration, n)
    s = (t / duration)[:, np.newaxis]
    d = (qb - qa)[np.newaxis, :]
    q = qa + d * (10 * s**3 - 15 * s**4 + 6 * s**5)
    v = d * (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    a = d * (60 * s - 180 * s**2 + 120 * s**3) / duration / duration  # not duration**2: a float's ** raises
    desc = (f"quintic from ({', '.join(f'{x:.4g}' for x in qa)}) to ({', '.join(f'{x:.4g}' for x in qb)}) rad "
            f"in {duration:g} s")
    return Motion(t=t, q=q, v=v, a=a, weights=trapezoid_weights(t), kind="quintic", description=desc)


def sinusoid(centre: ArrayLike, amplitude: ArrayLike, frequency_hz: ArrayLike, duration: float,
             phase: ArrayLike = 0.0, samples: int | None = None, *, max_samples: int = MAX_SAMPLES) -> Motion:
    """``q(t) = centre + amplitude sin(2 pi f t + phase)`` per joint, for ``duration`` [s].

    ``centre``, ``amplitude`` [rad], ``frequency_hz`` [Hz] and ``phase`` [rad] broadcast
    to ``(nv,)``. Default ``samples``: 50 per period of the fastest joint, >= 201.

    Raises:
        StateError: non-finite inputs, a negative frequency, peak rates that overflow, or
            more than ``max_samples`` samples (given, or needed by the default).
    """
    c = vector(centre, "centre")
    nv = c.shape[0]
    amp = _per_joint(amplitude, "amplitude", nv)
    f = _per_joint(frequency_hz, "frequency_hz", nv)
    ph = _per_joint(phase, "phase", nv)
    if np.any(f < 0):
        raise StateError(f"frequency_hz must be >= 0 Hz, got {f.tolist()}", name="frequency_hz", value=f.tolist())
    duration = positive(duration, "duration", "s")
    with np.errstate(over="ignore", invalid="ignore"):
        w_max = 2 * np.pi * float(np.max(f))
        a_max = float(np.max(np.abs(amp)))
        _finite_rates("sinusoid", "frequency_hz", float(np.max(f)), a_max * w_max, a_max * w_max * w_max)
        if samples is None:
            needed = 50.0 * float(np.max(f)) * duration
            if not needed < integer(max_samples, "max_samples", minimum=1):
                raise StateError(f"a sinusoid of {float(np.max(f)):g} Hz for {duration:g} s needs {needed:.3g} "
                                 f"samples (50 a period), over the limit of {max_samples} (max_samples= or "
                                 "--max-samples raises it)", name="samples", value=needed)
            samples = max(201, int(np.ceil(needed)) + 1)
    t = np.linspace(0.0, duration, _samples(samples, max_samples))
    w = 2 * np.pi * f
    arg = w[np.newaxis, :] * t[:, np.newaxis] + ph
    q = c + amp * np.sin(arg)
    v = amp * w * np.cos(arg)
    a = -amp * w**2 * np.sin(arg)
    desc = (f"sinusoid about ({', '.join(f'{x:.4g}' for x in c)}) rad, amplitude "
            f"({', '.join(f'{x:.4g}' for x in amp)}) rad at ({', '.join(f'{x:.4g}' for x in f)}) Hz for {duration:g} s")
    return Motion(t=t, q=q, v=v, a=a, weights=trapezoid_weights(t), kind="sinusoid", description=desc)


def from_trajectory(trajectory: Trajectory) -> Motion:
    """The recorded motion ``(q, v, a)`` of a :class:`Trajectory` (at least 2 samples)."""
    if len(trajectory) < 2:
        raise StateError(f"a recorded trajectory needs >= 2 samples, got {len(trajectory)}", name="trajectory")
    t = np.asarray(trajectory.t, dtype=float)
    if np.any(np.diff(t) <= 0):
        raise StateError("the trajectory's times must be strictly increasing", name="trajectory")
    src = trajectory.metadata.source
    return Motion(t=t, q=trajectory.q, v=trajectory.v, a=trajectory.a, weights=trapezoid_weights(t),
                  kind="trajectory", description=f"recorded trajectory of {src}, {len(t)} samples over "
                  f"{t[-1] - t[0]:g} s")


def poses(q: ArrayLike | Sequence[ArrayLike], description: str | None = None, *,
          max_samples: int = MAX_SAMPLES) -> Motion:
    """Poses [rad] to hold at rest, ``(N, nv)``, equally weighted (at most ``max_samples``)."""
    try:
        arr = np.asarray(q, dtype=float)
    except (TypeError, ValueError) as err:
        raise StateError(f"poses must be an (N, nv) array of angles, got {q!r}", name="poses") from err
    if arr.ndim == 1:
        arr = arr[np.newaxis, :]
    if arr.ndim != 2 or arr.shape[0] < 1:
        raise StateError(f"poses must have shape (N, nv), got {arr.shape}", name="poses", value=arr.shape)
    n = _samples(arr.shape[0], max_samples, "poses")
    zeros = np.zeros_like(arr)
    return Motion(t=np.arange(n, dtype=float), q=arr, v=zeros, a=zeros, weights=np.full(n, 1.0 / n),
                  kind="poses", description=description or f"{n} poses held at rest")


def pose_grid(bounds: ArrayLike, counts: int | Sequence[int], *, max_samples: int = MAX_SAMPLES) -> Motion:
    """A grid of poses to hold: ``bounds`` ``(nv, 2)`` [rad], ``counts`` points per joint.

    Raises:
        StateError: bad bounds or counts, or more than ``max_samples`` poses in all (the
            product of the counts, checked before anything is allocated).
    """
    box = finite_array(bounds, "bounds")
    if box.ndim != 2 or box.shape[1] != 2:
        raise StateError(f"pose grid bounds must have shape (nv, 2), got {box.shape}", name="bounds")
    if isinstance(counts, (str, bytes)) or not isinstance(counts, Iterable):
        n = [integer(counts, "counts", minimum=1)] * box.shape[0]  # one count for every joint
    else:
        n = [integer(c, "counts", minimum=1) for c in counts]
    if len(n) != box.shape[0] or any(c < 1 for c in n):
        raise StateError(f"pose grid counts must be >= 1, one per joint, got {counts!r}", name="counts")
    total = math.prod(n)  # exact: Python integers
    limit = integer(max_samples, "max_samples", minimum=1)
    if total > limit:
        raise StateError(f"the pose grid {' x '.join(map(str, n))} has {total} poses, over the limit of {limit} "
                         "(max_samples= or --max-samples raises it)", name="counts", value=total)
    for i, (lo, hi) in enumerate(box):
        if lo > hi or (lo == hi and n[i] > 1):
            raise StateError(f"pose grid range for joint {i + 1} is empty: [{lo:g}, {hi:g}] rad", name="bounds",
                             value=(float(lo), float(hi)))
    axes = [np.linspace(lo, hi, c) for (lo, hi), c in zip(box, n)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, box.shape[0])
    desc = "grid of " + " x ".join(f"{c} in [{lo:.4g}, {hi:.4g}]" for (lo, hi), c in zip(box, n)) + " rad, at rest"
    return poses(grid, desc, max_samples=limit)
