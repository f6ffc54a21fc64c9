r"""Least-squares identification with standard errors, excitation checks and, for free
motions, the scale fixed by a known quantity.

The stacked equations ``W theta = tau`` (:mod:`.regressor`) are reduced to the base
parameters (:mod:`.base_parameters`), the known parameters moved to the right-hand side,

.. math::

    W_B\,\theta_{\mathrm{base}} = \tau - W_K\,c,

each joint's rows weighted by the inverse of its residual's standard deviation (two
passes) and the columns scaled to unit norm.  The solution is the least-squares one
along every direction the motion excites; along a direction it does not excite (a
singular value below :data:`EXCITATION_TOLERANCE` of the largest) the source arm's
value is kept, and the parameters in it are reported as not excited instead of being
fitted from noise.

Errors in variables (the filter's acceleration noise inside the regressor) are
compensated by subtracting their expected Gram from the normal equations; the standard
errors propagate the angle and torque noise, both estimated from what the smoothing
removes (not the filter's own bias, small while the cut-off is well above the motion's
bandwidth).  Without a motor torque the equations are homogeneous: one known quantity whose
torque is not a combination of the unknown columns (a stiffness, a damping, a base
parameter, or ``inertia="source"``) fixes the scale, and a known quantity that does not
is refused naming what would.  docs/identify.md states the method and its coverage.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin
import scipy.signal
from numpy.typing import NDArray

from ..checks import FloatArray, integer, real
from ..errors import ExcitationWarning, IdentificationError, StateError
from ..model.arm import Arm
from ..simulation.trajectory import Trajectory
from ..work import check_work
from .base_parameters import BaseParameters, base_parameters, fixes_scale, identifiable, structural_regressor
from .filtering import DEFAULT_CUTOFF_HZ, DEFAULT_POLYORDER, sample_rate, savitzky_golay
from .recording import MAX_SAMPLES, Recording
from .regressor import Parameter, parameter_index, parameter_values, regressor, standard_parameters
from .result import Estimate, IdentificationResult, RestAngle

#: A singular value of the scaled regressor below this share of the largest marks a
#: direction the motion does not excite (the parameters in it keep the source's values).
EXCITATION_TOLERANCE = 1e-7
#: A parameter whose share in an unexcited direction exceeds this is reported as not excited.
INVOLVEMENT = 0.1
#: A parameter whose scaled column is explained by the others up to less than this
#: share is reported as weakly excited (its standard error is large).
WEAK_SHARE = 1e-2
#: Conditioning above which the whole problem is reported as poorly excited.
CONDITION_WARNING = 1e4
DERIVATIVE_SOURCES = ("filter", "recorded")


@dataclass(frozen=True)
class _Samples:
    q: FloatArray
    v: FloatArray
    a: FloatArray
    tau: FloatArray
    kernels: FloatArray | None  # (3, window) filter coefficients of q, v, a ("dot" form), None when recorded
    noise: FloatArray | None  # estimated angle noise per joint [rad], None when recorded
    torque_noise: FloatArray | None  # estimated torque noise per joint [N m] (0 without torques), None when recorded


#: Copies of the regressor an identification holds at once (full, base, weighted, normalised).
REGRESSOR_COPIES = 4


def _recordings(recordings: Recording | Trajectory | Sequence[Recording | Trajectory], arm: Arm) -> list[Recording]:
    items = [recordings] if isinstance(recordings, (Recording, Trajectory)) else list(recordings)
    if not items:
        raise IdentificationError("no recording given", name="recordings")
    out = []
    for item in items:
        rec = Recording.from_trajectory(item) if isinstance(item, Trajectory) else item
        if not isinstance(rec, Recording):
            raise IdentificationError(f"expected a Recording or Trajectory, got {type(item).__name__}",
                                      name="recordings")
        if rec.nv != arm.nv:
            raise StateError(f"{rec.source}: the log has {rec.nv} joint(s) ({', '.join(rec.joint_names)}) but the arm "
                             f"{arm.source} has {arm.nv} ({', '.join(arm.joint_names)})", name="q",
                             expected=f"{arm.nv} joints", value=rec.nv)
        if rec.joint_names != arm.joint_names:
            raise StateError(f"{rec.source}: the log's joints {', '.join(rec.joint_names)} are not the arm's "
                             f"{', '.join(arm.joint_names)}", name="joint_names", value=rec.joint_names)
        out.append(rec)
    return out


def _samples(rec: Recording, derivatives: str, cutoff_hz: float, polyorder: int) -> tuple[_Samples, str]:
    tau = np.zeros_like(rec.q) if rec.tau is None else np.asarray(rec.tau)
    if derivatives == "recorded":
        if rec.v is None or rec.a is None:
            raise IdentificationError(f"{rec.source}: derivatives='recorded' but the log has no recorded velocities "
                                      "and accelerations", name="derivatives")
        return _Samples(rec.q, rec.v, rec.a, tau, None, None, None), "recorded velocities and accelerations"
    sg = savitzky_golay(sample_rate(rec.t), cutoff_hz, polyorder)
    q, v, a = sg.derivatives(rec.q)
    inner = sg.interior(len(rec))
    return (_Samples(q[inner], v[inner], a[inner], tau[inner], sg.kernels(), sg.noise(rec.q), sg.noise(tau)),
            sg.describe())


def _known(known: Mapping[str, float] | None, inertia: str, parameters: Sequence[Parameter],
           prior: FloatArray) -> dict[int, float]:
    out: dict[int, float] = {}
    if inertia == "source":
        out.update({i: float(prior[i]) for i, p in enumerate(parameters) if p.inertial})
    elif inertia != "identify":
        raise IdentificationError(f"inertia must be 'identify' or 'source', got {inertia!r}", name="inertia",
                                  value=inertia)
    given: dict[int, str] = {}
    for name, value in (known or {}).items():
        value = real(value, f"known {name}", error=IdentificationError)
        index = parameter_index(name, parameters, what="known")
        if index in given:
            raise IdentificationError(f"known {name} and known {given[index]} name the same parameter "
                                      f"{parameters[index].name}; give it once", name="known", value=name)
        given[index] = name
        out[index] = value
    return out


def _finite_equations(w: FloatArray, y: FloatArray, known: Mapping[int, float], parameters: Sequence[Parameter],
                      recordings: Sequence[Recording]) -> None:
    """Refuse equations that overflow: the least squares sums squares of the rows, so an
    entry over ``sqrt(float max / rows)`` overflows it; a regressor or torque that large comes
    from a known value or a motion too large to compute with (noise of 1e300 rad, k1 = 1e308)."""
    ceiling = float(np.sqrt(np.finfo(float).max / max(1, w.shape[0])))
    with np.errstate(invalid="ignore"):
        w_ok = np.all(np.abs(w) < ceiling, axis=0)
        y_ok = bool(np.all(np.abs(y) < ceiling))
    if np.all(w_ok) and y_ok:
        return
    if not np.all(w_ok):
        column = int(np.flatnonzero(~w_ok)[0])
        raise IdentificationError(f"{', '.join(r.source for r in recordings)}: the regressor column of "
                                  f"{parameters[column].name} overflows (angles, velocities or accelerations too "
                                  "large to compute with)", name="recordings", value=parameters[column].name)
    shown = ", ".join(f"{parameters[i].name} = {v:g}" for i, v in known.items())
    raise IdentificationError(f"the torques the known values imply overflow ({shown}): a known value too large to "
                              "compute with", name="known", value=shown)


def _scale_error(arm: Arm, parameters: Sequence[Parameter], known: dict[int, float], friction: bool) -> str:
    """What to say when the known values do not fix a free motion's scale."""
    w = structural_regressor(arm, friction=friction)
    alone = [parameters[int(i)].name for i in np.flatnonzero(identifiable(w)) if int(i) not in known]
    given = ", ".join(f"{parameters[i].name} = {v:g}" for i, v in known.items()) or "nothing"
    return (f"a free motion (no motor torque) determines the parameters only up to a common factor: scaling every "
            f"mass, inertia, stiffness and damping alike gives the same motion, whatever the gravity. Known: "
            f"{given}, which does not fix that factor (a known value must act on the motion in a way the unknown "
            f"parameters cannot imitate; a mass grouped into a base parameter does not). Give a non-zero value of "
            f"one of: "
            f"{', '.join(alone[:12])}{' ...' if len(alone) > 12 else ''} (known=..., --known NAME=VALUE), or take "
            "the inertias from the URDF (inertia='source', --inertia source)")


def identify(
    arm: Arm,
    recordings: Recording | Trajectory | Sequence[Recording | Trajectory],
    *,
    free: bool | None = None,
    known: Mapping[str, float] | None = None,
    inertia: str = "identify",
    friction: bool = False,
    derivatives: str = "filter",
    cutoff_hz: float = DEFAULT_CUTOFF_HZ,
    polyorder: int = DEFAULT_POLYORDER,
    max_samples: int = MAX_SAMPLES,
) -> IdentificationResult:
    """Identify the arm's base inertial parameters, springs (``k`` and ``k q0``), damping
    and optionally Coulomb friction from recorded motions.

    Args:
        arm: The arm as far as it is known (the SOURCE): its structure and gravity are
            used, and its values are kept where the motion does not excite a parameter.
        recordings: One or more :class:`Recording` (or :class:`Trajectory`) on the
            arm's joints.
        free: True for motions without motor torque (the recorded torques are then
            ignored); default: free when no recording has a non-zero torque.
        known: Parameter values taken as known [SI], by name (``{"k1": 40.0}``,
            ``{"mx[joint2]": 0.5}``; see :func:`~.regressor.parameter_index`).  A free
            motion needs one that fixes its scale (see the module's text).
        inertia: ``"identify"`` (base parameters from the motion) or ``"source"``
            (every inertial parameter known from the arm's URDF; only springs,
            damping and friction are identified).
        friction: Also identify Coulomb friction ``fc`` per joint [N m].
        derivatives: ``"filter"`` (Savitzky-Golay on the angles) or ``"recorded"``
            (the recordings' exact velocities and accelerations, from a simulation).
        cutoff_hz: The filter's -3 dB cut-off [Hz] (the window follows from it and the
            sample rate).
        polyorder: The filter's polynomial degree.
        max_samples: The most samples (of all recordings) identified from, checked with
            the regressor's memory before any is built (default
            :data:`~twolink_pin.identify.recording.MAX_SAMPLES`).

    Returns:
        An :class:`IdentificationResult` (estimates, standard errors, condition number,
        rest angles, ``.table()``, ``.arm()``).

    Raises:
        StateError: a recording does not match the arm, or its samples are unusable.
        IdentificationError: a free motion without a known quantity that fixes the
            scale, a known name that is no parameter, fewer equations than unknowns.

    Warns:
        ExcitationWarning: a parameter is not (or weakly) excited by the motions.
    """
    if derivatives not in DERIVATIVE_SOURCES:
        raise IdentificationError(f"derivatives must be one of {', '.join(DERIVATIVE_SOURCES)}, got {derivatives!r}",
                                  name="derivatives", value=derivatives)
    recs = _recordings(recordings, arm)
    parameters = standard_parameters(arm, friction=friction)
    prior = parameter_values(arm, friction=friction)
    known_values = _known(known, inertia, parameters, prior)
    is_free = all(r.free for r in recs) if free is None else bool(free)
    if not is_free:
        missing = [r.source for r in recs if r.tau is None]
        if missing:
            raise IdentificationError(f"{missing[0]}: no motor torques recorded; pass free=True (--free) for a free "
                                      "motion", name="free")
    known_idx = sorted(known_values)
    c = np.array([known_values[i] for i in known_idx])
    if is_free and not (known_idx and fixes_scale(arm, parameters, known_idx, c, friction=friction)):
        raise IdentificationError(_scale_error(arm, parameters, known_values, friction), name="known")
    unknown = [i for i in range(len(parameters)) if i not in known_values]
    if not unknown:
        raise IdentificationError("every parameter is known; nothing to identify", name="known")
    samples = sum(len(r) for r in recs)
    check_work("identify", name="samples", value=samples, estimate=samples, unit="samples",
               limit=integer(max_samples, "max_samples", minimum=1, error=IdentificationError),
               option="max_samples (--max-samples)", nbytes=REGRESSOR_COPIES * samples * arm.nv * len(parameters) * 8,
               error=IdentificationError)
    base = base_parameters(arm, parameters, unknown, friction=friction)

    blocks, how = zip(*(_samples(r, derivatives, cutoff_hz, polyorder) for r in recs))
    w_full = np.vstack([regressor(arm, s.q, s.v, s.a, friction=friction) for s in blocks])
    y = np.concatenate([np.zeros(s.tau.size) if is_free else s.tau.ravel() for s in blocks])
    with np.errstate(over="ignore", invalid="ignore"):
        y = y - (w_full[:, known_idx] @ c if known_idx else 0.0)
    _finite_equations(w_full, y, known_values, parameters, recs)
    wb = base.reduce(w_full[:, unknown])
    if wb.shape[0] <= base.size:
        raise IdentificationError(f"{wb.shape[0] // arm.nv} samples give {wb.shape[0]} equations for {base.size} "
                                  "unknown base parameters; record a longer motion", name="recordings",
                                  value=wb.shape[0])
    prior_base = base.values(prior[unknown])
    noise = (None if all(b.kernels is None for b in blocks) else
             _AccelerationNoise(arm, blocks, friction, unknown, base.independent, known_idx, c))
    try:
        fit = _solve(wb, y, prior_base, arm.nv, None if noise is None else noise.gram)
    except np.linalg.LinAlgError as err:
        raise IdentificationError(f"the least squares of {', '.join(r.source for r in recs)} failed ({err}): the "
                                  "equations are degenerate or too large to compute with", name="recordings") from err
    theta = prior.copy()
    theta[unknown] = base.expand(fit.theta, prior[unknown])
    theta[known_idx] = c
    fit = _with_covariance(fit, _Derivatives(arm, theta, friction), blocks, is_free)
    if noise is not None:
        extra = fit.normal_inverse @ noise.second_order(fit.weights, fit.theta) @ fit.normal_inverse.T
        fit = replace(fit, covariance=fit.covariance + np.where(np.isfinite(fit.covariance), extra, 0.0))
    _warn(base, fit)
    return _result(arm, recs, parameters, prior, base, unknown, known_values, fit, is_free, how, friction, inertia)


@dataclass(frozen=True)
class _Fit:
    theta: FloatArray
    covariance: FloatArray
    excited: NDArray[np.bool_]  # per base parameter
    weak: NDArray[np.bool_]
    condition: float
    residual_rms: FloatArray  # per joint [N m]
    rows: int
    influence: FloatArray  # (size, rows): d theta / d residual of each row (weights included)
    residual: FloatArray  # (rows,) unweighted residual [N m]
    normal_inverse: FloatArray  # (size, size): d theta / d (right-hand side of the weighted normal equations)
    weights: FloatArray  # (rows,) the row weights of the final pass


def _solve(wb: FloatArray, y: FloatArray, prior: FloatArray, nv: int,
           noise_gram: Callable[[FloatArray], tuple[FloatArray, FloatArray]] | None = None) -> _Fit:
    """Weighted least squares along the excited directions, the prior elsewhere; with
    ``noise_gram`` (row weights -> the expected Gram of the acceleration noise in the base
    columns and its product with the known columns) the bias of noisy regressors is
    subtracted from the normal equations (bias-compensated least squares)."""
    rows, size = wb.shape
    joint_of_row = np.tile(np.arange(nv), rows // nv)
    weights = np.ones(rows)
    for _ in range(2):  # pass 1 unweighted; pass 2 weighted by each joint's residual spread
        ww, yw = wb * weights[:, np.newaxis], y * weights
        norms = np.linalg.norm(ww, axis=0)
        scale = np.where(norms > 0.0, norms, 1.0)
        wn = ww / scale
        _, s, vt = np.linalg.svd(np.linalg.qr(wn, mode="r"))  # wn's singular values and vectors, through its R
        top = s[0] if s.size and s[0] > 0 else 1.0
        on = s > EXCITATION_TOLERANCE * top
        x0 = prior * scale
        basis = vt[on].T
        gram, rhs = wn.T @ wn, wn.T @ yw
        if noise_gram is not None:
            n_uu, n_uk = noise_gram(weights)
            gram = gram - n_uu / np.outer(scale, scale)
            rhs = rhs + n_uk / scale
        reduced = np.linalg.inv(basis.T @ gram @ basis)
        x = x0 + basis @ reduced @ (basis.T @ (rhs - gram @ x0))
        solver = basis @ reduced @ basis.T @ wn.T  # (size, rows): d x / d (weighted residual)
        residual = (yw - wn @ x) / weights
        spread = np.array([np.sqrt(np.mean(residual[joint_of_row == j] ** 2)) for j in range(nv)])
        floor = max(float(spread.max()) * 1e-6, 1e-300)
        last_weights = weights
        weights = 1.0 / np.maximum(spread, floor)[joint_of_row]
    involvement = np.sqrt(np.sum(vt[~on] ** 2, axis=0)) if np.any(~on) else np.zeros(size)
    excited = (involvement <= INVOLVEMENT) & (norms > 0.0)
    weak = np.zeros(size, dtype=bool)
    idx = np.flatnonzero(excited)
    if idx.size:
        gram_inv = np.linalg.pinv(wn[:, idx].T @ wn[:, idx])
        share = 1.0 / np.sqrt(np.clip(np.diag(gram_inv), 1e-300, None))
        weak[idx] = share < WEAK_SHARE
    condition = float(s[0] / s[on][-1]) if np.any(on) else float("inf")
    influence = solver / scale[:, np.newaxis] * last_weights[np.newaxis, :]
    return _Fit(theta=x / scale, covariance=np.zeros((size, size)), excited=excited, weak=weak, condition=condition,
                residual_rms=spread, rows=rows, influence=influence, residual=residual,
                normal_inverse=(basis @ reduced @ basis.T) / np.outer(scale, scale), weights=last_weights)


class _AccelerationNoise:
    r"""What the noise of the filtered accelerations does to the normal equations.

    The regressor is linear in ``a``: ``dW_n = sum_i B_ni da_i(n)`` with ``B_ni = W(q_n, 0,
    e_i) - W(q_n, 0, 0)``; the joints' noises are independent, and at lag ``l`` samples
    ``E[da_i(n) da_i(n + l)] = sigma_i^2 rho(l)``, ``rho`` the autocorrelation of the
    acceleration kernel ``c^2``.  :meth:`gram` is the expected ``E[dW^T dW]`` that biases
    least squares (subtracted: bias-compensated least squares); :meth:`second_order` the
    covariance of its fluctuation ``(dW^T dW - E) theta`` (Gaussian fourth moments),
    which the first-order propagation misses.
    """

    def __init__(self, arm: Arm, blocks: Sequence[_Samples], friction: bool, unknown: Sequence[int],
                 independent: Sequence[int], known: Sequence[int], c: FloatArray) -> None:
        nv = arm.nv
        self.nv = nv
        cols = [unknown[i] for i in independent]
        self.size = len(cols)
        self.parts = []  # per block: B on the base columns (N, i, row, size), B_known c (N, i, row), sigma^2, rho
        for b in blocks:
            if b.kernels is None or b.noise is None:
                continue
            n = b.q.shape[0]
            zero = np.zeros_like(b.q)
            w0 = regressor(arm, b.q, zero, zero, friction=friction).reshape(n, nv, -1)
            per_joint = []
            for i in range(nv):
                unit = np.zeros_like(b.q)
                unit[:, i] = 1.0
                per_joint.append(regressor(arm, b.q, zero, unit, friction=friction).reshape(n, nv, -1) - w0)
            big = np.stack(per_joint, axis=1)  # (N, nv_i, nv_row, p)
            kernel = b.kernels[2]
            rho = np.array([kernel[:kernel.size - lag] @ kernel[lag:] for lag in range(kernel.size)])
            self.parts.append((big[..., cols], big[..., list(known)] @ c if known else np.zeros(big.shape[:3]),
                               b.noise**2, rho))

    def gram(self, weights: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(E[dW_B^T dW_B], E[dW_B^T dW_K] c)`` for the row weights (per joint, repeated)."""
        w = weights[:self.nv]
        n_uu = np.zeros((self.size, self.size))
        n_uk = np.zeros(self.size)
        for b_u, b_k, variance, rho in self.parts:
            bw = b_u * w[np.newaxis, np.newaxis, :, np.newaxis]
            kw = b_k * w[np.newaxis, np.newaxis, :]
            n_uu += rho[0] * np.einsum("nirs,nirt,i->st", bw, bw, variance)
            n_uk += rho[0] * np.einsum("nirs,nir,i->s", bw, kw, variance)
        return n_uu, n_uk

    def second_order(self, weights: FloatArray, theta_base: FloatArray) -> FloatArray:
        """Covariance of ``xi = sum_n dW_n^T dW_n theta - E[...]`` (weighted base columns)."""
        w = weights[:self.nv]
        out = np.zeros((self.size, self.size))
        for b_u, b_k, variance, rho in self.parts:
            bw = b_u * w[np.newaxis, np.newaxis, :, np.newaxis]  # (N, i, row, s)
            mass = (b_u @ theta_base + b_k) * w[np.newaxis, np.newaxis, :]  # (N, k, row): weighted M_n[:, k]
            u = np.einsum("nirs,nkr->niks", bw, mass)  # (N, i, k, s)
            pair = np.sqrt(np.outer(variance, variance))  # sigma_i sigma_k
            u = u * pair[np.newaxis, :, :, np.newaxis]
            swapped = u + u.transpose(0, 2, 1, 3)
            for lag in range(rho.size):
                if lag == 0:
                    term = np.einsum("niks,nikt->st", u, swapped)
                else:
                    term = np.einsum("niks,nikt->st", u[:-lag], swapped[lag:])
                    term = term + term.T
                out += rho[lag] ** 2 * term
        return out


class _Derivatives:
    """Jacobians of the torque residual ``r = W(q, v, a) theta - tau`` with respect to
    ``q``, ``v`` and ``a`` at the estimate: Pinocchio's RNEA derivatives on a model with
    the identified inertias, plus the springs ``K`` and dampers ``D``."""

    def __init__(self, arm: Arm, theta: FloatArray, friction: bool) -> None:
        self.model = arm.model.copy()
        nv = arm.nv
        for j in range(nv):
            self.model.inertias[j + 1] = pin.Inertia.FromDynamicParameters(np.asarray(theta[10 * j:10 * (j + 1)]))
        self.data = self.model.createData()
        per_joint = 4 if friction else 3
        passive = np.asarray(theta[10 * nv:]).reshape(nv, per_joint)
        self.k, self.d = passive[:, 0], passive[:, 2]

    def __call__(self, q: FloatArray, v: FloatArray, a: FloatArray) -> FloatArray:
        """``(N, 3, nv, nv)``: dr/dq, dr/dv, dr/da at each sample."""
        nv = q.shape[1]
        out = np.empty((q.shape[0], 3, nv, nv))
        for n in range(q.shape[0]):
            out[n] = pin.computeRNEADerivatives(self.model, self.data, q[n], v[n], a[n])
        upper = np.triu(np.ones((nv, nv), dtype=bool))
        mass = np.where(upper, out[:, 2], 0.0)  # Pinocchio fills the upper triangle of M
        out[:, 2] = mass + np.swapaxes(np.where(upper & ~np.eye(nv, dtype=bool), out[:, 2], 0.0), 1, 2)
        out[:, 0] += np.diag(self.k)
        out[:, 1] += np.diag(self.d)
        return out


def _with_covariance(fit: _Fit, jacobians: _Derivatives, blocks: Sequence[_Samples], free: bool) -> _Fit:
    r"""The fit with its first-order covariance.

    Filtered derivatives: white angle noise (of the standard deviation the filter's
    residual shows) propagated through the filter and the residual,
    :math:`\delta\theta = \sum_n G_n \sum_d R_d(n)\,\delta_d(n)` with
    :math:`\delta_d(n) = \sum_k c^d_k\,\varepsilon_{n+k}` (``R_d`` the residual's
    Jacobians, ``G_n`` the estimate's sensitivity to the residual at sample ``n``); for
    driven motions plus white torque noise of the standard deviation the same smoothing
    shows on the recorded torques, :math:`\sum_n G_n \Sigma_\tau G_n^T`.  Recorded
    derivatives: the least-squares covariance of the residual.
    """
    size, rows = fit.influence.shape
    nv = blocks[0].q.shape[1]
    cov = np.zeros((size, size))
    offset = 0
    for block in blocks:
        n = block.q.shape[0]
        g = fit.influence[:, offset * nv:(offset + n) * nv].reshape(size, n, nv).transpose(1, 0, 2)  # (N, size, nv)
        offset += n
        if block.kernels is None or block.noise is None or block.torque_noise is None:
            continue
        jac = jacobians(block.q, block.v, block.a)  # (N, 3, nv, nv)
        coefficient = np.zeros((n + block.kernels.shape[1] - 1, size, nv))
        for d in range(3):
            a_d = np.einsum("nsj,nji->nsi", g, jac[:, d])
            coefficient += scipy.signal.fftconvolve(a_d, block.kernels[d][:, np.newaxis, np.newaxis], axes=0)
        cov += np.einsum("msi,mti,i->st", coefficient, coefficient, block.noise**2)
        if not free:
            cov += np.einsum("nsj,ntj,j->st", g, g, block.torque_noise**2)
    if all(b.kernels is None for b in blocks):
        total = np.array([np.mean(fit.residual[j::nv] ** 2) for j in range(nv)])
        dof = rows / max(rows - int(np.sum(fit.excited)), 1)
        cov += (fit.influence * np.tile(total, rows // nv)[np.newaxis, :] * dof) @ fit.influence.T
    keep = np.outer(fit.excited, fit.excited)
    return replace(fit, covariance=np.where(keep, cov, np.nan))


def _warn(base: BaseParameters, fit: _Fit) -> None:
    names = base.names()
    off = [names[i] for i in np.flatnonzero(np.logical_not(fit.excited))]
    if off:
        warnings.warn(f"the motion does not excite {', '.join(off)}: not fitted (the source arm's values are kept); "
                      "move the joints concerned, or give them as known", ExcitationWarning, stacklevel=3)
    weak = [names[i] for i in np.flatnonzero(fit.weak)]
    if weak:
        warnings.warn(f"the motion hardly excites {', '.join(weak)} (each explained by the others to within "
                      f"{WEAK_SHARE:.0%}): large standard errors", ExcitationWarning, stacklevel=3)
    if fit.condition > CONDITION_WARNING:
        warnings.warn(f"the identification is poorly conditioned (condition number {fit.condition:.3g} of the scaled "
                      f"regressor > {CONDITION_WARNING:g}); an excitation motion would help "
                      "(twolink_pin.identify.excitation_motion)", ExcitationWarning, stacklevel=3)


def _rest_angles(arm: Arm, parameters: Sequence[Parameter], base: BaseParameters, unknown: Sequence[int],
                 known: dict[int, float], fit: _Fit) -> tuple[RestAngle, ...]:
    """q0 = (k q0) / k per joint, with its standard error by the delta method."""
    where = {unknown[i]: row for row, i in enumerate(base.independent) if not base.grouped(row)}
    out = []
    for j, joint in enumerate(arm.joint_names):
        ik = parameter_index(f"k[{joint}]", parameters)
        iq = parameter_index(f"kq0[{joint}]", parameters)

        def value(i: int) -> tuple[float, float, int | None, bool]:
            if i in known:
                return known[i], 0.0, None, True
            row = where.get(i)
            if row is None:
                return float("nan"), float("nan"), None, False
            return (float(fit.theta[row]), float(np.sqrt(fit.covariance[row, row])), row,
                    bool(fit.excited[row]))

        k, se_k, rk, ok_k = value(ik)
        s, se_s, rs, ok_s = value(iq)
        if not (ok_k and ok_s):
            out.append(RestAngle(joint, float("nan"), float("nan"), "not excited"))
            continue
        if not abs(k) > 2.0 * se_k or k == 0.0:
            out.append(RestAngle(joint, float("nan"), float("nan"), "no spring (k within 2 SE of 0)"))
            continue
        q0 = s / k
        cov_ks = fit.covariance[rk, rs] if rk is not None and rs is not None else 0.0
        var = (se_s**2 - 2.0 * q0 * cov_ks + q0**2 * se_k**2) / k**2
        out.append(RestAngle(joint, q0, float(np.sqrt(max(var, 0.0))), "identified"))
    return tuple(out)


def _result(arm: Arm, recs: Sequence[Recording], parameters: Sequence[Parameter], prior: FloatArray,
            base: BaseParameters, unknown: Sequence[int], known: dict[int, float], fit: _Fit, free: bool,
            how: Sequence[str], friction: bool, inertia: str) -> IdentificationResult:
    names = base.names()
    columns = np.linalg.norm(structural_regressor(arm, friction=friction), axis=0)
    invisible = tuple(int(i) for i in np.flatnonzero(columns == 0.0) if int(i) in set(unknown))
    estimates = []
    prior_base = base.values(prior[list(unknown)])
    for row, i in enumerate(base.independent):
        p = parameters[unknown[i]]
        status = "identified" if fit.excited[row] else "not excited"
        if fit.excited[row] and fit.weak[row]:
            status = "weak"
        se = float(np.sqrt(fit.covariance[row, row])) if fit.excited[row] else float("nan")
        estimates.append(Estimate(name=names[row], unit=p.unit, value=float(fit.theta[row]), std_error=se,
                                  source_value=float(prior_base[row]), status=status, grouped=base.grouped(row)))
    for i, v in sorted(known.items()):
        estimates.append(Estimate(name=parameters[i].name, unit=parameters[i].unit, value=v, std_error=0.0,
                                  source_value=float(prior[i]), status="known", grouped=False))
    theta_unknown = base.expand(fit.theta, prior[list(unknown)])
    theta = prior.copy()
    theta[list(unknown)] = theta_unknown
    for i, v in known.items():
        theta[i] = v
    return IdentificationResult(
        source_arm=arm,
        parameters=tuple(parameters),
        standard_values=theta,
        estimates=tuple(estimates),
        covariance=fit.covariance,
        rest_angles=_rest_angles(arm, parameters, base, unknown, known, fit),
        condition_number=fit.condition,
        residual_rms=tuple(float(x) for x in fit.residual_rms),
        samples=fit.rows // arm.nv,
        free=free,
        derivatives="; ".join(dict.fromkeys(how)),
        friction=friction,
        inertia=inertia,
        recordings=tuple(r.source for r in recs),
        base_matrix=base.matrix(),
        unknown=tuple(unknown),
        invisible=invisible,
    )
