r"""Natural frequencies, damping ratios and mode shapes of an arm about a rest pose.

About a pose :math:`\bar q` held at rest (an equilibrium, or a pose held by a constant
torque) the undamped modes solve the symmetric generalised eigenproblem

.. math::

    H \phi = \omega^2 M \phi, \qquad H = \partial G/\partial q + K, \quad M = M(\bar q)

(:math:`\phi^T M \phi = 1`).  :math:`\omega^2 > 0` is an oscillation at
:math:`f = \omega / 2\pi` [Hz]; :math:`\omega^2 < 0` is a divergence with growth rate
:math:`\sqrt{-\omega^2}` [1/s] (an unstable pose).  Damping is taken from the exact
eigenvalues :math:`\lambda` of the state matrix ``A`` of :func:`linearise`, matched to
each undamped mode by the modal assurance criterion (MAC) of their shapes:
:math:`\zeta = -\mathrm{Re}\,\lambda / |\lambda|`, the damped frequency
:math:`|\mathrm{Im}\,\lambda| / 2\pi` (MATLAB ``damp`` conventions).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from ..checks import FloatArray
from ..model.arm import Arm
from ..model.linearisation import LinearModel, linearise
from ..model.statics import potential_hessian


@dataclass(frozen=True)
class Mode:
    """One mode of the arm about a rest pose.

    Attributes:
        omega_squared: Eigenvalue of ``H phi = w^2 M phi`` [1/s^2].
        frequency_hz: Undamped natural frequency ``sqrt(w^2) / 2 pi`` [Hz] (0 if unstable).
        growth_rate: ``sqrt(-w^2)`` [1/s] for an unstable mode, else 0.
        eigenvalue: The matched eigenvalue of ``A`` [1/s] (complex).
        damping_ratio: ``-Re(lambda) / |lambda|`` (0 undamped, 1 critical, < 0 growing).
        damped_frequency_hz: ``|Im(lambda)| / 2 pi`` [Hz].
        shape: Mode shape ``phi`` [rad], ``(nv,)``, scaled so its largest entry is +1.
        mac: Modal assurance criterion of the match between ``phi`` and the eigenvector
            of ``A`` (1 = same shape; below 1 when damping couples the modes).
    """

    omega_squared: float
    frequency_hz: float
    growth_rate: float
    eigenvalue: complex
    damping_ratio: float
    damped_frequency_hz: float
    shape: FloatArray
    mac: float

    @property
    def stable(self) -> bool:
        """An oscillation (``w^2 > 0``); a zero mode (``w^2 = 0``, neutral) is not."""
        return self.omega_squared > 0.0

    @property
    def kind(self) -> str:
        """``"oscillating"``, ``"neutral"`` (w^2 = 0: the joint carries no load) or ``"diverging"``."""
        return "oscillating" if self.omega_squared > 0 else ("neutral" if self.omega_squared == 0 else "diverging")

    @property
    def period(self) -> float:
        """Undamped period ``1 / f`` [s] (``inf`` for an unstable or zero mode)."""
        return 1.0 / self.frequency_hz if self.frequency_hz > 0 else float("inf")

    def to_dict(self) -> dict:
        """The mode as JSON-ready values (complex numbers as ``[re, im]``, same units as the fields)."""
        return {
            "omega_squared": self.omega_squared, "frequency_hz": self.frequency_hz,
            "growth_rate": self.growth_rate,
            "eigenvalue": [self.eigenvalue.real, self.eigenvalue.imag],
            "damping_ratio": self.damping_ratio, "damped_frequency_hz": self.damped_frequency_hz,
            "shape": self.shape.tolist(), "mac": self.mac, "stable": self.stable, "kind": self.kind,
        }


@dataclass(frozen=True)
class ModalAnalysis:
    """The modes of an arm about ``q``, slowest first.

    Attributes:
        q: The pose [rad].
        tau: The constant torque [N m] that holds it (zero at a free equilibrium).
        modes: The :class:`Mode` list (``nv`` entries), by increasing ``omega_squared``.
        linear_model: The :class:`LinearModel` the eigenvalues came from.
        eigenvalues: All ``2 nv`` eigenvalues of ``A`` [1/s].
        stiffness: ``H = dG/dq + K`` [N m/rad].
    """

    q: FloatArray
    tau: FloatArray
    modes: tuple[Mode, ...]
    linear_model: LinearModel
    eigenvalues: NDArray[np.complex128]
    stiffness: FloatArray

    @property
    def frequencies_hz(self) -> FloatArray:
        """Undamped natural frequency of each mode [Hz], slowest first."""
        return np.array([m.frequency_hz for m in self.modes])

    @property
    def stable(self) -> bool:
        """Asymptotically or marginally stable: no eigenvalue of ``A`` with ``Re > 0``."""
        scale = max(1.0, float(np.max(np.abs(self.eigenvalues))))
        return bool(np.all(self.eigenvalues.real <= 1e-9 * scale))

    def to_dict(self) -> dict:
        """The analysis as JSON-ready values (eigenvalues as ``[re, im]`` [1/s])."""
        return {
            "q": self.q.tolist(), "tau": self.tau.tolist(), "stable": self.stable,
            "modes": [m.to_dict() for m in self.modes],
            "eigenvalues": [[z.real, z.imag] for z in self.eigenvalues],
            "stiffness": self.stiffness.tolist(),
        }


def _mac(phi: FloatArray, psi: NDArray[np.complex128], m: FloatArray) -> float:
    num = abs(np.vdot(phi, m @ psi)) ** 2
    den = float(phi @ m @ phi) * float(np.real(np.vdot(psi, m @ psi)))
    return float(num / den) if den > 0 else 0.0


def modal_analysis(arm: Arm, q: ArrayLike) -> ModalAnalysis:
    """The modes of ``arm`` about the rest pose ``q`` [rad] (velocity zero).

    When ``q`` is not a free equilibrium, the pose is held by the constant torque
    ``G(q) + K (q - q0)`` and the modes are those of the held arm.
    """
    model = linearise(arm, q)
    q = model.q
    h = potential_hessian(arm, q)
    m = model.mass_matrix
    w2, phi = scipy.linalg.eigh(h, m)
    # a joint with neither gravity load nor spring has w^2 = 0 up to rounding: make it exact
    w2 = np.where(np.abs(w2) <= 1e-9 * max(1.0, float(np.max(np.abs(w2)))), 0.0, w2)
    lam, vec = np.linalg.eig(model.A)
    nv = arm.nv
    # Candidate eigenvalues: one of each complex pair (Im > 0) and every real one.
    scale = max(1.0, float(np.max(np.abs(lam))))
    cand = [j for j in range(2 * nv) if lam[j].imag > 1e-12 * scale or abs(lam[j].imag) <= 1e-12 * scale]
    mac = np.array([[_mac(phi[:, i], vec[:nv, j], m) for j in cand] for i in range(nv)])
    # Prefer the better-matching shape; among real pairs (same shape), the least stable root.
    tie = np.array([lam[j].real for j in cand]) / scale * 1e-6
    rows, cols = scipy.optimize.linear_sum_assignment(-(mac + tie[np.newaxis, :]))
    modes = []
    for i, c in zip(rows, cols):
        z = complex(lam[cand[c]])
        z = complex(0.0 if abs(z.real) <= 1e-12 * scale else z.real,
                    0.0 if abs(z.imag) <= 1e-12 * scale else z.imag)
        if abs(z) <= 1e-7 * scale:  # a neutral mode: |lambda| ~ sqrt(rounding of w^2)
            z = 0j
        shape = phi[:, i] / phi[np.argmax(np.abs(phi[:, i])), i]
        ws = float(w2[i])
        modes.append(Mode(
            omega_squared=ws,
            frequency_hz=float(np.sqrt(ws) / (2 * np.pi)) if ws > 0 else 0.0,
            growth_rate=float(np.sqrt(-ws)) if ws < 0 else 0.0,
            eigenvalue=z,
            damping_ratio=float(-z.real / abs(z)) + 0.0 if abs(z) > 0 else 0.0,  # + 0.0: no -0
            damped_frequency_hz=float(abs(z.imag) / (2 * np.pi)),
            shape=shape,
            mac=float(mac[i, c]),
        ))
    return ModalAnalysis(q=q, tau=model.tau, modes=tuple(modes), linear_model=model, eigenvalues=lam,
                         stiffness=h)
