r"""All static equilibria of an arm in an angle box, and their stability.

An equilibrium under a constant motor torque :math:`\tau` (zero by default) solves

.. math::

    r(q) = G(q) + K (q - q_0) - \tau = 0, \qquad q \in [lo_1, hi_1] \times \dots

It is found by damped Newton (Levenberg-Marquardt) root finding with the analytic
Jacobian :math:`H = \partial G/\partial q + K`, run from every point of a grid over
the box at once, polished by Newton steps, deduplicated, and classified by
the eigenvalues of :math:`H`: all positive is a stable equilibrium (a minimum of the
potential), any negative is unstable (a saddle or maximum; the number of negative
eigenvalues is its index), a zero eigenvalue is degenerate (not isolated, or where the
second-order test says nothing).

Angles are not wrapped: with springs, ``q`` and ``q + 2 pi`` are different poses.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.stats.qmc
from numpy.typing import ArrayLike

from ..checks import FloatArray, joint_vector
from ..errors import PhysicsWarning, StateError
from ..model.arm import Arm
from ..model.passive import spring_torque
from ..model.statics import potential_energy, potential_hessian, static_residual
from ._checks import angle_box

DEFAULT_SPACING = math.pi / 6.0  # [rad] between grid starting points
DEFAULT_MAX_STARTS = 4096


@dataclass(frozen=True)
class Equilibrium:
    """One static equilibrium.

    Attributes:
        q: The pose [rad], shape ``(nv,)``.
        residual: ``max |G(q) + K (q - q0) - tau|`` [N m] at ``q``.
        hessian: ``dG/dq + K`` [N m/rad], shape ``(nv, nv)``.
        eigenvalues: Eigenvalues of the Hessian [N m/rad], ascending.
        kind: ``"stable"``, ``"unstable"`` or ``"degenerate"``.
        index: Number of negative Hessian eigenvalues (0 for a minimum).
        potential_energy: Gravity plus spring energy [J] at ``q``.
    """

    q: FloatArray
    residual: float
    hessian: FloatArray
    eigenvalues: FloatArray
    kind: str
    index: int
    potential_energy: float

    @property
    def stable(self) -> bool:
        """Whether the pose is a strict minimum of the potential energy (``kind == "stable"``)."""
        return self.kind == "stable"

    def to_dict(self) -> dict:
        """The record as JSON-ready values (arrays as lists, same units as the fields)."""
        return {
            "q": self.q.tolist(), "residual": self.residual, "hessian": self.hessian.tolist(),
            "eigenvalues": self.eigenvalues.tolist(), "kind": self.kind, "index": self.index,
            "potential_energy": self.potential_energy,
        }


def classify(arm: Arm, q: ArrayLike, tau: ArrayLike | None = None, *, rtol: float = 1e-9) -> Equilibrium:
    """The :class:`Equilibrium` record of pose ``q`` (whether or not it balances).

    An eigenvalue counts as zero when ``|lambda| <= rtol * max(1, max |lambda|)``.
    """
    q = joint_vector(q, "q", arm.joint_names)
    h = potential_hessian(arm, q)
    eig = np.asarray(np.linalg.eigvalsh(h), dtype=np.float64)
    zero = rtol * max(1.0, float(np.max(np.abs(eig))))
    index = int(np.sum(eig < -zero))
    if index > 0:
        kind = "unstable"
    elif np.any(np.abs(eig) <= zero):
        kind = "degenerate"
    else:
        kind = "stable"
    return Equilibrium(
        q=q, residual=float(np.max(np.abs(static_residual(arm, q, tau)))), hessian=h, eigenvalues=eig,
        kind=kind, index=index, potential_energy=potential_energy(arm, q),
    )


def starting_points(box: FloatArray, spacing: float = DEFAULT_SPACING,
                    max_starts: int = DEFAULT_MAX_STARTS, seed: int = 0) -> FloatArray:
    """Starting points over ``box`` (shape ``(nv, 2)``), shape ``(S, nv)``.

    A full grid with at most ``spacing`` [rad] between neighbours when it has at most
    ``max_starts`` points; otherwise ``max_starts`` scrambled Sobol points (seeded).
    """
    counts = [max(2, math.ceil((hi - lo) / spacing) + 1) for lo, hi in box]
    if math.prod(counts) <= max_starts:
        axes = [np.linspace(lo, hi, n) for (lo, hi), n in zip(box, counts)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(box))
    sampler = scipy.stats.qmc.Sobol(d=len(box), scramble=True, seed=seed)
    unit = sampler.random(2 ** math.ceil(math.log2(max_starts)))[:max_starts]
    return scipy.stats.qmc.scale(unit, box[:, 0], box[:, 1])


def _polish(arm: Arm, q: FloatArray, tau: FloatArray | None, iterations: int = 8) -> FloatArray:
    """Newton steps on r(q) = 0 until the residual stops shrinking."""
    best = q
    best_r = float(np.max(np.abs(static_residual(arm, q, tau))))
    for _ in range(iterations):
        try:
            step = np.linalg.solve(potential_hessian(arm, best), static_residual(arm, best, tau))
        except np.linalg.LinAlgError:
            break
        trial = best - step
        r = float(np.max(np.abs(static_residual(arm, trial, tau))))
        if not r < best_r:
            break
        best, best_r = trial, r
        if best_r == 0.0:
            break
    return best


def _residual_and_hessian(arm: Arm, x: FloatArray, tau: FloatArray | None) -> tuple[FloatArray, FloatArray]:
    """``r = G + K (q - q0) - tau`` ``(S, nv)`` and ``H = dG/dq + K`` ``(S, nv, nv)`` at the rows of ``x``."""
    model, data = arm.model, arm.model.createData()
    k, q0 = arm.stiffness, arm.rest_angles
    r = np.empty_like(x)
    h = np.empty(x.shape + (x.shape[1],))
    for i, q in enumerate(x):
        r[i] = pin.computeGeneralizedGravity(model, data, q)
        h[i] = pin.computeGeneralizedGravityDerivatives(model, data, q)
    r -= spring_torque(k, q0, x)
    if tau is not None:
        r -= tau
    h += np.diag(k)
    return r, h


def _solve_batch(arm: Arm, starts: FloatArray, tau: FloatArray | None, box: FloatArray,
                 iterations: int = 60, max_step: float = 0.5) -> FloatArray:
    """Levenberg-Marquardt on r(q) = 0 from every start at once; returns the end points ``(S, nv)``.

    Steps are damped (``(H^T H + mu I) dq = -H^T r``, ``mu`` adapted per start) and
    capped at ``max_step`` [rad], so that a start converges to a root near it rather
    than jumping across the box.  Starts that leave the box by more than its width stop.
    """
    x = starts.astype(float).copy()
    r, h = _residual_and_hessian(arm, x, tau)
    cost = np.sum(r**2, axis=1)
    mu = np.full(len(x), 1e-6)
    active = np.ones(len(x), dtype=bool)
    width = box[:, 1] - box[:, 0]
    eye = np.eye(x.shape[1])
    for _ in range(iterations):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        hi, ri = h[idx], r[idx]
        hth = np.einsum("sji,sjk->sik", hi, hi)
        scale = np.maximum(np.trace(hth, axis1=1, axis2=2) / x.shape[1], 1e-300)
        lhs = hth + (mu[idx] * scale)[:, None, None] * eye
        step = -np.linalg.solve(lhs, np.einsum("sji,sj->si", hi, ri)[..., None])[..., 0]
        norm = np.max(np.abs(step), axis=1)
        step *= np.minimum(1.0, max_step / np.maximum(norm, 1e-300))[:, None]
        trial = x[idx] + step
        r_new, h_new = _residual_and_hessian(arm, trial, tau)
        cost_new = np.sum(r_new**2, axis=1)
        better = cost_new < cost[idx]
        good = idx[better]
        x[good], r[good], h[good], cost[good] = trial[better], r_new[better], h_new[better], cost_new[better]
        mu[good] = np.maximum(mu[good] / 10.0, 1e-12)
        mu[idx[~better]] *= 10.0
        outside = np.any((x[idx] < box[:, 0] - width) | (x[idx] > box[:, 1] + width), axis=1)
        done = (cost[idx] <= 1e-28) | (norm <= 1e-14 * np.maximum(1.0, np.max(np.abs(x[idx]), axis=1))) \
            | (mu[idx] > 1e12) | outside
        active[idx[done]] = False
    return x


def find_equilibria(
    arm: Arm,
    bounds: Sequence[Sequence[float]] | ArrayLike | None = None,
    *,
    tau: ArrayLike | None = None,
    spacing: float = DEFAULT_SPACING,
    max_starts: int = DEFAULT_MAX_STARTS,
    tol: float = 1e-10,
    merge_tol: float = 1e-6,
    seed: int = 0,
) -> list[Equilibrium]:
    """Every static equilibrium of ``arm`` in the angle box ``bounds``.

    Args:
        arm: The arm (its springs are included).
        bounds: ``(lo, hi)`` [rad] per joint, shape ``(nv, 2)``, or one pair for all
            joints; default ``(-pi, pi)`` for each joint. Ends are included.
        tau: Constant motor torque [N m], shape ``(nv,)``; default zero.
        spacing: Largest distance [rad] between grid starting points along a joint.
        max_starts: Above this many grid points, use this many Sobol points instead.
        tol: Largest accepted residual ``max |G + K (q - q0) - tau|`` [N m].
        merge_tol: Solutions closer than this [rad] (max norm) are one equilibrium.
        seed: Seed of the Sobol points (used only for large boxes).

    Returns:
        The equilibria, sorted by potential energy (lowest first).

    Raises:
        StateError: an empty box (``lo >= hi``), a wrong shape, a bad ``tau``.

    Warns:
        PhysicsWarning: when degenerate equilibria are found (a continuum, e.g. a joint
            with neither gravity load nor spring): the list then holds samples of it.

    A root can be missed only if no starting point lies in its basin; with the default
    spacing (30 degrees) a root would have to sit in a basin narrower than that.
    """
    box = angle_box(arm, bounds)
    tau_vec = None if tau is None else joint_vector(tau, "tau", arm.joint_names)
    if not (np.isfinite(spacing) and spacing > 0):
        raise StateError(f"spacing must be > 0 rad, got {spacing!r}", name="spacing", value=spacing)
    starts = starting_points(box, spacing, max_starts, seed)
    slack = 1e-9 * np.maximum(1.0, np.abs(box))
    found: list[FloatArray] = []
    for q in _solve_batch(arm, starts, tau_vec, box):
        q = _polish(arm, q, tau_vec)
        if np.any(q < box[:, 0] - slack[:, 0]) or np.any(q > box[:, 1] + slack[:, 1]):
            continue
        if np.max(np.abs(static_residual(arm, q, tau_vec))) > tol:
            continue
        if found and np.min(np.max(np.abs(np.asarray(found) - q), axis=1)) <= merge_tol:
            continue
        found.append(q)
    out = sorted((classify(arm, q, tau_vec) for q in found), key=lambda e: (e.potential_energy, tuple(e.q)))
    if any(e.kind == "degenerate" for e in out):
        warnings.warn(
            f"{arm.source}: some equilibria are degenerate (a zero Hessian eigenvalue); they may form a "
            "continuum, of which the list holds only samples",
            PhysicsWarning, stacklevel=2,
        )
    return out
