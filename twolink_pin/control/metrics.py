r"""What a closed-loop run cost and how well it tracked: from the run's own samples and ledger.

For a :class:`~twolink_pin.simulation.trajectory.Trajectory` driven by a controller, per joint ``i``:

- tracking error :math:`e_i(t) = q_{ref,i}(t) - q_i(t)`: its maximum, RMS and final value [rad];
- torque: peak :math:`\max_t |\tau_i|` and RMS [N m];
- motor energy from the power :math:`P_i = \tau_i \dot q_i`: positive work
  :math:`\int \max(P_i, 0)\,dt` (what a motor that cannot regenerate spends) and absolute
  work :math:`\int |P_i|\,dt` [J], each exact for a power linear between samples; the
  net work :math:`\int \tau^T \dot q\,dt` is the run's own ledger (``input_work``),
  integrated with the motion;
- saturation: where the law asked for more than the limit, the fraction of the run and
  the first time it did, and the largest torque it asked for [N m].
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..analysis.torques import positive_part_integral
from ..checks import FloatArray, json_compatible
from ..model.arm import Arm
from ..simulation.motion import simulate
from ..simulation.trajectory import Trajectory
from .base import Controller

ReferenceFunction = Callable[[float], FloatArray]


@dataclass(frozen=True)
class Saturation:
    """Where the controller's law exceeded its torque limit (per joint, ``(nv,)`` each).

    Attributes:
        fraction: Fraction of the run's duration spent saturated.
        first_time: First sample time [s] it was saturated (NaN: never).
        demanded_peak: Largest ``|tau_law|`` asked for [N m].
        limit: The limit [N m] (inf where there is none).
    """

    fraction: FloatArray
    first_time: FloatArray
    demanded_peak: FloatArray
    limit: FloatArray

    @property
    def hit(self) -> bool:
        """Whether any joint saturated at any sample."""
        return bool(np.any(self.fraction > 0))

    def message(self, joint_names: tuple[str, ...]) -> str:
        """One line per saturated joint, or ``"torque limit never reached"``."""
        lines = [f"torque limit {self.limit[i]:g} N m hit on joint {name}: {self.fraction[i]:.1%} of the run, first "
                 f"at t = {self.first_time[i]:.4g} s, law asked for up to {self.demanded_peak[i]:.4g} N m"
                 for i, name in enumerate(joint_names) if self.fraction[i] > 0]
        return "\n".join(lines) if lines else "torque limit never reached"


@dataclass(frozen=True)
class ControlReport:
    """Tracking and cost of one closed-loop run (per joint ``(nv,)`` unless said).

    Attributes:
        controller: The controller's one-line description.
        error_max: ``max |e|`` [rad].
        error_rms: RMS of ``e`` over time [rad].
        error_final: ``|e|`` at the last sample [rad].
        peak_torque: ``max |tau|`` [N m].
        rms_torque: RMS torque [N m].
        positive_work: ``int max(tau v, 0) dt`` [J].
        absolute_work: ``int |tau v| dt`` [J].
        net_work: The ledger's ``int tau^T v dt`` at the end [J] (a number).
        net_work_sampled: The same from the sampled power (trapezoid) [J]: agrees with the
            ledger to the sampling's accuracy.
        saturation: The :class:`Saturation` record (``None`` without a limit).
    """

    controller: str
    joint_names: tuple[str, ...]
    error_max: FloatArray
    error_rms: FloatArray
    error_final: FloatArray
    peak_torque: FloatArray
    rms_torque: FloatArray
    positive_work: FloatArray
    absolute_work: FloatArray
    net_work: float
    net_work_sampled: float
    saturation: Saturation | None

    def table(self) -> str:
        """The report as a Markdown table (one row per joint) and the saturation lines."""
        head = ("| joint | max error [rad] | RMS error [rad] | final error [rad] | peak torque [N m] | "
                "RMS torque [N m] | positive work [J] | absolute work [J] |\n"
                "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n")
        rows = "\n".join(
            f"| {n} | {self.error_max[i]:.3e} | {self.error_rms[i]:.3e} | {self.error_final[i]:.3e} | "
            f"{self.peak_torque[i]:.4g} | {self.rms_torque[i]:.4g} | {self.positive_work[i]:.4g} | "
            f"{self.absolute_work[i]:.4g} |" for i, n in enumerate(self.joint_names))
        tail = f"\n\nnet motor work (ledger) {self.net_work:.6g} J"
        if self.saturation is not None:
            tail += "\n" + self.saturation.message(self.joint_names)
        return head + rows + tail

    def to_dict(self) -> dict:
        """JSON-ready values [rad, N m, J]."""
        out = {k: json_compatible(getattr(self, k)) for k in (
            "controller", "joint_names", "error_max", "error_rms", "error_final", "peak_torque", "rms_torque",
            "positive_work", "absolute_work", "net_work", "net_work_sampled")}
        out["saturation"] = None if self.saturation is None else json_compatible(self.saturation.__dict__)
        return out


def _time_average(x: FloatArray, t: FloatArray) -> FloatArray:
    span = float(t[-1] - t[0])
    return np.asarray(np.trapezoid(x, t, axis=0), dtype=float) / span if span > 0 else x[0]


def control_report(trajectory: Trajectory, controller: Controller,
                   reference: ReferenceFunction | None = None) -> ControlReport:
    """The :class:`ControlReport` of a run of ``controller``.

    Args:
        trajectory: The run (its ``tau`` is the torque applied at the samples).
        controller: The controller that drove it (its unsaturated law is re-evaluated at
            the samples for the saturation record).
        reference: ``q_ref(t)`` [rad]; default the controller's own :meth:`~Controller.target`.
    """
    t, q, v, tau = trajectory.t, trajectory.q, trajectory.v, trajectory.tau
    ref = reference or controller.target
    err = np.array([ref(float(ti)) for ti in t]) - q
    power = tau * v
    positive = positive_part_integral(power, t)
    absolute = positive + positive_part_integral(-power, t)
    saturation = None
    if controller.torque_limit is not None:
        law = np.array([controller.law(float(ti), q[i], v[i]) for i, ti in enumerate(t)])
        over = np.abs(law) > controller.torque_limit * (1 + 1e-12)
        weights = np.zeros(len(t))
        if len(t) > 1:
            dt = np.diff(t)
            weights[:-1] += 0.5 * dt
            weights[1:] += 0.5 * dt
            weights /= t[-1] - t[0]
        first = np.array([float(t[np.flatnonzero(over[:, j])[0]]) if over[:, j].any() else np.nan
                          for j in range(q.shape[1])])
        saturation = Saturation(fraction=weights @ over, first_time=first, demanded_peak=np.max(np.abs(law), axis=0),
                                limit=controller.torque_limit.copy())
    return ControlReport(
        controller=controller.describe(), joint_names=trajectory.joint_names,
        error_max=np.max(np.abs(err), axis=0), error_rms=np.sqrt(_time_average(err**2, t)),
        error_final=np.abs(err[-1]), peak_torque=np.max(np.abs(tau), axis=0),
        rms_torque=np.sqrt(_time_average(tau**2, t)), positive_work=positive, absolute_work=absolute,
        net_work=float(trajectory.input_work[-1]),
        net_work_sampled=float(np.trapezoid(power.sum(axis=1), t)), saturation=saturation,
    )


def run_controller(arm: Arm, controller: Controller, q0: ArrayLike, v0: ArrayLike | None, t_final: float, *,
                   samples: int | None = None, rtol: float = 1e-9, atol: float = 1e-11,
                   max_step: float | None = None) -> tuple[Trajectory, ControlReport]:
    """Simulate ``arm`` under ``controller`` from ``(q0, v0)`` for ``t_final`` [s]; return the run and its report.

    ``max_step`` [s] bounds the integrator's step (useful when the controller saturates:
    the torque then has kinks the error control has to find).
    """
    v0 = np.zeros(arm.nv) if v0 is None else v0
    options: dict[str, Any] = {} if max_step is None else {"max_step": max_step}
    run = simulate(arm, q0, v0, t_final, samples=samples, torque=controller, rtol=rtol, atol=atol, **options)
    return run, control_report(run, controller)
