r"""A :class:`~twolink_pin.simulation.trajectory.Trajectory` that shows each mode shape in turn.

Mode ``k`` is animated as :math:`q(t) = \bar q + A\,\phi_k \sin(2\pi t / T_d)` for a few
cycles, with a short rest between modes.  ``T_d`` is a display period (the same for
every mode, so a 20 Hz mode is not a blur); each mode's true frequency is kept in
``metadata.extra["segments"]``.  This is a picture of the linear modes, not a
simulation: ``tau`` is the constant holding torque, and ``dissipated`` and
``input_work`` are zero.
"""

from __future__ import annotations

import numpy as np

from ..checks import positive
from ..model.arm import Arm
from ..model.energy import Energy
from ..simulation.trajectory import Trajectory, TrajectoryMetadata
from .modes import ModalAnalysis


def mode_trajectory(arm: Arm, analysis: ModalAnalysis, *, amplitude: float = 0.3, cycles: int = 3,
                    display_period: float = 2.0, pause: float = 0.5, fps: float = 60.0) -> Trajectory:
    """The mode shapes of ``analysis`` animated one after the other.

    Args:
        arm: The arm the analysis is of.
        analysis: From :func:`~twolink_pin.analysis.modes.modal_analysis`.
        amplitude: Largest joint excursion [rad] (shapes are scaled to max |entry| = 1).
        cycles: Oscillations shown per mode.
        display_period: Duration of one shown oscillation [s].
        pause: Rest at ``q`` between modes [s].
        fps: Samples per second.
    """
    amplitude = positive(amplitude, "amplitude", "rad")
    display_period = positive(display_period, "display_period", "s")
    fps = positive(fps, "fps", "1/s")
    nv = arm.nv
    ts, qs, vs, as_ = [], [], [], []
    segments = []
    t0 = 0.0
    w = 2 * np.pi / display_period
    for k, mode in enumerate(analysis.modes):
        n = max(2, round(cycles * display_period * fps) + 1)
        s = np.linspace(0.0, cycles * display_period, n)
        if k > 0 and pause <= 0:
            s = s[1:]  # the previous segment ended at this instant, at the same pose
        shape = mode.shape / np.max(np.abs(mode.shape))
        ts.append(t0 + s)
        qs.append(analysis.q + amplitude * np.outer(np.sin(w * s), shape))
        vs.append(amplitude * w * np.outer(np.cos(w * s), shape))
        as_.append(-amplitude * w**2 * np.outer(np.sin(w * s), shape))
        segments.append({"mode": k, "t_start": float(t0), "t_end": float(t0 + s[-1]),
                         "frequency_hz": mode.frequency_hz, "growth_rate": mode.growth_rate,
                         "damping_ratio": mode.damping_ratio, "shape": mode.shape.tolist()})
        t0 += s[-1]
        if pause > 0 and k < len(analysis.modes) - 1:
            m = max(2, round(pause * fps))
            rest = np.arange(1, m) * (pause / m)  # strictly inside the pause: no repeated instants
            ts.append(t0 + rest)
            qs.append(np.tile(analysis.q, (m - 1, 1)))
            vs.append(np.zeros((m - 1, nv)))
            as_.append(np.zeros((m - 1, nv)))
            t0 += pause
    t = np.concatenate(ts)
    q, v, a = np.vstack(qs), np.vstack(vs), np.vstack(as_)
    energies = [arm.energy(qi, vi) for qi, vi in zip(q, v)]
    kinetic, gravity, spring = (np.array([getattr(e, name) for e in energies]) for name in ("kinetic", "gravity",
                                                                                             "spring"))
    metadata = TrajectoryMetadata.of_arm(
        arm, "mode shapes", has_torque=bool(np.any(analysis.tau != 0)),
        extra={"kind": "mode animation", "q": analysis.q.tolist(), "amplitude": amplitude,
               "display_period": display_period, "segments": segments},
    )
    zeros = np.zeros(len(t))
    return Trajectory(
        t=t, q=q, v=v, a=a, tau=np.tile(analysis.tau, (len(t), 1)),
        energy=Energy(kinetic, gravity, spring, kinetic + gravity + spring),
        dissipated=zeros, input_work=zeros, success=True,
        message="mode shapes of the linearised arm (an illustration, not a simulation)", nfev=0, metadata=metadata,
    )
